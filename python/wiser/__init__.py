"""wiser in Python: the WISER benchmark's tasks as Gymnasium-style environments, in-process.

    import wiser
    env = wiser.make_env("test/animal/4")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

- `make_env(task_id, obs=..., control_mode=..., reward_mode=...)` -> `Env` (Gymnasium's API).
- `VectorEnv(n, task_ids, ...)`: n environments stepped in parallel in C++, batched arrays.
- `evaluate(policy, ...)`: a Python policy through the benchmark's runner into a run folder.
- `task_ids(split=..., categories=..., filter=...)`: the catalog's task ids.

Everything runs on wiser's C++ libraries (the compiled `wiser._wiser`); walk-through and
definitions (observations, rewards, termination, auto-reset): docs/python.md.
"""
from .env import Env, VectorEnv, make_env, task_ids
from .evaluation import evaluate
from . import spaces

__all__ = ["Env", "VectorEnv", "evaluate", "make_env", "spaces", "task_ids"]
