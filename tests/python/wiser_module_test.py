#!/usr/bin/python3
"""The Python module wiser (python/, docs/python.md): import, reset/step shapes and dtypes,
determinism, the Gymnasium contract (with and without gymnasium), VectorEnv against single envs,
auto-reset, rewards and errors.

usage: wiser_module_test.py WISER_BINARY WORK_DIR   (PYTHONPATH with build/python)
"""
import os
import shutil
import subprocess
import sys

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from test_support import Checks  # noqa: E402

import numpy as np  # noqa: E402

check = Checks()
work = sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
CACHE = os.path.join(work, "pictures")
TASK = "test/animal/4"
ALL_OBS = ("image", "wrist_image", "state", "first_image", "depth", "segmentation", "point_cloud",
           "tcp_pose")

if len(sys.argv) > 3 and sys.argv[3] == "--gymnasium-child":
    # Run with the stand-in gymnasium first on sys.path: the spaces and Env base are gymnasium's.
    import gymnasium
    import wiser
    env = wiser.make_env(TASK, obs=("state", "point_cloud"), picture_cache=CACHE)
    check(isinstance(env, gymnasium.Env), "with gymnasium: Env is a gymnasium.Env")
    check(isinstance(env.action_space, gymnasium.spaces.Box), "with gymnasium: action_space is a Box")
    check(isinstance(env.observation_space, gymnasium.spaces.Dict), "with gymnasium: a Dict space")
    check(isinstance(env.observation_space["observation/point_cloud"], gymnasium.spaces.Sequence),
          "with gymnasium: the point cloud is a stacked Sequence")
    wrapped = gymnasium.Wrapper(env)
    obs, info = wrapped.reset(seed=1)
    obs, reward, terminated, truncated, info = wrapped.step(env.action_space.sample())
    check(obs["observation/state"].shape == (9,) and info["step"] == 1,
          "with gymnasium: a gymnasium.Wrapper steps the env")
    check(hasattr(env, "np_random"), "with gymnasium: reset(seed=) seeds gymnasium's np_random")
    check.finish()

import wiser  # noqa: E402

check(wiser.spaces.HAVE_GYMNASIUM is False, "without gymnasium: wiser imports and uses its own spaces")

# Reset and step: keys, dtypes, shapes, zero-copy arrays.
env = wiser.make_env(TASK, obs=ALL_OBS, picture_cache=CACHE)
obs, info = env.reset(seed=0)
expected = {"observation/image": ("uint8", (224, 448, 3)),
            "observation/wrist_image": ("uint8", (128, 128, 3)),
            "observation/state": ("float32", (9,)),
            "observation/first_image": ("uint8", (224, 448, 3)),
            "observation/depth": ("float32", (224, 448)),
            "observation/segmentation": ("uint16", (224, 448)),
            "observation/point_cloud_rgb": ("uint8", None),
            "observation/point_cloud": ("float32", None),
            "observation/tcp_pose": ("float32", (7,))}
check(sorted(obs) == sorted(expected), "reset: the socket protocol's observation keys",
      f"got {sorted(obs)}")
for key, (dtype, shape) in expected.items():
    a = obs.get(key)
    if a is None:
        continue
    ok_shape = a.shape == shape if shape else (a.ndim == 2 and a.shape[1] == 3 and a.shape[0] > 100)
    check(a.dtype == np.dtype(dtype) and ok_shape, f"reset: {key} is {dtype} {shape or '(N, 3)'}",
          f"got {a.dtype} {a.shape}")
check(obs["observation/point_cloud"].shape == obs["observation/point_cloud_rgb"].shape,
      "reset: point cloud and its colours have N rows each")
image = obs["observation/image"]
check(not image.flags.owndata and image.base is not None,
      "reset: images are numpy arrays over the C++ buffers (no copy)")
check(info["task_id"] == TASK and info["step"] == 0 and info["prompt"] == env.instruction,
      "reset: info names the task, step 0 and the prompt")
