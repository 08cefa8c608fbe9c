#!/usr/bin/python3
"""Control modes over the socket, through the wiser binary:

  1. a Python policy declaring control_mode pd_ee_delta_pose is evaluated: run.json records the
     mode, every record keeps `actions` as 8-number joint actions and adds the policy's 7-number
     `mode_actions`
  2. a resume whose policy declares another mode is refused, naming both; the same policy resumes
  3. `wiser replay` converts the mode's rows again and verifies; a tampered mode action is caught;
     `wiser report` and the site name the mode
  4. the flag: --control-mode contradicting the policy's declaration is refused at the handshake; a
     bad --control-mode is a usage error (exit 2) listing the valid modes
  5. `wiser_policy.py check` accepts the 7-wide reply of the declared mode
  6. `wiser expert --control-mode pd_ee_delta_pose` solves a few tasks as a scripted controller

usage: control_mode_test.py WISER_BINARY WORK_DIR
"""
import json
import os
import shutil
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_support  # noqa: E402
from test_support import HERE, PYTHON, ROOT, Background, Checks, read_episodes, tail  # noqa: E402

RUN_S = 300
TASKS = r"^test/animal/[01]$"

wiser, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
cache = os.path.join(work, "pictures")
check = Checks()


def server(*flags):
    s = Background([PYTHON, "-B", os.path.join(HERE, "ee_delta_server.py"), "--port", "0", *flags],
                   "server")
    port = s.port()
    if not check(port is not None, f"the server {flags} listens", s.stderr()):
        check.finish()
    return s, port


def eval_cmd(port, run_dir, *flags):
    return [wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", "--split", "test", "--filter",
            TASKS, "--picture-cache", cache, "--frames=false", "--run-dir", run_dir, *flags]


run_dir = os.path.join(work, "ee_run")
# ---- 1: the first session: one episode ends in error (NaN), so a resume connects again -----------
first, port = server("--fail-task", "test/animal/1")
code, out, err = test_support.run_out(eval_cmd(port, run_dir), RUN_S)
check(code == 1 and "2/2" in err, "eval of a pd_ee_delta_pose policy runs (exit 1: an episode in error)",
      tail(err))
first.stop()
with open(os.path.join(run_dir, "run.json")) as f:
    header = json.load(f)
check(header["context"].get("control_mode") == "pd_ee_delta_pose",
      "run.json records the control mode", json.dumps(header["context"].get("control_mode")))
check("control_mode_flag" not in header["config"], "and no --control-mode flag",
      json.dumps(header["config"].get("control_mode_flag")))
records = {r["task_id"]: r for r in read_episodes(run_dir)}
ok = records.get("test/animal/0", {})
check(len(ok.get("actions", [])) == 120 and all(len(a) == 8 for a in ok["actions"]),
      "actions are the 120 joint actions executed, 8 numbers each")
check(len(ok.get("mode_actions", [])) == 120 and all(len(a) == 7 for a in ok["mode_actions"]),
      "mode_actions are the policy's 120 rows, 7 numbers each")
check(ok.get("ik_failures") == 0, "no IK failure in a gentle motion", json.dumps(ok.get("ik_failures")))
check(ok["actions"][0][:7] != ok["actions"][40][:7], "the joint actions follow the motion")
check(records.get("test/animal/1", {}).get("reason") == "non_finite_action",
      "the NaN row ends its episode in error", json.dumps(records.get("test/animal/1", {}).get("reason")))

# ---- 2: a resume with another mode is refused; the same policy resumes ---------------------------
other, port = server("--mode", "osc_pose")
code, out, err = test_support.run_out(eval_cmd(port, run_dir), RUN_S)
check(code == 1 and "acts in control mode pd_ee_delta_pose, the policy now in osc_pose" in err,
      "a resume whose policy acts in osc_pose is refused", tail(err))
other.stop()
same, port = server()
code, out, err = test_support.run_out(eval_cmd(port, run_dir), RUN_S)
check(code == 0, "the same policy resumes the run", tail(err))
check("pd_ee_delta_pose" in out, "the run summary names the control mode", tail(out))
records = {r["task_id"]: r for r in read_episodes(run_dir)}
check(records.get("test/animal/1", {}).get("outcome") in ("success", "failure"),
      "the errored episode ran again")

