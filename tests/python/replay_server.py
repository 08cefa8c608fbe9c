#!/usr/bin/python3
"""A policy that replays logged episodes, for e2e_test.py; also checks every observation it gets.

usage: replay_server.py --episodes RUN/episodes.jsonl (--port P [--host H] | --dial URL)
                        [--observations first_image,depth,...] [--no-wrist] [--episode-events]
                        [--log FILE] [--fail-at TASK_ID@STEP] [--robot panda|xarm6]

Each query (task id, episode, step) is answered with the logged actions [step : step + 20] as a
float64 array, so a replay through wiser is exact. Metadata declares replan_steps 20 and whatever the
flags ask for. An observation that breaks the spec (missing key, wrong shape/dtype, an unrequested
optional key, a prompt other than the logged instruction) raises: wiser then records server_error with
the message as detail. --log appends one JSON line per request: endpoint, task id, episode, step, keys.
--fail-at answers the query of that task at that step with NaN actions (wiser: non_finite_action), so
the episode ends in error with the metrics it had reached by then. --robot (default panda) is the
robot wiser must say it simulates (`wiser/robot`): its state size (9 Panda, 8 xArm6) is checked and
its action width (8, 7) is what the logged rows (padded to 8 numbers) are cut to.
"""
import argparse
import json
import logging
import os
import sys
import threading

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import numpy as np  # noqa: E402

import wiser_policy  # noqa: E402

REPLAN_STEPS = 20
H, W = 224, 448
ARM_JOINTS = {"panda": 7, "xarm6": 6}


def expect(condition, message):
    if not condition:
        raise ValueError(f"replay_server: bad observation: {message}")


def expect_array(obs, key, dtype, shape):
    """`shape` entries of None match any size."""
    expect(key in obs, f"missing {key}")
    value = obs[key]
    expect(isinstance(value, np.ndarray), f"{key} is {type(value).__name__}, not an ndarray")
    expect(value.dtype == dtype, f"{key} dtype {value.dtype}, expected {np.dtype(dtype)}")
    expect(len(value.shape) == len(shape) and
           all(s is None or s == v for s, v in zip(shape, value.shape)),
           f"{key} shape {value.shape}, expected {shape}")
    return value


class ReplayPolicy(wiser_policy.BasePolicy):
    def __init__(self, episodes, observations, wrist, events, fail_at=None, robot="panda"):
        metadata = {"replan_steps": REPLAN_STEPS}
        if observations:
            metadata["wiser/observations"] = list(observations)
        if not wrist:
            metadata["needs_wrist_camera"] = False
        if events:
            metadata["wiser/episode_events"] = True
        metadata["wiser-test/unknown-key"] = "wiser must ignore this"
        super().__init__(metadata)
        self.episodes, self.observations, self.wrist = episodes, set(observations), wrist
        self.fail_at = fail_at  # (task id, step) answered with NaN actions, or None
        self.robot, self.arm = robot, ARM_JOINTS[robot]

    def episode(self, request):
        key = (request.get("wiser/task_id"), request.get("wiser/episode"))
        expect(key in self.episodes, f"no logged episode for task {key[0]!r} episode {key[1]!r}")
        return self.episodes[key]

    def reset(self, info):
        record = self.episode(info)
        expect(info.get("prompt") == record["instruction"],
               f"reset prompt {info.get('prompt')!r} != logged {record['instruction']!r}")

    def infer(self, obs):
        expect_array(obs, "observation/image", np.uint8, (H, W, 3))
        expect(obs.get("wiser/robot") == self.robot,
               f"wiser/robot {obs.get('wiser/robot')!r}, expected {self.robot!r}")
        state = expect_array(obs, "observation/state", np.float32, (self.arm + 2,))
        expect(np.isfinite(state).all(), f"observation/state not finite: {state}")
        fingers = state[self.arm:]
        expect(((fingers > -0.005) & (fingers < 0.045)).all(), f"finger positions {fingers}")
        if self.wrist:
            expect_array(obs, "observation/wrist_image", np.uint8, (128, 128, 3))
        else:
            expect("observation/wrist_image" not in obs, "wrist image sent though not needed")
        optional = {"first_image": ["observation/first_image"], "depth": ["observation/depth"],
                    "segmentation": ["observation/segmentation"], "tcp_pose": ["observation/tcp_pose"],
                    "point_cloud": ["observation/point_cloud", "observation/point_cloud_rgb"]}
        for name, keys in optional.items():
            if name not in self.observations:
                for key in keys:
                    expect(key not in obs, f"{key} sent though not requested")
        if "first_image" in self.observations:
            expect_array(obs, "observation/first_image", np.uint8, (H, W, 3))
            if obs["wiser/step"] == 0:
                expect(np.array_equal(obs["observation/first_image"], obs["observation/image"]),
                       "first_image differs from image at step 0")
        if "depth" in self.observations:
            depth = expect_array(obs, "observation/depth", np.float32, (H, W))
            expect(np.isfinite(depth).all() and (depth >= 0).all() and depth.max() > 0,
                   f"depth range [{depth.min()}, {depth.max()}]")
        if "segmentation" in self.observations:
            expect_array(obs, "observation/segmentation", np.uint16, (H, W))
        if "point_cloud" in self.observations:
            cloud = expect_array(obs, "observation/point_cloud", np.float32, (None, 3))
            rgb = expect_array(obs, "observation/point_cloud_rgb", np.uint8, (None, 3))
            expect(cloud.shape[0] == rgb.shape[0], f"{cloud.shape[0]} points, {rgb.shape[0]} colours")
            expect(cloud.shape[0] > 0 and np.isfinite(cloud).all(), "empty or non-finite point cloud")
        if "tcp_pose" in self.observations:
            pose = expect_array(obs, "observation/tcp_pose", np.float32, (7,))
            expect(abs(np.linalg.norm(pose[3:]) - 1) < 1e-3, f"tcp_pose quaternion {pose[3:]}")
        for key, kind in (("prompt", str), ("wiser/task_id", str), ("wiser/episode", int),
                          ("wiser/step", int)):
            expect(isinstance(obs.get(key), kind) and not isinstance(obs.get(key), bool),
                   f"{key} is {obs.get(key)!r}, expected {kind.__name__}")
        record = self.episode(obs)
        expect(obs["prompt"] == record["instruction"],
               f"prompt {obs['prompt']!r} != logged {record['instruction']!r}")
        step = obs["wiser/step"]
        rows = record["actions"][step:step + REPLAN_STEPS]
        expect(0 <= step and rows, f"query at step {step}: nothing logged there")
        actions = np.array(rows, dtype=np.float64)[:, :self.arm + 1]
        if self.fail_at == (obs["wiser/task_id"], step):
            actions[:] = np.nan
        return {"actions": actions, "policy_timing": {"replay_ms": 0.0}}


