#!/usr/bin/python3
"""Example policy server for `wiser eval --policy ws://HOST:PORT` (openpi-style: the policy serves).

    /usr/bin/python3 policies/python/examples/openpi_style_server.py --port 8000
    wiser eval --policy ws://127.0.0.1:8000 --split test --categories animal --run-dir out/hold

HoldPolicy keeps the arm where it is with the gripper open, so it never succeeds: replace the marked
part of `infer` with your model. Stop the server with Ctrl-C (exits 0).
"""
import argparse
import logging
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import wiser_policy  # noqa: E402


class HoldPolicy(wiser_policy.BasePolicy):
    """Answers every observation with a chunk that holds the current arm joints, gripper open."""

    def __init__(self, replan_steps=20):
        super().__init__({
            "replan_steps": replan_steps,     # rows of each chunk wiser executes before asking again
            "needs_wrist_camera": True,       # False: wiser omits observation/wrist_image
            "wiser/observations": [],         # e.g. ["depth", "tcp_pose"] for extra observations
            "wiser/episode_events": True,     # call reset() at each episode start
        })
        self.replan_steps = replan_steps
        self.prompt = None

    def reset(self, info):
        # A new episode starts: clear the model's history, action queue, ...
        self.prompt = info["prompt"]

    def infer(self, obs):
        image = obs["observation/image"]              # (224, 448, 3) uint8 RGB, main camera
        wrist = obs["observation/wrist_image"]        # (128, 128, 3) uint8 RGB, wrist camera
        state = obs["observation/state"]              # (9,) float32: 7 arm joints (rad), 2 fingers (m)
        prompt = obs["prompt"]                        # the instruction, e.g. "Pick up ..."
        del image, wrist, prompt

        # ---- Your model goes here: map (images, state, prompt) to an (H, 8) chunk. ----------------
        arm_targets = state[:7]                       # absolute joint-position targets (rad)
        gripper = 1.0                                 # +1 open, -1 closed
        row = np.append(arm_targets, gripper)
        actions = np.tile(row, (self.replan_steps, 1)).astype(np.float32)
        # --------------------------------------------------------------------------------------------

        return {"actions": actions}                   # (H, 8) float32 or float64, rows at 20 Hz


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="0.0.0.0", help="address to listen on (default 0.0.0.0)")
    parser.add_argument("--port", type=int, default=8000, help="port (default 8000; 0 picks a free one)")
    parser.add_argument("--replan-steps", type=int, default=20,
                        help="rows per chunk, declared as replan_steps in the metadata (default 20)")
    args = parser.parse_args()
    if args.replan_steps < 1:
        parser.error(f"--replan-steps must be >= 1, got {args.replan_steps}")
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    logging.getLogger("websockets").setLevel(logging.WARNING)
    wiser_policy.serve(HoldPolicy(args.replan_steps), args.host, args.port)


if __name__ == "__main__":
    main()