# ---- 3: replay converts again and verifies; tampering is caught -----------------------------------
code, out, err = test_support.run_out([wiser, "replay", run_dir, "--picture-cache", cache], RUN_S)
check(code == 0, "wiser replay verifies the pd_ee_delta_pose run", tail(out + err))
with open(os.path.join(run_dir, "replay.json")) as f:
    replay = json.load(f)
check(replay.get("control_mode") == "pd_ee_delta_pose" and replay.get("verdict") == "verified",
      "replay.json names the mode", json.dumps({k: replay.get(k) for k in ("control_mode", "verdict")}))
tampered = os.path.join(work, "tampered")
shutil.copytree(run_dir, tampered)
lines = open(os.path.join(tampered, "episodes.jsonl")).read().splitlines()
for i, line in enumerate(lines):
    record = json.loads(line)
    if record["task_id"] == "test/animal/0":
        record["mode_actions"][5][0] = 0.9
        lines[i] = json.dumps(record, sort_keys=True)
with open(os.path.join(tampered, "episodes.jsonl"), "w") as f:
    f.write("\n".join(lines) + "\n")
code, out, err = test_support.run_out([wiser, "replay", tampered, "--picture-cache", cache], RUN_S)
check(code == 1 and "actions: step 5" in out + err, "a tampered mode action is caught at its step",
      tail(out + err))

# ---- 3b: the reports name the mode -----------------------------------------------------------------
code, out, err = test_support.run_out([wiser, "report", run_dir], RUN_S)
check(code == 0 and "- Control mode: pd_ee_delta_pose" in out and "[pd_ee_delta_pose]" in out,
      "wiser report names the control mode", tail(out + err))
site = os.path.join(work, "site")
code, out, err = test_support.run_out([wiser, "web", run_dir, "--out", site], RUN_S)
page = ""
for root, _, files in os.walk(site):
    for name in files:
        if name.endswith(".html"):
            with open(os.path.join(root, name)) as f:
                page += f.read()
check(code == 0 and "ee-delta-test [pd_ee_delta_pose]" in page and "<dt>Control mode</dt>" in page,
      "the site tags the policy with its control mode and the run page names it", tail(out + err))

# ---- 4: the flag -----------------------------------------------------------------------------------
code, out, err = test_support.run_out(
    eval_cmd(port, os.path.join(work, "flag_run"), "--control-mode", "pd_joint_pos"), RUN_S)
check(code == 1 and 'control_mode "pd_ee_delta_pose" disagrees with --control-mode pd_joint_pos'
      in err, "a flag that contradicts the policy is refused at the handshake", tail(err))
code, out, err = test_support.run_out(
    eval_cmd(port, os.path.join(work, "bad_flag"), "--control-mode", "ee_delta"), RUN_S)
check(code == 2 and "control mode 'ee_delta' is not valid; valid: pd_joint_pos" in err,
      "a bad --control-mode is a usage error listing the modes", tail(err))

# ---- 5: wiser_policy.py check ----------------------------------------------------------------------
code, out, err = test_support.run_out(
    [PYTHON, "-B", os.path.join(ROOT, "policies", "python", "wiser_policy.py"), "check",
     f"ws://127.0.0.1:{port}"], 60)
check(code == 0 and "shape (10, 7)" in out, "wiser_policy.py check accepts the mode's width",
      tail(out + err))
same.stop()

# ---- 6: the expert as a scripted end-effector controller -----------------------------------------
code, out, err = test_support.run_out(
    [wiser, "expert", "--split", "test", "--filter", r"^test/animal/(0|5|10)$", "--picture-cache",
     cache, "--control-mode", "pd_ee_delta_pose"], RUN_S)
check(code == 0 and "control mode pd_ee_delta_pose" in out,
      "wiser expert --control-mode pd_ee_delta_pose solves its tasks", tail(out + err))

check.finish()
