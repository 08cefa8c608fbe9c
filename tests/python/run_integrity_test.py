#!/usr/bin/python3
"""Run integrity through the wiser binary: what a resumed run keeps, retries and refuses, that no two
episodes share a policy state, that the end-of-run table and `wiser report` count alike, and that
`wiser_policy.py check` judges a server as wiser does.

  1. an episode that ended in error (connect_failed) runs again on resume; its first attempt is kept
  2. the exit code and the table come from the folder: errors left in it exit 1
  3. resuming against a policy with other metadata is refused, naming the keys; --allow-policy-change
     goes on and records the change
  4. --jobs 2 against one wiser_policy.serve server: every query meets its own episode's state
  5. the end-of-run table and `wiser report` agree on a run with an error that had partial metrics
  6. `check` refuses metadata wiser refuses, names a timeout, and refuses an http:// URL cleanly
  7. the first N episodes in the same protocol error, or all in server_error, stop the run
     (--fail-fast), over `eval` and over `serve`, where the dial_in client then exits 1 naming it
  8. what the user reads: a policy's traceback on stderr as it was sent, serve's summary names serve

usage: run_integrity_test.py WISER_BINARY WORK_DIR
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_support  # noqa: E402
from test_support import (HERE, PYTHON, ROOT, Background, Checks, free_port, read_episodes,  # noqa
                          run, tail)

RUN_S = 300
WISER_POLICY = os.path.join(ROOT, "policies", "python", "wiser_policy.py")

wiser, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
cache = os.path.join(work, "pictures")
check = Checks()


def read_json(path):
    with open(path) as f:
        return json.load(f)


def all_lines(run_dir):
    """Every record line of RUN/episodes.jsonl, earlier attempts included."""
    return read_episodes(run_dir)


def final(run_dir):
    """The latest attempt of each episode."""
    out = {}
    for r in all_lines(run_dir):
        key = (r["task_id"], r["episode"])
        if key not in out or r.get("attempt", 1) >= out[key].get("attempt", 1):
            out[key] = r
    return out


def stateful(name, *extra):
    server = Background([PYTHON, "-B", os.path.join(HERE, "stateful_server.py"), "--port", "0",
                         *extra], name)
    return server, server.port()


def eval_cmd(port, run_dir, *flags, tasks=(r"^test/animal/[01]$",)):
    return [wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", "--split", "test", "--filter",
            tasks[0], "--picture-cache", cache, "--frames=false", "--run-dir", run_dir, *flags]


def table_row(stdout_or_stderr, split):
    """Grasp, reach, success rates of `split` in an end-of-run table: '| test | n | g | r | s |...'."""
    for line in stdout_or_stderr.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 6 and cells[0] == split:
            return [float(c.split()[0]) for c in cells[2:5]], int(cells[5])
    return None, None


def run_out(cmd, timeout_s=RUN_S):
    """(exit code or None, stdout, stderr)."""
    return test_support.run_out(cmd, timeout_s)


# ---- 1 and 2: errors are retried on resume; the exit code comes from the folder --------------------
run1 = os.path.join(work, "retry")
port = free_port()  # nothing listens yet
code, out, err = run_out(eval_cmd(port, run1, "--connect-timeout", "1"))
first = all_lines(run1)
check(code == 1 and len(first) == 1 and first[0]["reason"] == "connect_failed",
      "1: with no server the first episode is connect_failed and the run stops, exit 1",
      f"exit {code}; {[(r['task_id'], r['reason']) for r in first]}; {tail(err)}")
retries = [line for line in err.splitlines() if "retrying in" in line]
check(retries and "for up to 1 s (--connect-timeout SECONDS changes that" in retries[0],
      "1: the first retry message names --connect-timeout and how long the retries go on",
      repr(retries[:2]))
server = Background([PYTHON, "-B", os.path.join(HERE, "stateful_server.py"), "--port", str(port)],
                    "stateful server")
if check(server.port() == port, "1: the server now listens on that port", server.stderr()):
    code, out, err = run_out(eval_cmd(port, run1))
    records = final(run1)
    check(code == 0, "1: the rerun exits 0 (the folder holds no error any more)",
          f"exit {code}; {tail(err)}")
    check("1 ended in error and run again" in err, "1: the rerun says the error episode runs again",
          tail(err))
    check(sorted(records) == [("test/animal/0", 0), ("test/animal/1", 0)] and
          all(r["outcome"] == "failure" for r in records.values()),
          "1: both episodes now have a result (holding still: failure, no error)",
          repr({k: (r["outcome"], r["reason"]) for k, r in records.items()}))
    check(records.get(("test/animal/0", 0), {}).get("attempt") == 2,
          "1: the retried episode is attempt 2", repr(records.get(("test/animal/0", 0))))
    lines = all_lines(run1)
    check(len(lines) == 3 and lines[0]["reason"] == "connect_failed",
          "1: the first attempt stays in episodes.jsonl (nothing recorded is lost)",
          repr([(r["task_id"], r.get("attempt"), r["reason"]) for r in lines]))
    _, errors = table_row(out, "test")
    check(errors == 0, "1: the table counts the folder: 0 errors", out)
server.stop()

run2 = os.path.join(work, "errors_stay")
# A server whose replies are always malformed: every episode ends in bad_shape, attempt after attempt.
bad = Background([PYTHON, "-B", os.path.join(HERE, "misbehaving_server.py"), "--mode", "shape-20x7",
                  "--port", "0"], "bad shape server")
port = bad.port()
if check(port is not None, "2: the bad-shape server listens", bad.stderr()):
    code, out, err = run_out(eval_cmd(port, run2))
    check(code == 1, "2: a run whose episodes end in error exits 1", f"exit {code}; {tail(err)}")
    code, out, err = run_out(eval_cmd(port, run2))
    _, errors = table_row(out, "test")
    check(code == 1 and errors == 2,
          "2: the rerun (the errors run again and fail again) exits 1 and its table says 2 errors",
          f"exit {code}, errors {errors}; {tail(out)} {tail(err)}")
    code, out, err = run_out(eval_cmd(port, run2, "--retry-errors=false"))
    _, errors = table_row(out, "test")
    check(code == 1 and errors == 2 and "0 to run" in err,
          "2: --retry-errors=false keeps the errors, runs nothing, exits 1 and counts 2 errors",
          f"exit {code}, errors {errors}; {tail(err)}")
    check(len(all_lines(run2)) == 4, "2: two attempts of each episode are on record",
          repr(len(all_lines(run2))))
bad.stop()

# ---- 3: the policy's identity is pinned ------------------------------------------------------------
run3 = os.path.join(work, "identity")
a, port_a = stateful("server A", "--metadata", json.dumps({"policy": "A", "checkpoint": "A-ckpt"}),
                     "--hang-task", "test/animal/1")
if check(port_a is not None, "3: server A listens", a.stderr()):
    proc = Background(eval_cmd(port_a, run3, "--step-timeout", "600"), "wiser eval A")
    deadline = time.time() + RUN_S
    while time.time() < deadline and len(all_lines(run3)) < 1 and proc.proc.poll() is None:
        time.sleep(0.1)
    proc.proc.send_signal(signal.SIGKILL)  # interrupted while A works on the second episode
    proc.wait(30)
    check(len(all_lines(run3)) == 1, "3: the interrupted run holds one episode",
          repr(len(all_lines(run3))))
a.stop()
b, port_b = stateful("server B", "--metadata", json.dumps({"policy": "B", "checkpoint": "B-ckpt"}))
if check(port_b is not None, "3: server B listens", b.stderr()):
    code, out, err = run_out(eval_cmd(port_b, run3))
    check(code == 1 and 'identity.metadata.policy: "A" vs "B"' in err and
          'identity.metadata.checkpoint: "A-ckpt" vs "B-ckpt"' in err,
          "3: resuming against B is refused (exit 1), naming the keys that differ",
          f"exit {code}; {tail(err)}")
    check(len(all_lines(run3)) == 1, "3: nothing was run against B", repr(len(all_lines(run3))))
    header = read_json(os.path.join(run3, "run.json"))
    check(header.get("identity", {}).get("metadata", {}).get("policy") == "A" and
          header["identity"].get("digest", "").startswith("sha256:"),
          "3: run.json pins A's metadata and its digest", repr(header.get("identity")))
    code, out, err = run_out(eval_cmd(port_b, run3, "--allow-policy-change"))
    header = read_json(os.path.join(run3, "run.json"))
    changes = header.get("identity_changes", [])
    check(code == 0 and len(changes) == 1 and
          'identity.metadata.policy: "A" vs "B"' in changes[0].get("differences", []) and
          changes[0].get("episodes_before") == 1,
          "3: --allow-policy-change goes on and records the change in run.json",
          f"exit {code}; {changes}; {tail(err)}")
    check(header.get("identity", {}).get("metadata", {}).get("policy") == "B",
          "3: the identity is B's from then on", repr(header.get("identity")))
b.stop()

# ---- 4: one policy state per episode stream --------------------------------------------------------
run4 = os.path.join(work, "jobs2")
log4 = os.path.join(work, "jobs2_requests.jsonl")
server, port = stateful("stateful server", "--log", log4)
if check(port is not None, "4: the stateful server listens", server.stderr()):
    code, out, err = run_out(eval_cmd(port, run4, "--jobs", "2", tasks=(r"^test/animal/[0-7]$",)))
    check(code == 0, "4: --jobs 2 runs 8 episodes, exit 0", f"exit {code}; {tail(err)}")
    with open(log4) as f:
        log = [json.loads(line) for line in f]
    queries = [e for e in log if e["endpoint"] == "infer"]
    mixed = [e for e in queries if e["mixed"]]
    instances = {e["instance"] for e in log}
    check(len(queries) == 8 * 6 and not mixed,
          f"4: every one of {len(queries)} queries met the state of its own episode",
          f"{len(mixed)} of {len(queries)} queries arrived while the state belonged to another "
          "episode")
    check(len(instances) >= 2, "4: the server made one policy instance per connection",
          f"instances {sorted(instances)}")
    by_instance = {}
    for e in log:
        by_instance.setdefault(e["instance"], []).append(e)
    interleaved = []
    for instance, events in by_instance.items():
        current = None
        for e in events:
            key = (e["task_id"], e["episode"])
            if e["endpoint"] == "reset":
                current = key
            elif key != current:
                interleaved.append((instance, key, current))
    check(not interleaved, "4: wiser never interleaves two episodes on one connection",
          repr(interleaved[:5]))
server.stop()

# ---- 5: the end-of-run table and `wiser report` count alike ---------------------------------------
expert = os.path.join(work, "expert")
code, out, err = run_out([wiser, "eval", "--policy", "expert", "--split", "test", "--filter",
                          r"^test/animal/(0|7)$", "--picture-cache", cache, "--frames=false",
                          "--run-dir", expert])
check(code == 0, "5: the expert run exits 0", tail(err))
replay = Background([PYTHON, "-B", os.path.join(HERE, "replay_server.py"), "--episodes",
                     os.path.join(expert, "episodes.jsonl"), "--port", "0", "--fail-at",
                     "test/animal/0@100"], "replay server")
port = replay.port()
run5 = os.path.join(work, "partial_error")
if check(port is not None, "5: the replay server listens", replay.stderr()):
    code, out, err = run_out([wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", "--split", "test",
                              "--filter", r"^test/animal/(0|7)$", "--picture-cache", cache,
                              "--frames=false", "--run-dir", run5])
    records = final(run5)
    errored = records.get(("test/animal/0", 0), {})
    check(errored.get("reason") == "non_finite_action" and errored["metrics"]["grasp"],
          "5: the erroring episode had grasped before it failed (partial metrics)",
          repr({k: errored.get(k) for k in ("outcome", "reason", "metrics")})[:600])
    table, errors = table_row(out, "test")
    code_r, report_out, report_err = run_out([wiser, "report", run5, "--format", "json", "--out",
                                              os.path.join(work, "report5")])
    report = read_json(os.path.join(work, "report5", "report.json")) if code_r == 0 else {}
    results = report.get("runs", [{}])[0].get("results", {}).get("test", {})
    reported = [results.get(m, {}).get("rate") for m in ("grasp", "reach", "success")]
    check(table is not None and reported == [round(v, 4) for v in table] and
          errors == results.get("errors"),
          "5: the end-of-run table and wiser report give the same grasp, reach, success and errors",
          f"table {table} errors {errors}; report {reported} errors {results.get('errors')}; "
          f"{tail(report_err)}")
    check(table == [0.5, 0.5, 0.5], "5: the errored episode counts as a failure in every rate",
          repr(table))
replay.stop()

# ---- 6: check judges a server as wiser does --------------------------------------------------------
for name, metadata, needle in [
        ("replan_steps 200", {"replan_steps": 200},
         "replan_steps must be an integer in [1, 120], got 200"),
        ('wiser/observations ["rgbd"]', {"wiser/observations": ["rgbd"]},
         'wiser/observations: unknown name "rgbd"; valid: first_image')]:
    server, port = stateful("metadata server", "--metadata", json.dumps(metadata))
    if port is None:
        check(False, f"6: a server with {name} listens", server.stderr())
        continue
    code, err, _ = run([PYTHON, "-B", WISER_POLICY, "check", f"ws://127.0.0.1:{port}"], 60)
    check(code == 1 and needle in err, f"6: check refuses {name}, naming it",
          f"exit {code}; {tail(err)}")
    code, out, err = run_out([wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", "--split", "test",
                              "--filter", "^test/animal/0$", "--picture-cache", cache,
                              "--frames=false", "--run-dir", os.path.join(work, "meta_" + str(port))])
    check(code == 1 and needle in err, f"6: wiser refuses {name} with the same words",
          f"exit {code}; {tail(err)}")
    server.stop()
server, port = stateful("slow server", "--hang-task", "test/animal/4")
if check(port is not None, "6: the slow server listens", server.stderr()):
    code, err, _ = run([PYTHON, "-B", WISER_POLICY, "check", f"ws://127.0.0.1:{port}",
                        "--timeout", "1"], 60)
    check(code == 1 and "no reply within 1 s" in err and "Traceback" not in err,
          "6: a slow server: check says no reply within the timeout", f"exit {code}; {tail(err)}")
server.stop()
code, err, _ = run([PYTHON, "-B", WISER_POLICY, "check", "http://127.0.0.1:1/"], 60)
check(code == 1 and "not a WebSocket URL" in err and "Traceback" not in err,
      "6: an http:// URL is refused with a message, not a traceback", f"exit {code}; {tail(err)}")

# ---- 7: fail fast on repeated protocol errors ------------------------------------------------------
bad = Background([PYTHON, "-B", os.path.join(HERE, "misbehaving_server.py"), "--mode", "shape-20x7",
                  "--port", "0"], "bad shape server")
port = bad.port()
run7 = os.path.join(work, "fail_fast")
if check(port is not None, "7: the bad-shape server listens", bad.stderr()):
    code, out, err = run_out(eval_cmd(port, run7, "--jobs", "1", tasks=(r"^test/animal/[0-5]$",)))
    check(code == 1 and len(all_lines(run7)) == 3 and
          "the first 3 episodes all ended in bad_shape" in err,
          "7: the run stops after the first 3 episodes all end in bad_shape",
          f"exit {code}; {len(all_lines(run7))} records; {tail(err)}")
    code, out, err = run_out(eval_cmd(port, os.path.join(work, "no_fail_fast"), "--jobs", "1",
                                      "--fail-fast", "0", tasks=(r"^test/animal/[0-5]$",)))
    check(code == 1 and len(all_lines(os.path.join(work, "no_fail_fast"))) == 6,
          "7: --fail-fast 0 runs every episode", f"exit {code}; {tail(err)}")
bad.stop()
# A policy that always raises (wiser_policy.serve, traceback as a text frame): server_error.
boom = Background([PYTHON, "-B", os.path.join(HERE, "misbehaving_server.py"), "--mode",
                   "server-error", "--port", "0"], "exploding server")
port = boom.port()
run7 = os.path.join(work, "fail_fast_raises")
if check(port is not None, "7: the exploding server listens", boom.stderr()):
    code, out, err = run_out(eval_cmd(port, run7, "--jobs", "1", tasks=(r"^test/animal/[0-5]$",)))
    check(code == 1 and len(all_lines(run7)) == 3 and
          all(r["reason"] == "server_error" for r in all_lines(run7)) and
          "the first 3 episodes all ended in server_error: the policy raised each time" in err,
          "7: eval stops after the first 3 episodes all end in server_error (a policy that raises)",
          f"exit {code}; {len(all_lines(run7))} records; {tail(err)}")
boom.stop()
# The same policy dialing in to wiser serve, with the example client: wiser serve stops after 3,
# and the client exits 1 naming the errors instead of 0.
run7 = os.path.join(work, "fail_fast_dial_in")
serve7 = Background([wiser, "serve", "--host", "127.0.0.1", "--port", "0", "--split", "test",
                     "--filter", r"^test/animal/[0-5]$", "--picture-cache", cache, "--frames=false",
                     "--jobs", "1", "--run-dir", run7], "wiser serve (exploding policy)")
port = serve7.port()
if check(port is not None, "7: wiser serve listens", serve7.stderr()):
    DIAL = ("import sys; sys.path[:0] = [{here!r}, {examples!r}]; import misbehaving_server as m; "
            "from dial_in_client import dial; "
            "sys.exit(dial(m.Exploding(), 'ws://127.0.0.1:{port}', 5))")
    client = Background([PYTHON, "-B", "-c", DIAL.format(
        here=HERE, examples=os.path.join(ROOT, "policies", "python", "examples"), port=port)],
        "exploding dial-in client")
    code = serve7.wait(RUN_S)
    check(code == 1 and len(all_lines(run7)) == 3 and
          "the first 3 episodes all ended in server_error" in serve7.stderr(20000),
          "7: wiser serve stops after the first 3 episodes all end in server_error",
          f"exit {code}; {len(all_lines(run7))} records; {tail(serve7.stderr(20000))}")
    code = client.wait(RUN_S)
    check(code == 1 and "episodes this policy served ended in error; first: the policy raised "
          "RuntimeError: policy exploded: test 42" in client.stderr(20000),
          "7: the dial_in client exits 1 naming the errors (not 0 as after a clean run)",
          f"exit {code}; {tail(client.stderr())}")
    if client.proc.poll() is None:
        client.stop()
serve7.stop()

# ---- 8: what the user reads ------------------------------------------------------------------------
boom = Background([PYTHON, "-B", os.path.join(HERE, "misbehaving_server.py"), "--mode", "server-error",
                   "--port", "0"], "exploding server")
port = boom.port()
if check(port is not None, "8: the exploding server listens", boom.stderr()):
    code, out, err = run_out(eval_cmd(port, os.path.join(work, "traceback"),
                                      tasks=(r"^test/animal/0$",)))
    check(code == 1 and "Traceback (most recent call last):\n" in err and
          "\n        raise RuntimeError" in err and "\\nTraceback" not in err,
          "8: the policy's traceback is printed line by line, indented, not as one escaped line",
          tail(err))
boom.stop()
serve_dir = os.path.join(work, "serve")
serve = subprocess.Popen([wiser, "serve", "--host", "127.0.0.1", "--port", "0", "--split", "test",
                          "--filter", "^test/animal/0$", "--picture-cache", cache, "--frames=false",
                          "--run-dir", serve_dir], stdin=subprocess.DEVNULL,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
port = None
for line in serve.stderr:
    if "listening on ws://" in line:
        port = int(line.rsplit(":", 1)[1])
        break
if check(port is not None, "8: wiser serve listens"):
    client = Background([PYTHON, "-B", os.path.join(ROOT, "policies", "python", "examples",
                                                   "dial_in_client.py"), "--url",
                         f"ws://127.0.0.1:{port}"], "dial-in client")
    client.wait(RUN_S)
try:
    out, _ = serve.communicate(timeout=RUN_S)
except subprocess.TimeoutExpired:
    serve.kill()
    out, _ = serve.communicate()
check("wiser serve  dial-in policy" in out and "wiser eval" not in out,
      "8: wiser serve's end-of-run table is titled wiser serve", tail(out))

check.finish()
