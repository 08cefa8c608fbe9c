#!/usr/bin/python3
"""A stateful policy server for run_integrity_test.py: holds the arm still, and checks that its state
(the episode its last reset started) matches every query it answers.

usage: stateful_server.py [--port 0] [--metadata JSON] [--hang-task TASK_ID] [--log FILE]
                          [--out-of-range]

Serves through wiser_policy.serve with an instance (so each connection gets its own copy). Metadata is
{"replan_steps": 20, "wiser/episode_events": true} updated with --metadata. --hang-task never answers
the first query of that task (wiser's step timeout ends the episode, or the test kills wiser). --log
appends one JSON line per request: the instance number, the endpoint, the request's task and episode
and, for queries, whether the instance's state belonged to that episode ("mixed": true if not).
--out-of-range sends joint 1 at 10 rad in the first 3 rows of each chunk and the gripper at 5.0 in
the first row (wiser clamps them into range and counts them).
"""
import argparse
import itertools
import json
import logging
import os
import sys
import threading
import time

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import numpy as np  # noqa: E402

import wiser_policy  # noqa: E402

_instances = itertools.count()
_log_lock = threading.Lock()


class StatefulHold(wiser_policy.BasePolicy):
    def __init__(self, metadata, hang_task, log_path, out_of_range=False):
        super().__init__(metadata)
        self.hang_task, self.log_path, self.out_of_range = hang_task, log_path, out_of_range
        self.instance = None  # numbered on first use, so that each copy gets its own number
        self.episode = None   # (task id, episode) of the last reset: the per-episode state

    def _log(self, line):
        if self.instance is None:
            self.instance = next(_instances)
        if self.log_path:
            with _log_lock, open(self.log_path, "a") as f:
                f.write(json.dumps({"instance": self.instance, **line}) + "\n")

    def reset(self, info):
        self.episode = (info["wiser/task_id"], info["wiser/episode"])
        self._log({"endpoint": "reset", "task_id": self.episode[0], "episode": self.episode[1]})
        time.sleep(0.01)  # a model's reset takes a moment: long enough for another stream to interleave

    def infer(self, obs):
        key = (obs["wiser/task_id"], obs["wiser/episode"])
        self._log({"endpoint": "infer", "task_id": key[0], "episode": key[1],
                   "step": obs["wiser/step"], "mixed": self.episode != key})
        if key[0] == self.hang_task:
            time.sleep(3600)
        row = np.append(obs["observation/state"][:7], 1.0)
        actions = np.tile(row, (20, 1)).astype(np.float32)
        if self.out_of_range:
            actions[:3, 0] = 10.0
            actions[0, 7] = 5.0
        return {"actions": actions}


def main():
    parser = argparse.ArgumentParser(description="A stateful policy server for tests.")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=0)
    parser.add_argument("--metadata", default="{}", help="JSON map merged into the metadata")
    parser.add_argument("--hang-task", default="", help="never answer the first query of this task")
    parser.add_argument("--log", default="", help="append a JSON line per request here")
    parser.add_argument("--out-of-range", action="store_true",
                        help="send joint 1 at 10 rad (3 rows a chunk) and the gripper at 5.0 (1 row)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    metadata = {"replan_steps": 20, "wiser/episode_events": True}
    metadata.update(json.loads(args.metadata))
    wiser_policy.serve(StatefulHold(metadata, args.hang_task, args.log, args.out_of_range), args.host, args.port)


if __name__ == "__main__":
    main()
