"""A stand-in for gymnasium (Debian 12 has none) with the few names the wiser module uses, checked
as gymnasium checks them: Env, Wrapper (refuses what is not an Env), spaces.Box, Dict, Sequence."""
import numpy as np

from . import spaces  # noqa: F401


class Env:
    metadata = {"render_modes": []}
    render_mode = None

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)

    @property
    def unwrapped(self):
        return self


class Wrapper(Env):
    def __init__(self, env):
        if not isinstance(env, Env):
            raise TypeError(f"Expected env to be a `gymnasium.Env` but got {type(env)}")
        self.env = env
        self.observation_space = env.observation_space
        self.action_space = env.action_space

    def reset(self, *, seed=None, options=None):
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        return self.env.step(np.asarray(action))
