#!/usr/bin/python3
"""The dial-in example's HoldPolicy, held at its first query until RUN_DIR/connections.jsonl records
COUNT 'timeout' events (or WAIT_S pass), dialled in by the example's own `dial`.

The hostile-client test runs it as its valid policy: the policy is then still under evaluation when
the idle clients' handshake timeout ends, however fast the episodes run (with a fixed number of
episodes that held only while episodes were slow enough).

    gated_dial_in_client.py URL RUN_DIR COUNT WAIT_S
"""
import json
import os
import sys
import time

from test_support import EXAMPLES

sys.path.insert(0, EXAMPLES)
from dial_in_client import dial  # noqa: E402
from openpi_style_server import HoldPolicy  # noqa: E402


def timeouts(run_dir):
    path = os.path.join(run_dir, "connections.jsonl")
    if not os.path.exists(path):
        return 0
    with open(path) as f:
        return sum(1 for line in f if line.strip() and json.loads(line).get("event") == "timeout")


class GatedHoldPolicy(HoldPolicy):
    def __init__(self, run_dir, count, wait_s):
        super().__init__(20)
        self.run_dir, self.count, self.wait_s = run_dir, count, wait_s
        self.gated = False

    def infer(self, obs):
        if not self.gated:
            self.gated = True
            end = time.monotonic() + self.wait_s
            while timeouts(self.run_dir) < self.count and time.monotonic() < end:
                time.sleep(0.05)
        return super().infer(obs)


def main():
    if len(sys.argv) != 5:
        print(__doc__, file=sys.stderr)
        return 2
    url, run_dir, count, wait_s = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
    return dial(GatedHoldPolicy(run_dir, count, wait_s), url, 60.0, "gated_dial_in_client")


if __name__ == "__main__":
    sys.exit(main())
