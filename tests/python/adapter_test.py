#!/usr/bin/python3
"""Input/output adapters through the wiser binary and a served policy:

  1. metadata wiser/adapter "droid": the policy receives DROID's keys (exterior and wrist images at
     224 x 224, 7 joint positions, the gripper position) and its closed-fraction gripper is recorded
     in wiser's sign; run.json's context records the adapter; the site and report.json show it
  2. the --adapter flag wins over the metadata (libero keys and 8-number state); it is recorded in
     the run's config, and a resume with another flag is refused
  3. --adapter wiser --image-size 0: wiser's own keys and sizes, the gripper passed through
  4. `wiser_policy.py check` warns on out-of-range replies, naming the joint and its range

usage: adapter_test.py WISER_BINARY WORK_DIR
"""
import json
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_support  # noqa: E402
from test_support import HERE, PYTHON, ROOT, Background, Checks, read_episodes, tail  # noqa: E402

RUN_S = 300
wiser, work, cache = test_support.fresh_work(sys.argv)
check = Checks()


def run_out(cmd, timeout_s=RUN_S):
    return test_support.run_out(cmd, timeout_s)

read = test_support.read_text


def server(log, metadata, *flags):
    s = Background([PYTHON, "-B", os.path.join(HERE, "adapter_server.py"), "--port", "0", "--log",
                    log, "--metadata", json.dumps(metadata), *flags], "server")
    port = s.port()
    if not check(port is not None, "the adapter server listens", s.stderr()):
        check.finish()
    return s, port


def eval_cmd(port, run_dir, *flags):
    return [wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", "--split", "test", "--filter",
            r"^test/animal/0$", "--picture-cache", cache, "--frames=false", "--run-dir", run_dir,
            *flags]


def logged_keys(log):
    return [json.loads(line)["keys"] for line in read(log).splitlines()]


def grippers(run_dir):
    return sorted({a[7] for r in read_episodes(run_dir) for a in r["actions"]})


# ---- 1: the droid preset from the metadata ---------------------------------------------------------
log = os.path.join(work, "droid.jsonl")
srv, port = server(log, {"policy": "droid-like", "wiser/adapter": "droid"})
droid_run = os.path.join(work, "droid")
code, out, err = run_out(eval_cmd(port, droid_run))
check(code == 0, "1: the droid run exits 0", f"exit {code}; {tail(err)}")
keys = logged_keys(log)
check(keys and keys[0].get("observation/exterior_image_1_left") == [[224, 224, 3], "|u1"] and
      keys[0].get("observation/wrist_image_left") == [[224, 224, 3], "|u1"] and
      keys[0].get("observation/joint_position") == [[7], "<f4"] and
      keys[0].get("observation/gripper_position") == [[1], "<f4"] and
      "observation/image" not in keys[0] and "observation/state" not in keys[0],
      "1: the policy receives DROID's keys, 224 x 224 images", repr(keys[:1]))
check(grippers(droid_run) == [-1.0], "1: the closed fraction 1.0 is recorded as wiser's -1 (closed)",
      repr(grippers(droid_run)))
header = json.loads(read(os.path.join(droid_run, "run.json")))
adapter = header["context"]["policy"].get("adapter", {})
check(adapter == {"keys": "droid", "image_size": 224, "gripper": "closed_fraction",
                  "description": "droid keys, 224x224 padded, gripper 0 open / 1 closed"},
      "1: run.json's context records the adapter", repr(adapter))
check("adapter_flags" not in header["config"], "1: no adapter flags, none in the config",
      repr(header["config"]))
site = os.path.join(work, "site")
code, _, err = run_out([wiser, "web", droid_run, "--out", site])
index = read(os.path.join(site, "index.html")) if code == 0 else ""
check('title="adapter: droid keys, 224x224 padded, gripper 0 open / 1 closed">adapter</span>' in index,
      "1: the leaderboard's Policy cell shows the adapter", tail(err))
json_dir = os.path.join(work, "json")
code, _, err = run_out([wiser, "report", droid_run, "--format", "json", "--out", json_dir])
report = json.loads(read(os.path.join(json_dir, "report.json"))) if code == 0 else {}
shown = report.get("runs", [{}])[0].get("provenance", {}).get("adapter")
check(shown == "droid keys, 224x224 padded, gripper 0 open / 1 closed",
      "1: report.json's provenance names the adapter", repr(shown))

# ---- 2: the flag wins; recorded in the config; a resume with another flag is refused ---------------
os.remove(log)
libero_run = os.path.join(work, "libero")
code, out, err = run_out(eval_cmd(port, libero_run, "--adapter", "libero"))
check(code == 0, "2: the --adapter libero run exits 0", f"exit {code}; {tail(err)}")
keys = logged_keys(log)
check(keys and keys[0].get("observation/image") == [[224, 224, 3], "|u1"] and
      keys[0].get("observation/state") == [[8], "<f4"] and
      "observation/exterior_image_1_left" not in keys[0],
      "2: --adapter libero wins over the metadata: LIBERO's keys and 8-number state", repr(keys[:1]))
check(grippers(libero_run) == [-1.0], "2: LIBERO's +1 (close) is recorded as wiser's -1",
      repr(grippers(libero_run)))
config = json.loads(read(os.path.join(libero_run, "run.json")))["config"]
check(config.get("adapter_flags") == {"adapter": "libero"}, "2: the flag is in the run's config",
      repr(config.get("adapter_flags")))
code, out, err = run_out(eval_cmd(port, libero_run, "--adapter", "droid"))
check(code != 0 and "adapter_flags" in err, "2: a resume with another --adapter is refused",
      f"exit {code}; {tail(err)}")

# ---- 3: wiser's own conventions by flag ------------------------------------------------------------
os.remove(log)
plain_run = os.path.join(work, "plain")
code, out, err = run_out(eval_cmd(port, plain_run, "--adapter", "wiser", "--image-size", "0"))
keys = logged_keys(log) if os.path.exists(log) else []
check(code == 0 and keys and keys[0].get("observation/image") == [[224, 448, 3], "|u1"] and
      keys[0].get("observation/state") == [[9], "<f4"],
      "3: --adapter wiser sends wiser's keys at the rendered size", f"exit {code}; {keys[:1]}")
check(grippers(plain_run) == [1.0], "3: the gripper is passed through (+1 open)",
      repr(grippers(plain_run)))
check("adapter" not in json.loads(read(os.path.join(plain_run, "run.json")))["context"]["policy"],
      "3: wiser's own conventions are not recorded as an adapter")
code, out, err = run_out(eval_cmd(port, plain_run + "2", "--image-size", "12x"))
check(code == 2 and "--image-size: '12x' is invalid; valid: an integer in [0, 1024]" in err,
      "3: a bad --image-size is refused naming the value and the valid range",
      f"exit {code}; {tail(err)}")
srv.stop()

# ---- 4: check warns on out-of-range replies ---------------------------------------------------------
srv, port = server(os.path.join(work, "far.jsonl"), {"wiser/adapter": "droid"}, "--joint1", "10",
                   "--gripper", "0.5")
code, out, err = run_out([PYTHON, "-B", os.path.join(ROOT, "policies", "python", "wiser_policy.py"),
                          "check", f"ws://127.0.0.1:{port}"], 120)
check(code == 0 and out.rstrip().endswith("ok") and
      "WARNING: joint 1: 120 of 120 rows outside [-2.8973, 2.8973]" in err and "gripper" not in err,
      "4: check passes but warns that joint 1 is out of range (the droid gripper 0.5 is in range)",
      f"exit {code}; {tail(out)}; {tail(err)}")
srv.stop()

check.finish()