def install_request_log(path):
    """Log each raw request (before the policy sees it) to `path`, one JSON line per request."""
    respond = wiser_policy._respond
    lock = threading.Lock()

    def logging_respond(policy, frame):
        try:
            request = wiser_policy.unpackb(frame)
            line = {"endpoint": request.get("endpoint"), "task_id": request.get("wiser/task_id"),
                    "episode": request.get("wiser/episode"), "step": request.get("wiser/step"),
                    "keys": sorted(request)}
        except Exception as error:  # the real _respond reports it to wiser
            line = {"undecodable": repr(error)}
        with lock, open(path, "a") as f:
            f.write(json.dumps(line) + "\n")
        return respond(policy, frame)
    wiser_policy._respond = logging_respond


def main():
    parser = argparse.ArgumentParser(description="Replay logged episodes as a policy.")
    parser.add_argument("--episodes", required=True, help="episodes.jsonl of the run to replay")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--port", type=int, help="serve on this port (0: a free one)")
    where.add_argument("--dial", help="dial in to wiser serve at this ws:// URL")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--observations", default="", help="comma-separated optional observations")
    parser.add_argument("--no-wrist", action="store_true", help="declare needs_wrist_camera false")
    parser.add_argument("--episode-events", action="store_true", help="ask for reset events")
    parser.add_argument("--log", help="append a JSON line per request here")
    parser.add_argument("--fail-at", help="TASK_ID@STEP: answer that query with NaN actions")
    parser.add_argument("--robot", default="panda", choices=sorted(ARM_JOINTS),
                        help="the robot wiser simulates (state and action sizes)")
    args = parser.parse_args()
    fail_at = None
    if args.fail_at:
        task_id, step = args.fail_at.rsplit("@", 1)
        fail_at = (task_id, int(step))
    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    episodes = {}
    with open(args.episodes) as f:
        for line in f:
            record = json.loads(line)
            episodes[(record["task_id"], record["episode"])] = record
    observations = [o for o in args.observations.split(",") if o]
    policy = ReplayPolicy(episodes, observations, not args.no_wrist, args.episode_events, fail_at,
                          args.robot)
    if args.log:
        install_request_log(args.log)
    if args.dial:
        wiser_policy.dial_in(policy, args.dial, connect_timeout=60, max_reconnects=3)
    else:
        wiser_policy.serve(policy, args.host, args.port)


if __name__ == "__main__":
    main()
