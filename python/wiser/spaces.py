"""Observation and action spaces: gymnasium spaces when gymnasium is importable, else plain objects.

Debian 12 ships no gymnasium, so the module never requires it. Without it, `Box` and `Dict` here
carry what a space describes (shape, dtype, low, high; the keys) and `sample()` / `contains()`, so
code that only reads `env.action_space.shape` or samples random actions runs either way.
"""
import numpy as np

try:  # noqa: SIM105 (which spaces is decided once, at import)
    import gymnasium as _gymnasium
    from gymnasium import spaces as _gym_spaces
except ImportError:
    _gymnasium = None
    _gym_spaces = None

HAVE_GYMNASIUM = _gymnasium is not None


class Box:
    """A box of numbers: shape, dtype, low, high (arrays of the shape). A dimension of size None
    (the point cloud's N) is variable; such a box cannot be sampled."""

    def __init__(self, low, high, shape, dtype, seed=None):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        fixed = tuple(1 if d is None else d for d in self.shape)
        self.low = np.broadcast_to(np.asarray(low, self.dtype), fixed).copy()
        self.high = np.broadcast_to(np.asarray(high, self.dtype), fixed).copy()
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        if None in self.shape:
            raise ValueError(f"wiser.spaces.Box: cannot sample a box of variable shape {self.shape}")
        if np.issubdtype(self.dtype, np.integer):
            return self._rng.integers(self.low, self.high, endpoint=True, dtype=self.dtype)
        return self._rng.uniform(self.low, self.high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        if x.ndim != len(self.shape) or any(d is not None and d != s for d, s in zip(self.shape, x.shape)):
            return False
        if None in self.shape:
            return x.dtype == self.dtype
        return bool(np.can_cast(x.dtype, self.dtype) and np.all(x >= self.low) and np.all(x <= self.high))

    __contains__ = contains

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class Dict:
    """Named spaces: `spaces` maps each observation key to its Box."""

    def __init__(self, spaces, seed=None):
        self.spaces = dict(spaces)

    def __getitem__(self, key):
        return self.spaces[key]

    def keys(self):
        return self.spaces.keys()

    def items(self):
        return self.spaces.items()

    def __iter__(self):
        return iter(self.spaces)

    def __len__(self):
        return len(self.spaces)

    def seed(self, seed=None):
        for i, space in enumerate(self.spaces.values()):
            space.seed(None if seed is None else seed + i)
        return [seed]

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and all(
            self.spaces[k].contains(v) for k, v in x.items())

    __contains__ = contains

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k!r}: {v!r}" for k, v in self.spaces.items()) + ")"


# Value ranges of the observation dtypes (the arrays' documented ranges are in docs/policies.md).
def _range(dtype):
    dtype = np.dtype(dtype)
    if np.issubdtype(dtype, np.integer):
        info = np.iinfo(dtype)
        return info.min, info.max
    return -np.inf, np.inf


def box(low, high, shape, dtype):
    """A Box: gymnasium's when available, else ours. With gymnasium, a variable first dimension
    (the point cloud's N) becomes a Sequence of rows, stacked into one array."""
    if HAVE_GYMNASIUM and tuple(shape)[:1] == (None,):
        return _gym_spaces.Sequence(box(low, high, tuple(shape)[1:], dtype), stack=True)
    if HAVE_GYMNASIUM:
        return _gym_spaces.Box(low=np.asarray(low, dtype) if np.ndim(low) else low,
                               high=np.asarray(high, dtype) if np.ndim(high) else high,
                               shape=tuple(shape), dtype=np.dtype(dtype))
    return Box(low, high, shape, dtype)


def dict_space(spaces):
    if HAVE_GYMNASIUM:
        return _gym_spaces.Dict(spaces)
    return Dict(spaces)


def observation_space(spec, batch=None):
    """The observation space of a field spec [(key, dtype, shape)], with a leading axis `batch`."""
    spaces = {}
    for key, dtype, shape in spec:
        shape = tuple(shape)
        if batch is not None:
            shape = (batch,) + shape
        low, high = _range(dtype)
        spaces[key] = box(low, high, shape, dtype)
    return dict_space(spaces)


def action_space(bounds, batch=None):
    """The action space: a float32 Box with the control mode's [low, high] per entry."""
    low = np.array([b[0] for b in bounds], np.float32)
    high = np.array([b[1] for b in bounds], np.float32)
    if batch is not None:
        low, high = np.tile(low, (batch, 1)), np.tile(high, (batch, 1))
    return box(low, high, low.shape, np.float32)
