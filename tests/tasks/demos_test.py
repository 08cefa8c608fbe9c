#!/usr/bin/python3
"""End-to-end test of `wiser demos`: layout read back with h5py, resume, and
that an interrupted write never leaves a file that looks complete.

usage: demos_test.py WISER_BINARY WORK_DIR
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

wiser, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
cache = os.path.join(work, "pictures")
failures = []
checks = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what)
    checks.append(what)
    if not condition:
        failures.append(what)


def demos(out, *args):
    cmd = [wiser, "demos", "--out", out, "--picture-cache", cache, "--jobs", "1", *args]
    return subprocess.run(cmd, capture_output=True, text=True)


# 1. Two test tasks: the layout, read with h5py.
out = os.path.join(work, "demos")
run = demos(out, "--split", "test", "--categories", "fruit", "--filter", r"test/fruit/(2|9)$")
check(run.returncode == 0, "demos exits 0" + ("" if run.returncode == 0 else ": " + run.stderr[-300:]))
path = os.path.join(out, "fruit_test.h5")
check(os.path.exists(path) and not os.path.exists(path + ".partial"), "one complete file")
with h5py.File(path, "r") as f:
    check(f.attrs["schema_version"] == 1, "schema_version attribute")
    check(f.attrs["category"] == "fruit" and f.attrs["split"] == "test", "category and split")
    segments = json.loads(f.attrs["segments"])
    check(any(s["name"].startswith("cube/") for s in segments), "segments attribute names cubes")
    check(sorted(f.keys()) == ["task_02_start_0", "task_09_start_0"], "one group per trajectory")
    g = f["task_09_start_0"]
    check(g["main_rgb"].shape == (120, 224, 448, 3) and g["main_rgb"].dtype == np.uint8,
          "main_rgb [120, 224, 448, 3] uint8")
    check(g["wrist_rgb"].shape == (120, 128, 128, 3), "wrist_rgb [120, 128, 128, 3]")
    check(g["main_robot_only_rgb"].shape == (120, 224, 448, 3), "robot-only frames")
    check(g["main_segmentation"].shape == (120, 224, 448) and
          g["main_segmentation"].dtype == np.uint16, "segmentation uint16")
    check(g["joint_positions"].shape == (120, 9), "joint_positions [120, 9]")
    check(g["actions"].shape == (120, 8) and g["actions"].dtype == np.float64, "actions float64")
    check(g["tcp_pose"].shape == (120, 7), "tcp_pose [120, 7]")
    check(g.attrs["task_id"] == "test/fruit/9", "task_id attribute")
    check(g.attrs["instruction"].startswith("Pick up "), "instruction attribute")
    check(g.attrs["outcome"] == "success" and g["success"][-1] == 1, "the expert succeeded")
    check(g.attrs["physics_version"] == 2, "physics_version attribute (the latest)")
    check(int(g["grasp"][-1]) == 1, "grasping at the end")
    robot_only = g["main_robot_only_rgb"][0]
    check(robot_only[0, 0].tolist() == [0, 0, 0] and robot_only.max() > 100,
          "robot-only frame: black background, robot drawn")
    # Robot-only frames are stored in 56 x 64 tiles; all-black tiles are not
    # written and read back as the fill value 0 (tasks/demo_file.h).
    robot_ds = g["main_robot_only_rgb"]
    check(robot_ds.chunks == (1, 56, 64, 3) and robot_ds.fillvalue == 0,
          "robot-only chunks are 56 x 64 tiles with fill value 0")
    written = robot_ds.id.get_num_chunks()
    check(0 < written < 120 * 28, f"black robot-only tiles are not stored ({written} of {120 * 28})")
    frames = robot_ds[:]
    tiles = frames.reshape(120, 4, 56, 7, 64, 3).max(axis=(2, 4, 5))
    check(int((tiles > 0).sum()) == written, "exactly the tiles with a robot pixel are stored")
    check(g["main_rgb"].chunks == (1, 224, 448, 3), "main_rgb: one frame per chunk")
    first, last = g["main_rgb"][0], g["main_rgb"][-1]
    check(np.abs(first.astype(int) - last.astype(int)).mean() > 0.5, "frames change over the episode")
    start = g.attrs["start_joint_positions"]
    check(np.allclose(start, g["joint_positions"][0]), "frame 0 is the start state")
index = json.load(open(os.path.join(out, "index.json")))
entry = index["files"][0]
check(entry["file"] == "fruit_test.h5" and len(entry["trajectories"]) == 2, "index.json lists both")

# 2. Re-running resumes: the finished file is kept untouched.
mtime = os.path.getmtime(path)
run = demos(out, "--split", "test", "--categories", "fruit", "--filter", r"test/fruit/(2|9)$")
check(run.returncode == 0 and "2 already done, 0 to record" in run.stderr, "re-run keeps it")
check(os.path.getmtime(path) == mtime, "file not rewritten")

# 3. kill -9 in the middle of a file: only a .partial is left, never a
#    complete-looking file; the re-run redoes it.
out2 = os.path.join(work, "killed")
cmd = [wiser, "demos", "--out", out2, "--picture-cache", cache, "--jobs", "1", "--split", "train",
       "--categories", "fruit", "--filter", r"train/fruit/(0|1)$"]
proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
partial = os.path.join(out2, "fruit_train.h5.partial")
deadline = time.time() + 60
while time.time() < deadline and not os.path.exists(partial):
    time.sleep(0.05)
time.sleep(1.0)
proc.send_signal(signal.SIGKILL)
proc.wait()
check(os.path.exists(partial), "a partial file while writing")
check(not os.path.exists(os.path.join(out2, "fruit_train.h5")), "no complete-looking file")
run = subprocess.run(cmd, capture_output=True, text=True)
check(run.returncode == 0 and "12 to record" in run.stderr, "re-run redoes the file")
with h5py.File(os.path.join(out2, "fruit_train.h5"), "r") as f:
    check(len(f.keys()) == 12, "6 demos per train task")
    starts = [tuple(f[k].attrs["start_joint_positions"]) for k in sorted(f.keys())]
    check(len(set(starts)) == 11, "5 noisy starts per task, 1 shared reset start")
check(not os.path.exists(partial), "partial gone after completion")

print(f"{len(checks) - len(failures)} passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
