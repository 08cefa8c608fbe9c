#!/usr/bin/python3
"""Example policy that dials in to `wiser serve` (wiser listens, the policy connects).

    wiser serve --port 8765 --split test --categories animal --run-dir out/hold
    /usr/bin/python3 policies/python/examples/dial_in_client.py --url ws://127.0.0.1:8765

Runs the HoldPolicy of openpi_style_server.py (put your model there). Exits 0 when wiser ends the
evaluation (close code 1000), 1 if it cannot reach wiser, gives up after repeated drops, or episodes
it served ended in error (wiser_policy.EvaluationError).
"""
import argparse
import logging
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import wiser_policy  # noqa: E402
from openpi_style_server import HoldPolicy  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default="ws://127.0.0.1:8000",
                        help="where wiser serve listens (default ws://127.0.0.1:8000, wiser serve's "
                             "default port)")
    parser.add_argument("--replan-steps", type=int, default=20,
                        help="rows per chunk, declared as replan_steps in the metadata (default 20)")
    parser.add_argument("--connect-timeout", type=float, default=60.0,
                        help="seconds to keep retrying while wiser does not listen (default 60)")
    args = parser.parse_args()
    if args.replan_steps < 1:
        parser.error(f"--replan-steps must be >= 1, got {args.replan_steps}")
    return dial(HoldPolicy(args.replan_steps), args.url, args.connect_timeout)


def dial(policy, url, connect_timeout, name="dial_in_client"):
    """Dials `policy` in to wiser serve at `url` with INFO logging: 0 when wiser ends the
    evaluation cleanly, 1 (and the reason on stderr) if it cannot reach wiser, gives up, or
    episodes it served ended in error (EvaluationError is a ConnectionError)."""
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    logging.getLogger("websockets").setLevel(logging.WARNING)
    try:
        wiser_policy.dial_in(policy, url, connect_timeout=connect_timeout)
    except ConnectionError as error:
        print(f"{name}: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
