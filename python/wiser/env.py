"""The environments: `Env` (one task, Gymnasium's Env API) and `VectorEnv` (n at once)."""
import numpy as np

try:
    from . import _wiser
except ImportError as error:  # the source folder python/ on the path, or an unbuilt tree
    import os as _os
    raise ImportError(f"wiser: the compiled module _wiser is not beside {_os.path.dirname(__file__)}"
                      f" ({error}); build it (cmake --build build --target _wiser, with "
                      "pybind11-dev) and put build/python, not python/, on PYTHONPATH") from error
from . import spaces as _spaces

try:
    import gymnasium as _gymnasium
    _EnvBase = _gymnasium.Env
except ImportError:
    _gymnasium = None
    _EnvBase = object

# The socket protocol's default observation (docs/policies.md): main image, wrist image, state.
DEFAULT_OBS = _wiser.DEFAULT_OBSERVATIONS
# The benchmark's episode: 120 control steps at 20 Hz.
EPISODE_STEPS = _wiser.EPISODE_STEPS


def task_ids(split="both", categories=None, filter="", catalog=""):
    """The catalog's task ids (e.g. "test/animal/4") that a selection picks, in catalog order."""
    return _wiser.task_ids(split, list(categories or []), filter or "", catalog)


def _obs_names(obs):
    if isinstance(obs, str):
        obs = (obs,)
    names = list(obs)
    valid = _wiser.observation_names()
    for name in names:
        if name not in valid:
            raise ValueError(f"wiser: unknown observation {name!r}; valid: {', '.join(valid)}")
    return names


def _seed_value(seed):
    if seed is None:
        return 0
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"wiser: seed must be a non-negative int or None, got {seed!r}")
    return int(seed)


def _reset_options(options):
    """(start_noise, episode) from reset's `options`: {"start": "benchmark" | "demo", "episode": k}."""
    options = dict(options or {})
    start = options.pop("start", "benchmark")
    episode = options.pop("episode", 0)
    if options:
        raise ValueError(f"wiser: unknown reset option(s) {sorted(options)}; valid: start, episode")
    if start not in ("benchmark", "demo"):
        raise ValueError(f"wiser: reset option start={start!r}; valid: 'benchmark' (the reset "
                         "pose, as the benchmark starts) or 'demo' (demonstration starts)")
    if not isinstance(episode, (int, np.integer)) or episode < 0:
        raise ValueError(f"wiser: reset option episode must be a non-negative int, got {episode!r}")
    return start == "demo", int(episode)


