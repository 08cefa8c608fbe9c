#!/usr/bin/python3
"""The second robot end to end: an xArm6 run of an external policy over the socket, verified by replay.

usage: xarm6_socket_test.py WISER_BINARY WORK_DIR

  (a) wiser eval --robot xarm6 --policy expert on two tasks      -> run A (7-number actions, padded
      to 8 in the record; the header names the robot and its URDF digest)
  (b) replay_server.py --robot xarm6 (serve) + wiser eval --robot xarm6 --policy ws://   -> run B == A;
      the server checks every observation says wiser/robot xarm6 and carries an 8-number state
  (c) wiser replay B -> VERIFIED; wiser replay B --robot panda refuses (exit 1, names both robots)
  (d) resuming B with --robot panda is refused (config.robot differs)
  (e) --robot bogus is a usage error (exit 2) naming the value and the valid robots, and so is the
      MuJoCo peer of `wiser bench sim`, which models the Panda only
"""
import hashlib
import json
import os
import sys

sys.dont_write_bytecode = True
from test_support import (PYTHON, HERE, ROOT, Background, Checks, fresh_work,  # noqa: E402
                          read_episodes, run, run_out, tail)

RUN_S = 300
wiser, work, cache = fresh_work(sys.argv)
check = Checks()
TASKS = ["--split", "train", "--filter", r"^train/animal/(1|11)$", "--picture-cache", cache]


def ok(what, code, stderr):
    return check(code == 0, f"{what}: exit 0", f"exit {code}\n     {tail(stderr)}")


# (a) The expert on the xArm6.
run_a = os.path.join(work, "A")
code, stderr, _ = run([wiser, "eval", "--robot", "xarm6", "--policy", "expert", *TASKS,
                       "--run-dir", run_a], RUN_S)
ok("A xarm6 expert", code, stderr)
A = read_episodes(run_a)
check(len(A) == 2, "A: two episodes", f"{len(A)} records")
for r in A:
    check(r.get("outcome") == "success", f"A {r['task_id']}: the expert succeeds on the xArm6",
          repr(r.get("detail") or r.get("metrics")))
    actions = r.get("actions", [])
    check(actions and all(len(a) == 8 and a[7] == 0.0 for a in actions),
          f"A {r['task_id']}: rows of 7 numbers padded to 8")
    start = r.get("start_joints", [])
    check(len(start) == 9 and start[6] == 0.0 and abs(start[7] - 0.0425) < 1e-12,
          f"A {r['task_id']}: start_joints in the shared layout", repr(start))
with open(os.path.join(run_a, "run.json")) as f:
    header = json.load(f)
check(header["config"].get("robot") == "xarm6", "A: run.json config.robot is xarm6",
      repr(header["config"].get("robot")))
digest = header["context"].get("robot_urdf_sha256", "")
with open(os.path.join(ROOT, "scenes", "robots", "xarm6", "xarm6.urdf"), "rb") as f:
    expected = "sha256:" + hashlib.sha256(f.read()).hexdigest()
check(digest == expected, "A: run.json context.robot_urdf_sha256 is the xArm6 URDF's SHA-256",
      f"{digest!r} vs {expected!r}")

# (b) The same actions from an external policy over the socket.
server = Background([PYTHON, "-B", os.path.join(HERE, "replay_server.py"), "--episodes",
                     os.path.join(run_a, "episodes.jsonl"), "--port", "0", "--robot", "xarm6"],
                    "replay server")
port = server.port()
run_b = os.path.join(work, "B")
if check(port is not None, "B: replay server prints its port", server.stderr()):
    code, stderr, _ = run([wiser, "eval", "--robot", "xarm6", "--policy", f"ws://127.0.0.1:{port}",
                           *TASKS, "--run-dir", run_b], RUN_S)
    ok("B xarm6 over the socket", code, stderr)
    B = read_episodes(run_b)
    check(len(B) == len(A) and all(b.get("outcome") == "success" for b in B),
          "B: every episode succeeds", repr([(b.get("outcome"), b.get("detail")) for b in B]))
    by_task = {r["task_id"]: r for r in A}
    for b in B:
        a = by_task.get(b["task_id"], {})
        check(b.get("final_state_hash") == a.get("final_state_hash") and
              b.get("actions") == a.get("actions"),
              f"B {b['task_id']}: same actions and final state as the expert's run A")
server.stop()

# (c) Replay verifies B with the run's robot and refuses another.
code, out, err = run_out([wiser, "replay", run_b, "--jobs", "1"], RUN_S)
check(code == 0 and "VERIFIED" in out and "(xarm6, physics v2)" in out, "C: wiser replay B verifies",
      tail(out + err))
code, out, err = run_out([wiser, "replay", run_b, "--robot", "panda"], RUN_S)
check(code == 1 and "is a log of robot 'xarm6', not of --robot panda" in err,
      "C: wiser replay --robot panda refuses the xArm6 log (exit 1)", f"exit {code}: {tail(err)}")

# Reports name the robot: the site's Policy cell, report.json and the Markdown report.
site = os.path.join(work, "site")
code, _, err = run_out([wiser, "web", run_b, "--out", site], RUN_S)
index = open(os.path.join(site, "index.html")).read() if code == 0 else ""
check('title="robot: xarm6">xarm6</span>' in index, "C: the leaderboard's Policy cell shows the robot",
      tail(err))
report_dir = os.path.join(work, "report")
code, _, err = run_out([wiser, "report", run_b, "--format", "json", "--out", report_dir], RUN_S)
report = json.load(open(os.path.join(report_dir, "report.json"))) if code == 0 else {}
check(report.get("runs", [{}])[0].get("robot") == "xarm6", "C: report.json names the robot",
      tail(err))
code, out, err = run_out([wiser, "report", run_b], RUN_S)
check(code == 0 and "- Robot: xarm6" in out, "C: the Markdown report names the robot", tail(out + err))

# (d) A resume with another robot is refused.
code, out, err = run_out([wiser, "eval", "--robot", "panda", "--policy", "expert", *TASKS,
                          "--run-dir", run_a], RUN_S)
check(code == 1 and "different config" in err and "config.robot" in err,
      "D: resuming the xArm6 run as the Panda is refused", f"exit {code}: {tail(err)}")

# (e) A bad robot name.
for command in (["eval", "--policy", "expert"], ["expert"], ["grasp-check"], ["render"]):
    code, out, err = run_out([wiser, *command, "--robot", "bogus"], 60)
    check(code == 2 and "--robot: 'bogus' is invalid; valid: panda, xarm6" in err,
          f"E: wiser {command[0]} --robot bogus is a usage error", f"exit {code}: {tail(err)}")

code, out, err = run_out([wiser, "bench", "sim", "--robot", "xarm6", "--peer", "mujoco"], 120)
check(code == 2 and "the MuJoCo peer models the Panda only; got --robot xarm6" in err,
      "E: wiser bench sim --robot xarm6 --peer mujoco is a usage error", f"exit {code}: {tail(err)}")

check.finish()