for key in ("grasp", "reach", "success", "failure_mode"):
    check(key in info, f"reset: info has {key}")
check(env.observation_space["observation/image"].shape == (224, 448, 3) and
      env.observation_space["observation/image"].dtype == np.uint8, "observation_space: image box")
check(env.action_space.shape == (8,) and env.action_space.dtype == np.float32,
      "action_space: (8,) float32 for pd_joint_pos")
check(float(env.action_space.low[7]) == -1.0 and float(env.action_space.high[7]) == 1.0,
      "action_space: gripper in [-1, 1]")

hold = np.append(obs["observation/state"][:7], 1.0)
result = env.step(hold)
check(isinstance(result, tuple) and len(result) == 5, "step: (obs, reward, terminated, truncated, info)")
obs1, reward, terminated, truncated, info1 = result
check(isinstance(reward, float) and reward == 0.0, "step: sparse reward 0 before success",
      f"{reward!r}")
check(terminated is False and truncated is False, "step: neither terminated nor truncated at step 1")
check(info1["step"] == 1 and info1["failure_mode"] in ("timed_out", "wrong_cube", "wrong_picture",
                                                          "dropped"),
      "step: info has step 1 and a failure mode", f"{info1}")
check(np.array_equal(obs1["observation/first_image"], obs["observation/image"]),
      "step: first_image is the episode's first main frame")
frame = env.render()
check(frame.dtype == np.uint8 and frame.shape == (224, 448, 3), "render: uint8 (224, 448, 3)")
check(np.array_equal(frame, obs1["observation/image"]), "render: the main camera of the current state")
check(env.action_space.contains(env.action_space.sample()), "action_space: sample() is contained")

# Errors name what is valid.
check.raises(ValueError, lambda: env.step(np.zeros(7)), "step: a wrong action shape is refused",
             "must have shape (8,) for control_mode 'pd_joint_pos', got (7,)")
check.raises(ValueError, lambda: env.step(np.zeros((2, 8))), "step: a chunk is refused, naming it",
             "got (2, 8)")
check.raises(ValueError, lambda: wiser.make_env("test/animls/4", picture_cache=CACHE),
             "make_env: an unknown category lists the valid ones", "animal")
check.raises(ValueError, lambda: wiser.make_env("animal-4", picture_cache=CACHE),
             "make_env: a malformed task id names the valid form", "split/category/index")
check.raises(ValueError, lambda: wiser.make_env(TASK, control_mode="pd_ee_delta_pos",
                                                picture_cache=CACHE),
             "make_env: an unknown control mode lists the valid ones",
             "valid: pd_joint_pos, pd_joint_delta_pos, pd_ee_delta_pose")
check.raises(ValueError, lambda: wiser.make_env(TASK, obs=("rgb",), picture_cache=CACHE),
             "make_env: an unknown observation lists the valid ones", "valid: image, wrist_image")
check.raises(ValueError, lambda: wiser.make_env(TASK, reward_mode="shaped", picture_cache=CACHE),
             "make_env: an unknown reward mode lists the valid ones", "valid: sparse, dense")
check.raises(ValueError, lambda: env.reset(options={"strat": "demo"}),
             "reset: an unknown option is named", "strat")

# Determinism: same seed, same actions -> same observation bytes (a demonstration start too).
def rollout(seed, options, steps=6):
    e = wiser.make_env(TASK, obs=("image", "wrist_image", "state", "depth"), picture_cache=CACHE,
                       reward_mode="dense")
    o, _ = e.reset(seed=seed, options=options)
    rng = np.random.default_rng(seed)
    out = [b"".join(o[k].tobytes() for k in sorted(o))]
    rewards = []
    for _ in range(steps):
        a = np.append(o["observation/state"][:7] + rng.normal(0, 0.05, 7), rng.uniform(-1, 1))
        o, r, _, _, _ = e.step(a)
        out.append(b"".join(o[k].tobytes() for k in sorted(o)))
        rewards.append(r)
    return out, rewards