class Env(_EnvBase):
    """One WISER task as an environment with Gymnasium's API (a gymnasium.Env when gymnasium is
    importable). Make it with `make_env`; definitions in docs/python.md."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, task_id, obs=DEFAULT_OBS, control_mode="pd_joint_pos", reward_mode="sparse",
                 max_episode_steps=EPISODE_STEPS, render_mode="rgb_array", wrist_size=128,
                 physics_version=0, picture_cache="", catalog="", robot="panda"):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"wiser: render_mode {render_mode!r}; valid: 'rgb_array' or None")
        self.render_mode = render_mode
        physics = int(physics_version) or _wiser.LATEST_PHYSICS_VERSION
        self._env = _wiser.Env(task_id, _obs_names(obs), control_mode, reward_mode,
                               int(max_episode_steps), int(wrist_size), physics, picture_cache,
                               catalog, str(robot))
        self.robot = str(robot)
        self.task_id = self._env.task_id
        self.instruction = self._env.instruction
        self.control_mode = self._env.control_mode
        self.reward_mode = reward_mode
        self.max_episode_steps = self._env.max_episode_steps
        self.observation_space = _spaces.observation_space(self._env.observation_spec())
        self.action_space = _spaces.action_space(self._env.action_bounds)
        self._seed = 0

    def reset(self, *, seed=None, options=None):
        """Starts an episode: (obs, info). `seed` seeds the action space's sampler and the
        demonstration starts (options={"start": "demo", "episode": k}); the benchmark's start (the
        default) is the same every time."""
        start_noise, episode = _reset_options(options)
        if _gymnasium is not None:
            super().reset(seed=seed)  # gymnasium.Env seeds self.np_random
        if seed is not None:
            self._seed = _seed_value(seed)
            self.action_space.seed(self._seed)
        return self._env.reset(self._seed, start_noise, episode)

    def step(self, action):
        """One control step (1/20 s): (obs, reward, terminated, truncated, info)."""
        return self._env.step(action)

    def render(self):
        """The main camera at the current state: uint8 (224, 448, 3)."""
        if self.render_mode is None:
            return None
        return self._env.render()

    def close(self):
        self._env = None

    @property
    def unwrapped(self):
        return self

    def __repr__(self):
        return f"<wiser.Env {self.task_id} control_mode={self.control_mode}>"


def make_env(task_id, obs=DEFAULT_OBS, control_mode="pd_joint_pos", reward_mode="sparse", **kwargs):
    """The environment of one task id ("split/category/index", e.g. "test/animal/4").

    obs: names from "image", "wrist_image", "state", "first_image", "depth", "segmentation",
    "point_cloud", "tcp_pose" (keys "observation/<name>", the socket protocol's dtypes).
    control_mode: "pd_joint_pos" (the robot's absolute joint targets in rad, then the gripper -1
    closed to +1 open: 8 numbers on the Panda, 7 on the xArm6). reward_mode: "sparse" or "dense".
    Other keywords: robot ("panda" or "xarm6"), max_episode_steps (120), render_mode
    ("rgb_array"), wrist_size (128), physics_version, picture_cache, catalog.
    """
    return Env(task_id, obs=obs, control_mode=control_mode, reward_mode=reward_mode, **kwargs)


class VectorEnv:
    """n environments stepped in parallel in C++ (the GIL released), batched arrays in and out.

    `task_ids`: one id for all n, or a list of n ids. reset() -> (obs, info), step(actions (n, A),
    A = 8 on the Panda, 7 on the xArm6) -> (obs, rewards (n,), terminated (n,), truncated (n,),
    info); obs and info are dicts of arrays
    with a leading axis n (the point cloud, whose size varies, is a list of n arrays). Auto-reset
    in Gymnasium's next-step mode: the step after an environment's last step resets it, ignoring
    its action, and returns its first observation with reward 0 and terminated = truncated = False.
    """

    metadata = {"autoreset_mode": "NextStep", "render_modes": []}

    def __init__(self, n, task_ids, obs=DEFAULT_OBS, control_mode="pd_joint_pos",
                 reward_mode="sparse", max_episode_steps=EPISODE_STEPS, threads=None, wrist_size=128,
                 physics_version=0, picture_cache="", catalog="", robot="panda"):
        ids = [task_ids] * n if isinstance(task_ids, str) else list(task_ids)
        if n < 1 or len(ids) != n:
            raise ValueError(f"wiser.VectorEnv: n = {n} needs one task id or a list of {n}, got "
                             f"{len(ids)}")
        self.num_envs = n
        self.task_ids = ids
        physics = int(physics_version) or _wiser.LATEST_PHYSICS_VERSION
        self._venv = _wiser.VectorEnv(ids, _obs_names(obs), control_mode, reward_mode,
                                      int(max_episode_steps), int(wrist_size), physics,
                                      picture_cache, catalog, int(threads or n), str(robot))
        first = self._venv.env(0)
        self.control_mode = first.control_mode
        self.single_observation_space = _spaces.observation_space(first.observation_spec())
        self.single_action_space = _spaces.action_space(first.action_bounds)
        self.observation_space = _spaces.observation_space(
            [s for s in first.observation_spec() if not s[0].startswith("observation/point_cloud")],
            batch=n)
        self.action_space = _spaces.action_space(first.action_bounds, batch=n)
        self._seeds = [0] * n

    def reset(self, *, seed=None, options=None):
        """Resets all n: (obs, info). seed: None, an int (environment i gets seed + i) or n ints."""
        start_noise, episode = _reset_options(options)
        if episode:
            raise ValueError("wiser.VectorEnv: reset option 'episode' is per environment; "
                             "the vector environment counts episodes itself")
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if np.ndim(seed) == 0 else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"wiser.VectorEnv: {len(seeds)} seeds for {self.num_envs} envs")
            self._seeds = [_seed_value(s) for s in seeds]
            self.action_space.seed(self._seeds[0])
        return self._venv.reset(self._seeds, start_noise)

    def step(self, actions):
        return self._venv.step(actions)

    def close(self):
        self._venv = None

    def __repr__(self):
        return f"<wiser.VectorEnv n={self.num_envs} control_mode={self.control_mode}>"
