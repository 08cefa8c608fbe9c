#!/usr/bin/python3
"""`wiser_policy.py check` and wiser's handshake judge metadata from one rule table: the Python
METADATA_RULES must equal the C++ MetadataRules(), and both sides must accept and refuse the same
metadata maps, with the same words.

usage: metadata_rules_test.py METADATA_RULES_TOOL WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import numpy as np  # noqa: E402

import wiser_policy  # noqa: E402
from test_support import Checks  # noqa: E402

tool, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
check = Checks()

rules = json.loads(subprocess.run([tool, "--rules"], capture_output=True, text=True,
                                  check=True).stdout)
python_rules = json.loads(json.dumps(list(wiser_policy.METADATA_RULES)))
check(rules == python_rules, "the C++ and Python rule tables are equal, in the same order",
      f"C++ {rules}\n     Python {python_rules}")

ranges = json.loads(subprocess.run([tool, "--action-ranges"], capture_output=True, text=True,
                                   check=True).stdout)
python_ranges = {mode: [list(r) for r in wiser_policy.action_ranges(mode)]
                 for mode in wiser_policy.CONTROL_MODES}
check(ranges == python_ranges,
      "wiser_policy.action_ranges equals wiser's action bounds in every control mode",
      f"C++ {ranges}\n     Python {python_ranges}")
# check's warning: what wiser would clamp, in the policy's gripper convention.
inside = np.array([[0.0, 0.3, 0.0, -2.0, 0.0, 2.0, 0.7, 1.0]] * 3)
check(wiser_policy.out_of_range(inside) == [], "no warning for an in-range chunk",
      wiser_policy.out_of_range(inside))
outside = inside.copy()
outside[1, 0] = 10.0
outside[2, 7] = 5.0
lines = wiser_policy.out_of_range(outside)
check(len(lines) == 2 and lines[0].startswith("joint 1: 1 of 3 rows outside [-2.8973, 2.8973]")
      and lines[1].startswith("gripper (in wiser's sign): 1 of 3 rows outside [-1, 1]"),
      "joint 1 at +10 rad and gripper 5.0 are named", lines)
fraction = inside.copy()
fraction[:, 7] = [0.0, 0.5, 1.0]  # DROID's closed fraction: all in range
check(wiser_policy.out_of_range(fraction, {"wiser/adapter": "droid"}) == [],
      "a closed fraction in [0, 1] is in range for the droid adapter")
check(wiser_policy.adapter_of({"wiser/adapter": "libero", "wiser/image_size": 256}) ==
      {"keys": "libero", "image_size": 256, "gripper": "close_positive"},
      "a metadata field overrides its preset's")

CASES = [
    {}, {"replan_steps": 20}, {"replan_steps": 1}, {"replan_steps": 120}, {"replan_steps": 0},
    {"replan_steps": 121}, {"replan_steps": 200}, {"replan_steps": -5}, {"replan_steps": 20.0},
    {"replan_steps": "20"}, {"replan_steps": True}, {"replan_steps": None}, {"replan_steps": 2**40},
    {"needs_wrist_camera": False}, {"needs_wrist_camera": "yes"}, {"needs_wrist_camera": 1},
    {"wiser/episode_events": True}, {"wiser/episode_events": [True]},
    {"wiser/observations": []}, {"wiser/observations": ["depth", "tcp_pose", "wrist_image"]},
    {"wiser/observations": ["rgbd"]}, {"wiser/observations": "depth"},
    {"wiser/observations": ["depth", 3]}, {"wiser/observations": ["dépth"]},
    {"wiser/observations": [b"depth"]}, {"wiser/observations": {"depth": True}},
    {"replan_steps": 500, "wiser/observations": ["rgbd"]},  # the first rule that fails is named
    {"needs_wrist_camera": "no", "wiser/episode_events": 2},
    {"policy": "anything", "model": {"nested": [1, 2.5]}, "bytes": b"\0\1"},  # unknown keys: ignored
    {"replan_steps": np.int64(30)},
    {"wiser/adapter": "droid"}, {"wiser/adapter": "libero", "wiser/image_size": 256},
    {"wiser/adapter": "DROID"}, {"wiser/adapter": ["droid"]}, {"wiser/image_size": 2000},
    {"wiser/gripper": "closed_fraction"}, {"wiser/gripper": "inverted"}, {"wiser/image_size": 0},
    {"control_mode": "pd_ee_delta_pose"}, {"control_mode": "OSC_POSE"}, {"control_mode": "osc"},
    {"control_mode": 3}, {"control_mode": ["pd_joint_pos"]}, {"control_mode": "Pd_Joint_Pos"},
]
files = []
for i, case in enumerate(CASES):
    path = os.path.join(work, f"case{i:02d}.msgpack")
    with open(path, "wb") as f:
        f.write(wiser_policy.packb(case))
    files.append(path)
lines = subprocess.run([tool, *files], capture_output=True, text=True, check=True).stdout.splitlines()
verdicts = [json.loads(line) for line in lines]
check(len(verdicts) == len(CASES), "the tool judged every case", f"{len(verdicts)} of {len(CASES)}")
for case, verdict in zip(CASES, verdicts):
    decoded = wiser_policy.unpackb(wiser_policy.packb(case))  # what a server's client would see
    problem = wiser_policy.metadata_problem(decoded)
    cpp = None if verdict["ok"] else verdict["error"]
    check(problem == cpp, f"same verdict for {case!r:.70}", f"C++ {cpp!r}\n     Python {problem!r}")

check.finish()
