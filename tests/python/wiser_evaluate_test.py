#!/usr/bin/python3
"""wiser.evaluate (python/wiser/evaluation.py): a Python policy through the benchmark's runner.

  (a) tests/python/numpy_policy.py in-process: wiser.evaluate(NumpyPolicy, jobs=2)  -> run P
  (b) the same class served (wiser_policy.serve) + wiser eval --policy ws:// --jobs 2 -> run S
  P and S: the same episodes, actions and final_state_hash; `wiser replay P` verifies P and
  `wiser leaderboard` lists it;
  a policy that raises ends its episodes in server_error with the traceback.

usage: wiser_evaluate_test.py WISER_BINARY WORK_DIR   (PYTHONPATH with build/python)
"""
import json
import os
import shutil
import sys

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from test_support import (PYTHON, Background, Checks, read_episodes, run, run_out,  # noqa: E402
                          tail)

import numpy as np  # noqa: E402

import wiser  # noqa: E402
from numpy_policy import NumpyPolicy  # noqa: E402

wiser_bin, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
check = Checks()
cache = os.path.join(work, "pictures")
FILTER = r"^test/(animal/(0|7)|country/3)$"

run_p = os.path.join(work, "P")
result = wiser.evaluate(NumpyPolicy, split="test", filter=FILTER, jobs=2, run_dir=run_p,
                        picture_cache=cache, frames=False)
check(result["planned"] == 3 and result["episodes"] == 3 and result["errors"] == 0 and
      result["exit_code"] == 0, "evaluate: 3 planned episodes, all recorded, no error", f"{result}")
check(result["label"] == "numpy-test", "evaluate: the run's label is the metadata's policy",
      result["label"])
records_p = {r["task_id"]: r for r in read_episodes(run_p)}
check(all(len(r.get("actions", [])) == 120 for r in records_p.values()),
      "evaluate: 120 executed actions per episode")
check(all([q["step"] for q in r["queries"]] == list(range(0, 120, 10)) for r in records_p.values()),
      "evaluate: replan_steps 10 from the metadata (a query every 10 steps)")

server = Background([PYTHON, os.path.join(HERE, "numpy_policy.py"), "--port", "0"], "numpy server")
port = server.port()
check(port is not None, "socket: the numpy policy serves", server.stderr())
run_s = os.path.join(work, "S")
code, stderr, _ = run([wiser_bin, "eval", "--policy", f"ws://127.0.0.1:{port}", "--run-dir", run_s,
                       "--split", "test", "--filter", FILTER, "--jobs", "2", "--picture-cache",
                       cache, "--frames=false"], 600)
server.stop()
check(code == 0, "socket: wiser eval exits 0", tail(stderr))
records_s = {r["task_id"]: r for r in read_episodes(run_s)}
check(sorted(records_s) == sorted(records_p), "socket: the same episodes as evaluate",
      f"{sorted(records_s)} vs {sorted(records_p)}")
for task in sorted(records_p):
    p, s = records_p[task], records_s.get(task, {})
    check(p.get("actions") == s.get("actions"), f"{task}: evaluate's actions equal the socket's")
    check(p.get("final_state_hash") == s.get("final_state_hash") and p.get("metrics") == s.get("metrics"),
          f"{task}: final_state_hash and metrics equal the socket's",
          f"{p.get('final_state_hash')} vs {s.get('final_state_hash')}")

code, stderr, _ = run([wiser_bin, "replay", run_p], 600)
check(code == 0, "wiser replay verifies evaluate's run folder", tail(stderr))

board = os.path.join(work, "board")
shutil.copytree(run_p, os.path.join(board, "P"))
code, out, stderr = run_out([wiser_bin, "leaderboard", board, "--picture-cache", cache], 600)
check(code == 0 and "numpy-test" in out, "wiser leaderboard lists evaluate's run",
      f"exit {code}; {tail(stderr)}")

again = wiser.evaluate(NumpyPolicy, split="test", filter=FILTER, jobs=2, run_dir=run_p,
                       picture_cache=cache, frames=False)
check(again["episodes_run"] == 0 and again["episodes_kept"] == 3,
      "evaluate: the same run_dir resumes (nothing left to run)", f"{again}")


def broken(obs):
    raise RuntimeError("model exploded")


run_e = os.path.join(work, "E")
failed = wiser.evaluate(broken, split="test", filter=r"^test/animal/0$", jobs=1, run_dir=run_e,
                        picture_cache=cache, frames=False)
records_e = read_episodes(run_e)
check(failed["exit_code"] == 1 and records_e and records_e[0]["reason"] == "server_error" and
      "model exploded" in records_e[0]["detail"],
      "evaluate: a policy that raises ends in server_error with its message", f"{records_e[:1]}")


def hold(obs):
    return np.append(obs["observation/state"][:7], 1.0)[None, :]


run_f = os.path.join(work, "F")
fn = wiser.evaluate(hold, split="test", filter=r"^test/animal/0$", jobs=1, run_dir=run_f,
                    picture_cache=cache, frames=False)
check(fn["exit_code"] == 0 and fn["episodes"] == 1, "evaluate: a plain function obs -> (H, 8) works",
      f"{fn}")
check.raises(ValueError, lambda: wiser.evaluate(hold, run_dir=os.path.join(work, "G"),
                                                categories=["animls"], picture_cache=cache),
             "evaluate: an unknown category lists the valid ones", "animal")


def hold_xarm6(obs):
    return np.append(obs["observation/state"][:6], 1.0)[None, :]


run_x = os.path.join(work, "X")
fx = wiser.evaluate(hold_xarm6, split="test", filter=r"^test/animal/0$", jobs=1, run_dir=run_x,
                    picture_cache=cache, frames=False, robot="xarm6")
with open(os.path.join(run_x, "run.json")) as f:
    header_x = json.load(f)
check(fx["exit_code"] == 0 and fx["episodes"] == 1 and header_x["config"].get("robot") == "xarm6",
      "evaluate: robot='xarm6' runs the xArm6 with its 7 actions and records the robot",
      f"{fx} {header_x['config'].get('robot')}")
code_x, out_x, err_x = run_out([wiser_bin, "replay", run_x], 600)
check(code_x == 0 and "1 verified" in out_x + err_x and "xarm6" in out_x + err_x,
      "evaluate: the xArm6 run replays verified, as the xArm6's", tail(out_x + err_x))
check.finish()
