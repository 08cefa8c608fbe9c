#!/usr/bin/python3
"""A policy server for adapter_test.py: holds the arm at the reset pose and closes the gripper in
whatever convention the test names, and logs the keys, shapes and dtypes of every observation.

usage: adapter_server.py --log FILE [--port 0] [--metadata JSON] [--gripper VALUE] [--joint1 RAD]

Metadata is {"replan_steps": 120} updated with --metadata. Each reply is one chunk of 120 rows: the
reset arm joints (joint 1 at --joint1 if given) and the gripper column at --gripper (default 1.0:
closed for the droid and libero conventions). --log appends one JSON line per query:
{"keys": {key: [shape, dtype]}}.
"""
import argparse
import json
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import numpy as np  # noqa: E402

import wiser_policy  # noqa: E402


class Hold(wiser_policy.BasePolicy):
    def __init__(self, metadata, log_path, gripper, joint1):
        super().__init__(metadata)
        self.log_path, self.gripper, self.joint1 = log_path, gripper, joint1

    def infer(self, obs):
        keys = {k: [list(v.shape), v.dtype.str] if isinstance(v, np.ndarray) else [None, "str"]
                for k, v in obs.items()}
        with open(self.log_path, "a") as f:
            f.write(json.dumps({"keys": keys}) + "\n")
        row = np.array(list(wiser_policy.RESET_STATE[:7]) + [self.gripper])
        if self.joint1 is not None:
            row[0] = self.joint1
        return {"actions": np.tile(row, (120, 1))}


def main():
    parser = argparse.ArgumentParser(description="A policy server for the adapter test.")
    parser.add_argument("--port", type=int, default=0)
    parser.add_argument("--metadata", default="{}")
    parser.add_argument("--log", required=True)
    parser.add_argument("--gripper", type=float, default=1.0)
    parser.add_argument("--joint1", type=float, default=None)
    args = parser.parse_args()
    metadata = {"replan_steps": 120}
    metadata.update(json.loads(args.metadata))
    wiser_policy.serve(Hold(metadata, args.log, args.gripper, args.joint1), "127.0.0.1", args.port)


if __name__ == "__main__":
    main()
