"""gymnasium.spaces stand-in: Space, Box, Dict, Sequence with the checks the wiser module meets."""
import numpy as np


class Space:
    def __init__(self, shape=None, dtype=None, seed=None):
        self.shape = None if shape is None else tuple(shape)
        self.dtype = None if dtype is None else np.dtype(dtype)
        self.np_random = np.random.default_rng(seed)

    def seed(self, seed=None):
        self.np_random = np.random.default_rng(seed)
        return [seed]


class Box(Space):
    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        shape = tuple(shape) if shape is not None else np.shape(low)
        if any(not isinstance(d, (int, np.integer)) for d in shape):
            raise TypeError(f"Box shape must be ints, got {shape}")
        super().__init__(shape, dtype, seed)
        self.low = np.broadcast_to(np.asarray(low, self.dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, self.dtype), shape).copy()

    def sample(self):
        return self.np_random.uniform(self.low, self.high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    __contains__ = contains


class Sequence(Space):
    def __init__(self, space, seed=None, stack=False):
        if not isinstance(space, Space):
            raise TypeError("Sequence needs a Space")
        super().__init__(None, None, seed)
        self.feature_space, self.stack = space, stack


class Dict(Space):
    def __init__(self, spaces=None, seed=None):
        for key, space in spaces.items():
            if not isinstance(space, Space):
                raise TypeError(f"Dict space {key!r} is not a gymnasium Space: {type(space)}")
        super().__init__(None, None, seed)
        self.spaces = dict(spaces)

    def __getitem__(self, key):
        return self.spaces[key]

    def keys(self):
        return self.spaces.keys()

    def contains(self, x):
        return isinstance(x, dict) and all(k in x and s.contains(x[k]) for k, s in self.spaces.items()
                                           if isinstance(s, Box))

    __contains__ = contains
