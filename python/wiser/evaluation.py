"""evaluate(): a Python policy through the benchmark's episode runner, into a normal run folder."""
import inspect
import json
import os
import sys

from . import _wiser


def _policy_factory(policy):
    """A zero-argument callable making one policy object (with `infer`) per worker.

    Takes what wiser_policy.serve takes (a class, a zero-argument factory, an instance, deep-copied
    per worker; wiser_policy's own rules and messages), and also a plain function obs -> actions,
    which is shared by the workers (one call at a time: the GIL)."""
    if not isinstance(policy, type) and not hasattr(policy, "infer") and callable(policy):
        try:
            inspect.signature(policy).bind(None)
            takes_obs = True
        except (TypeError, ValueError):
            takes_obs = False
        if takes_obs:
            function = policy

            class _Function:
                metadata = getattr(function, "metadata", {})

                def infer(self, obs):
                    return function(obs)

            _Function.__qualname__ = getattr(function, "__qualname__", "function")
            return _Function
    import wiser_policy  # beside this package in build/python (the same rules as serve)
    return wiser_policy._instances(policy)


def evaluate(policy, split="both", categories=None, filter=None, jobs=2, run_dir=None,
             metadata=None, label="", rounds=1, seed=0, replan_steps=0, picture_cache="",
             frames=True, videos=False, catalog="", robot="panda"):
    """Evaluates `policy` on the selected tasks into `run_dir`, as `wiser eval` does over the socket.

    policy: a function obs -> actions, a class, a zero-argument factory or an instance with
    `infer(obs)` (as wiser_policy.serve takes); obs is the socket's observation map (numpy arrays,
    prompt, wiser/task_id, wiser/episode, wiser/step), the reply an (H, 8) float32/float64 array
    or {"actions": array}. metadata: the handshake map (default: the policy's `metadata`
    attribute, else {}): replan_steps, wiser/observations, needs_wrist_camera,
    wiser/episode_events (then `reset(info)` is called at each episode start). Re-running on the
    same run_dir resumes it. Returns the counts: planned, episodes, success, grasp, reach, errors,
    exit_code (0 as `wiser eval` exits 0), run_dir, label. robot: "panda" or "xarm6", as
    `wiser eval --robot` (the reply then has the robot's action width).
    """
    if not run_dir:
        raise ValueError("wiser.evaluate: run_dir is required (the run folder to write or resume)")
    make = _policy_factory(policy)
    if metadata is None:
        metadata = getattr(policy, "metadata", None)
        if metadata is None or not isinstance(metadata, dict):
            probe = make()
            metadata = getattr(probe, "metadata", {}) or {}
    if not isinstance(metadata, dict):
        raise TypeError(f"wiser.evaluate: metadata must be a dict, got {type(metadata).__name__}")
    try:
        metadata_json = json.dumps(metadata)
    except TypeError as error:
        raise TypeError(f"wiser.evaluate: metadata must be plain data (JSON-serialisable): {error}")
    if isinstance(categories, str):
        categories = [c for c in categories.split(",") if c]
    command_line = ["python3", "-c", "wiser.evaluate(...)", "# " + os.path.abspath(sys.argv[0] or "")]
    return _wiser.evaluate(make, metadata_json, split, list(categories or []), filter or "",
                           int(jobs), os.fspath(run_dir), label, int(rounds), int(seed),
                           int(replan_steps), picture_cache, bool(frames), bool(videos), catalog,
                           command_line, str(robot))
