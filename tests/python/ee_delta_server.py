#!/usr/bin/python3
"""A policy in an end-effector control mode, for control_mode_test.py.

usage: ee_delta_server.py [--port 0] [--mode pd_ee_delta_pose] [--fail-task TASK_ID]

Declares `control_mode` MODE (and replan_steps 10, the tcp_pose observation) and answers each query
with 10 rows of the mode's width (wiser_policy.action_size): a scripted motion that depends only on
the step (down, sideways, a small turn, the gripper closing halfway through), so a replay through
wiser is exact. --fail-task answers that task's first query with NaN (wiser: non_finite_action), so
its episode ends in error and a resume runs it again.
"""
import argparse
import logging
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import numpy as np  # noqa: E402

import wiser_policy  # noqa: E402

REPLAN_STEPS = 10


class EeDelta(wiser_policy.BasePolicy):
    def __init__(self, mode, fail_task):
        super().__init__({"replan_steps": REPLAN_STEPS, "control_mode": mode,
                          "wiser/observations": ["tcp_pose"], "policy": "ee-delta-test"})
        self.width = wiser_policy.action_size(self.metadata)
        self.fail_task = fail_task

    def infer(self, obs):
        pose = obs["observation/tcp_pose"]
        if pose.shape != (7,) or pose.dtype != np.float32:
            raise ValueError(f"tcp_pose {pose.shape} {pose.dtype}")
        step = int(obs["wiser/step"])
        rows = np.zeros((REPLAN_STEPS, self.width), dtype=np.float64)
        for r in range(REPLAN_STEPS):
            s = step + r
            if self.width == 7:
                # At most 1 cm and 0.02 rad a step, 20 cm in all: within reach, IK converges.
                rows[r, :6] = [0.1 * np.sin(s / 10), 0.05 if s < 40 else -0.02,
                               -0.05 if s < 30 else 0.0, 0.0, 0.0, 0.2 if 50 <= s < 60 else 0.0]
            rows[r, -1] = 1.0 if s < 60 else -1.0
        if obs["wiser/task_id"] == self.fail_task and step == 0:
            rows[0, 0] = np.nan
        return {"actions": rows}


def main():
    parser = argparse.ArgumentParser(description="An end-effector control-mode policy for tests.")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=0)
    parser.add_argument("--mode", default="pd_ee_delta_pose")
    parser.add_argument("--fail-task", default="")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    wiser_policy.serve(EeDelta(args.mode, args.fail_task), args.host, args.port)


if __name__ == "__main__":
    main()