a, ra = rollout(3, None)
b, rb = rollout(3, None)
check(a == b and ra == rb, "determinism: the same seed and actions give the same bytes and rewards")
c, _ = rollout(3, {"start": "demo", "episode": 2})
d, _ = rollout(3, {"start": "demo", "episode": 2})
e, _ = rollout(4, {"start": "demo", "episode": 2})
check(c == d, "determinism: a seeded demonstration start repeats bitwise")
check(c[0] != e[0] and c[0] != a[0], "reset: another seed gives another demonstration start")
check(all(0.0 <= r <= 1.0 for r in ra) and any(r > 0 for r in ra),
      "dense reward: in [0, 1], positive near the cube", f"{ra}")

# Truncation at the episode's last step; stepping past it is an error.
short = wiser.make_env(TASK, obs=("state",), picture_cache=CACHE)
check(short.max_episode_steps == 120, "make_env: 120 steps, the benchmark's episode")
o, _ = short.reset()
flags = [short.step(np.append(o["observation/state"][:7], 1.0))[2:4] for _ in range(120)]
check(all(f == (False, False) for f in flags[:-1]) and flags[-1] == (False, True),
      "truncated exactly at step 120, never terminated")
check.raises(RuntimeError, lambda: short.step(np.zeros(8)), "step after the last one: reset first",
             "call reset()")
check(sorted(short.reset()[0]) == ["observation/state"], "obs=('state',): no image rendered")

# VectorEnv: equal to n single envs bitwise, and next-step auto-reset.
ids = [TASK, "train/animal/1"]
venv = wiser.VectorEnv(2, ids, obs=("image", "state", "tcp_pose"), max_episode_steps=3,
                       picture_cache=CACHE, reward_mode="dense")
singles = [wiser.make_env(t, obs=("image", "state", "tcp_pose"), max_episode_steps=3,
                          picture_cache=CACHE, reward_mode="dense") for t in ids]
vobs, vinfo = venv.reset(seed=5)
sobs = [s.reset(seed=5 + i)[0] for i, s in enumerate(singles)]
check(vobs["observation/image"].shape == (2, 224, 448, 3), "VectorEnv: batched (n, ...) arrays")
check(list(vinfo["task_id"]) == ids and vinfo["prompt"] == [s.instruction for s in singles],
      "VectorEnv: info names each env's task and prompt")
check(wiser.env.DEFAULT_OBS == ("image", "wrist_image", "state"),
      "make_env: the socket's default observation by default (from C++)")
same = all(np.array_equal(vobs[k][i], sobs[i][k]) for k in vobs for i in range(2))
rng = np.random.default_rng(0)
auto_ok = True
for step in range(5):
    actions = np.stack([np.append(sobs[i]["observation/state"][:7] + rng.normal(0, 0.05, 7), 1.0)
                        for i in range(2)])
    vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions)
    for i, s in enumerate(singles):
        if step == 3:  # after truncation at step 3: auto-reset
            o = s.reset()[0]
            r, trunc = 0.0, False
            auto_ok &= vinfo["step"][i] == 0 and not vtrunc[i] and vrew[i] == 0.0
        else:
            o, r, _, trunc, _ = s.step(actions[i])
        same &= all(np.array_equal(vobs[k][i], o[k]) for k in vobs)
        same &= vrew[i] == r and vtrunc[i] == trunc
        sobs[i] = o
    if step == 2:
        auto_ok &= bool(vtrunc.all())
check(same, "VectorEnv(2): observations, rewards and flags equal two single envs bitwise")
check(auto_ok, "VectorEnv: truncated at the last step, next step auto-resets (reward 0, step 0)")
check.raises(ValueError, lambda: venv.step(np.zeros((3, 8))), "VectorEnv: a wrong batch is refused",
             "must have shape (2, 8)")

