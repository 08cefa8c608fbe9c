"""The Python half of `wiser bench env`: steps per second of the Python environment.

    PYTHONPATH=build/python /usr/bin/python3 -m wiser.bench [--task ID] [--steps N] [--repeats R]

Prints one JSON object on stdout: for each configuration the per-repeat seconds of `steps` steps
(one env without rendering, with rendering, the same steps from C++ alone, VectorEnv(2), and two
envs stepped from C++ on two threads at once: the machine's parallel ceiling). The
`wiser bench env` command runs it beside the C++ episode runner and prints the medians.
"""
import argparse
import json
import threading
import time

import numpy as np

import wiser

NO_RENDER = ("state",)
RENDER = ("image", "wrist_image", "state")


def hold(env):
    """The action that holds the arm at its reset pose, gripper open (both configurations observe
    the state)."""
    obs, _ = env.reset(seed=0)
    return np.append(obs["observation/state"][:7], 1.0)


def python_steps(env, action, steps):
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - start


def vector_steps(venv, actions, steps):
    venv.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        venv.step(actions)
    return time.perf_counter() - start


def two_threads(envs, action, steps):
    """Two environments stepped from C++ on two threads at once (no Python per step, no
    coordination per step): the parallel speed this machine has to give at the moment, the
    ceiling of VectorEnv(2)."""
    for env in envs:
        env.reset(seed=0)
    threads = [threading.Thread(target=env._env._bench_steps, args=(action, steps)) for env in envs]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--task", default="test/animal/4")
    parser.add_argument("--steps", type=int, default=120)
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    out = {"task": args.task, "steps": args.steps, "repeats": args.repeats}
    for name, obs in (("no_render", NO_RENDER), ("render", RENDER)):
        env = wiser.make_env(args.task, obs=obs)
        action = hold(env)
        python_steps(env, action, 5)  # warm-up: pictures, first frames
        py, cpp = [], []
        for _ in range(args.repeats):
            py.append(python_steps(env, action, args.steps))
            env.reset(seed=0)
            cpp.append(env._env._bench_steps(action, args.steps))
        out[f"env_{name}_s"] = py
        out[f"cpp_{name}_s"] = cpp
        venv = wiser.VectorEnv(2, args.task, obs=obs)
        actions = np.tile(action, (2, 1))
        vector_steps(venv, actions, 5)
        out[f"vector2_{name}_s"] = [vector_steps(venv, actions, args.steps)
                                    for _ in range(args.repeats)]
        pair = [env, wiser.make_env(args.task, obs=obs)]
        out[f"cpp2_{name}_s"] = [two_threads(pair, action, args.steps) for _ in range(args.repeats)]
        # Every renderer of this configuration goes before the next is timed: with the contexts
        # of earlier environments alive, llvmpipe rendered about a third slower here.
        for e in pair:
            e.close()
        venv.close()
        del env, venv, pair
    print(json.dumps(out))


if __name__ == "__main__":
    main()