# End-effector control: pd_ee_delta_pose takes 7 numbers in [-1, 1]; a closed loop on the TCP
# position reaches a goal 9 cm away (the IK of the expert converts each step).
ee = wiser.make_env(TASK, obs=("state", "tcp_pose"), control_mode="pd_ee_delta_pose",
                    picture_cache=CACHE)
check(tuple(ee.action_space.shape) == (7,) and float(ee.action_space.low[0]) == -1.0,
      "pd_ee_delta_pose: a (7,) action space in [-1, 1]", repr(ee.action_space))
obs, _ = ee.reset(seed=0)
goal = obs["observation/tcp_pose"][:3] + np.array([0.05, -0.05, -0.06])
for _ in range(40):
    a = np.zeros(7, np.float32)
    a[:3] = np.clip((goal - obs["observation/tcp_pose"][:3]) / 0.1, -1, 1)
    a[6] = 1.0
    obs, _, _, _, _ = ee.step(a)
miss = float(np.linalg.norm(obs["observation/tcp_pose"][:3] - goal))
check(miss < 1e-3, "pd_ee_delta_pose: a closed loop on the TCP reaches its goal within 1 mm",
      f"{miss * 1000:.2f} mm")
check.raises(ValueError, lambda: ee.step(np.zeros(8)), "pd_ee_delta_pose: 8 numbers are refused",
             "(7,)")
ee.close()

# The second robot: the xArm6's 7 actions and 8-number state, in Env and VectorEnv.
xarm = wiser.make_env(TASK, obs=("image", "state"), robot="xarm6", picture_cache=CACHE)
check(xarm.robot == "xarm6" and xarm.action_space.shape == (7,),
      "robot xarm6: 7 actions (6 joint targets, gripper)", str(xarm.action_space.shape))
xobs, _ = xarm.reset()
check(xobs["observation/state"].shape == (8,), "robot xarm6: the state is 6 arm joints, 2 fingers",
      str(xobs["observation/state"].shape))
hold = np.append(xobs["observation/state"][:6], 1.0)
xobs2, _, _, _, xinfo = xarm.step(hold)
check(xinfo["step"] == 1 and np.abs(xobs2["observation/state"][:6] - hold[:6]).max() < 0.01,
      "robot xarm6: holding the reset targets keeps the arm there")
check(not np.array_equal(xobs["observation/image"], obs1["observation/image"]),
      "robot xarm6: the main camera sees another robot")
check.raises(ValueError, lambda: xarm.step(np.zeros(8)), "robot xarm6: 8 numbers are refused",
             "must have shape (7,)")
xarm.close()
check.raises(ValueError, lambda: wiser.make_env(TASK, robot="ur5", picture_cache=CACHE),
             "make_env: an unknown robot lists the valid ones", "panda, xarm6")
xvec = wiser.VectorEnv(2, TASK, obs=("state",), robot="xarm6", picture_cache=CACHE)
xv, _ = xvec.reset()
check(xv["observation/state"].shape == (2, 8) and xvec.single_action_space.shape == (7,),
      "VectorEnv robot xarm6: batched states (2, 8), 7 actions")
xvec.close()

# The Gymnasium path, in a child with the stand-in gymnasium on sys.path.
env_vars = dict(os.environ)
env_vars["PYTHONPATH"] = os.path.join(HERE, "fake_gymnasium") + os.pathsep + env_vars.get("PYTHONPATH", "")
child = subprocess.run([sys.executable, os.path.abspath(__file__), sys.argv[1],
                        os.path.join(work, "gym"), "--gymnasium-child"],
                       capture_output=True, text=True, env=env_vars, timeout=300)
print(child.stdout, end="")
check(child.returncode == 0, "with gymnasium: every check passed", child.stderr[-1500:])
check.finish()
