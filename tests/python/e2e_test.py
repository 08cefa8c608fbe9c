#!/usr/bin/python3
"""End to end through the wiser binary: an expert run replayed over both transports must reproduce
it exactly, and the two example policies run against wiser.

  (a) wiser eval --policy expert                         -> run A
  (b) replay_server.py (serve) + wiser eval --policy ws:// -> run B == A
  (c) wiser serve + replay_server.py --dial (dial_in)     -> run C == A
  (d) examples/openpi_style_server.py and examples/dial_in_client.py, one task each

usage: e2e_test.py WISER_BINARY WORK_DIR
"""
import json
import os
import shutil
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_support import (EXAMPLES, HERE, PYTHON, Background, Checks, read_episodes, run,  # noqa
                          wiser_has)

RUN_S = 300          # bound on one wiser run: a hang fails the check instead of blocking CI
EPISODE_STEPS = 120
OPTIONAL = "first_image,depth,segmentation,point_cloud,tcp_pose"

wiser, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
cache = os.path.join(work, "pictures")
check = Checks()
TASKS = ["--split", "test", "--filter", r"^test/animal/(0|7)$", "--picture-cache", cache]


def tail(text, n=800):
    return (text or "")[-n:].replace("\n", "\n     ")


def wiser_ok(what, code, stderr):
    return check(code == 0, f"{what}: wiser exits 0", f"exit {code}; stderr: {tail(stderr)}")


def by_key(records):
    return {(r.get("task_id"), r.get("episode")): r for r in records}


def compare(name, reference, replay):
    """Checks `replay` reproduces `reference` exactly, per episode."""
    ref, got = by_key(reference), by_key(replay)
    check(sorted(got) == sorted(ref), f"{name}: same episodes as A", f"{sorted(got)} vs {sorted(ref)}")
    for key in sorted(ref):
        if key not in got:
            continue
        a, b = ref[key], got[key]
        label = f"{name} {key[0]} #{key[1]}"
        xs, ys = a.get("actions", []), b.get("actions", [])
        first = next((i for i, (x, y) in enumerate(zip(xs, ys)) if x != y), min(len(xs), len(ys)))
        check(xs == ys, f"{label}: actions equal A's",
              f"lengths {len(xs)}/{len(ys)}, first difference at step {first}")
        for field in ("outcome", "metrics", "final_state_hash"):
            check(a.get(field) == b.get(field), f"{label}: {field} equals A's",
                  f"A {a.get(field)!r}, got {b.get(field)!r}; {b.get('reason')!r}: {b.get('detail')!r}")


def queried_steps(record):
    return [q["step"] for q in record.get("queries", [])]


def read_log(path):
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [json.loads(line) for line in f]


if not wiser_has(wiser, "eval") or not wiser_has(wiser, "serve"):
    check(False, "wiser has the eval and serve commands", f"`{wiser} eval --help` or serve failed")
    check.finish()

# (a) The expert through the runner.
run_a = os.path.join(work, "A")
code, stderr, _ = run([wiser, "eval", "--policy", "expert", *TASKS, "--run-dir", run_a], RUN_S)
wiser_ok("A expert", code, stderr)
A = read_episodes(run_a)
check(sorted(r.get("task_id", "") for r in A) ==
      ["test/animal/0", "test/animal/7"], "A: one record per task", repr([r.get("task_id") for r in A]))
try:
    with open(os.path.join(run_a, "run.json")) as f:
        meta = json.load(f)
    check(meta.get("schema_version") == 2 and "config" in meta and "context" in meta,
          "A: run.json has schema_version 2, config, context", repr(list(meta)))
except (OSError, ValueError) as error:
    check(False, "A: run.json readable", repr(error))
for r in A:
    r.setdefault("task_id", "?")
    fields = {"task_id", "episode", "instruction", "outcome", "reason", "detail", "replan_steps",
              "actions", "metrics", "final_state_hash", "queries"}
    check(fields <= set(r), f"A {r['task_id']}: record has the documented fields",
          f"missing {sorted(fields - set(r))}")
    check(r.get("outcome") in ("success", "failure") and r.get("reason") == "",
          f"A {r['task_id']}: expert outcome {r.get('outcome')!r}, no error", repr(r.get("detail")))
    actions = r.get("actions", [])
    check(len(actions) == EPISODE_STEPS and all(len(a) == 8 for a in actions),
          f"A {r['task_id']}: {EPISODE_STEPS} actions of 8 numbers", f"{len(actions)} actions")
    check(set(r.get("metrics", {})) >= {"grasp", "reach", "success"} and
          all(isinstance(r["metrics"][k], bool) for k in ("grasp", "reach", "success")),
          f"A {r['task_id']}: metrics grasp/reach/success are bools", repr(r.get("metrics")))
    check(isinstance(r.get("final_state_hash"), str) and
          all(c in "0123456789abcdef" for c in r["final_state_hash"].lower()) and r["final_state_hash"],
          f"A {r['task_id']}: final_state_hash is hex", repr(r.get("final_state_hash")))
if len(A) != 2:
    check.finish()
episodes_a = os.path.join(run_a, "episodes.jsonl")

# (b) Replay through wiser eval --policy ws://: the policy serves. It asks for every optional
# observation and for episode events, and checks each observation it gets.
log_b = os.path.join(work, "requests_b.jsonl")
server = Background([PYTHON, "-B", os.path.join(HERE, "replay_server.py"), "--episodes", episodes_a,
                     "--port", "0", "--observations", OPTIONAL, "--episode-events", "--log", log_b],
                    "replay server")
port = server.port()
if check(port is not None, "B: replay server prints its port", server.stderr()):
    run_b = os.path.join(work, "B")
    code, stderr, _ = run([wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", *TASKS,
                           "--run-dir", run_b], RUN_S)
    wiser_ok("B replay over eval", code, stderr)
    B = read_episodes(run_b)
    compare("B", A, B)
    for r in B:
        check(r.get("replan_steps") == 20, f"B {r['task_id']}: replan_steps 20 from the metadata",
              repr(r.get("replan_steps")))
        check(queried_steps(r) == list(range(0, EPISODE_STEPS, 20)),
              f"B {r['task_id']}: queries at steps 0, 20, ..., 100", repr(queried_steps(r)))
        check(all(isinstance(q.get("latency_ms"), (int, float)) for q in r.get("queries", [])),
              f"B {r['task_id']}: every query has latency_ms")
        check(r.get("outcome") != "error", f"B {r['task_id']}: no error",
              f"{r.get('reason')}: {r.get('detail')}")
    log = read_log(log_b)
    for key in sorted(by_key(A)):
        mine = [e for e in log if (e["task_id"], e["episode"]) == key]
        check(mine and mine[0]["endpoint"] == "reset" and
              [e["endpoint"] for e in mine[1:]] == ["infer"] * 6 and
              [e["step"] for e in mine[1:]] == list(range(0, EPISODE_STEPS, 20)),
              f"B {key[0]}: one reset event, then 6 infer requests with endpoint 'infer'",
              repr([(e["endpoint"], e["step"]) for e in mine]))
        wanted = {"observation/first_image", "observation/depth", "observation/segmentation",
                  "observation/point_cloud", "observation/point_cloud_rgb", "observation/tcp_pose"}
        check(all(wanted <= set(e["keys"]) for e in mine[1:]),
              f"B {key[0]}: requests carry every optional observation asked for")
check(server.stop() == 0, "B: replay server stops cleanly", server.stderr())

# (c) Replay through wiser serve: the policy dials in with dial_in(); no wrist camera, no events.
log_c = os.path.join(work, "requests_c.jsonl")
run_c = os.path.join(work, "C")
wiser_serve = Background([wiser, "serve", "--host", "127.0.0.1", "--port", "0", *TASKS,
                          "--run-dir", run_c], "wiser serve")
listening = wiser_serve.wait_for(r"^wiser serve: listening on ws://[^\s:/]+:(\d+)\s*$", 120)
if check(listening is not None, "C: wiser serve prints 'wiser serve: listening on ws://HOST:PORT'",
         wiser_serve.stderr()):
    url = f"ws://127.0.0.1:{listening.group(1)}"
    client = Background([PYTHON, "-B", os.path.join(HERE, "replay_server.py"), "--episodes",
                         episodes_a, "--dial", url, "--no-wrist", "--log", log_c], "replay dial-in")
    client_code = client.wait(RUN_S)
    check(client_code == 0, "C: dial_in returns (exit 0) when wiser closes with 1000",
          f"exit {client_code}: {client.stderr()}")
code = wiser_serve.wait(60)
wiser_ok("C replay over serve", code, wiser_serve.stderr())
C = read_episodes(run_c)
compare("C", A, C)
log = read_log(log_c)
check(log and all("observation/wrist_image" not in e["keys"] and e["endpoint"] is None for e in log),
      "C: no wrist image when needs_wrist_camera is false, no endpoint key without episode events",
      repr(log[:1]))


def hold_checks(name, records, replan_steps, steps):
    check(len(records) == 1, f"{name}: one record", repr(len(records)))
    for r in records:
        check(r.get("outcome") == "failure", f"{name}: outcome failure (holding still never succeeds)",
              f"{r.get('outcome')} {r.get('reason')}: {r.get('detail')}")
        check(r.get("replan_steps") == replan_steps, f"{name}: replan_steps {replan_steps} recorded",
              repr(r.get("replan_steps")))
        check(queried_steps(r) == steps, f"{name}: queries at steps {steps}", repr(queried_steps(r)))
        actions = r.get("actions", [])
        check(len(actions) == EPISODE_STEPS and all(a[7] == 1.0 for a in actions),
              f"{name}: {EPISODE_STEPS} actions, gripper open in all", f"{len(actions)} actions")


# (d1) The openpi-style example server; its metadata asks for replan_steps 40.
run_d1 = os.path.join(work, "D1")
server = Background([PYTHON, "-B", os.path.join(EXAMPLES, "openpi_style_server.py"), "--port", "0",
                     "--replan-steps", "40"], "openpi_style_server.py")
port = server.port()
if check(port is not None, "D1: openpi_style_server.py prints its port", server.stderr()):
    code, stderr, _ = run([wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", "--split", "test",
                           "--filter", r"^test/animal/0$", "--picture-cache", cache,
                           "--run-dir", run_d1], RUN_S)
    wiser_ok("D1 example server", code, stderr)
    hold_checks("D1", read_episodes(run_d1), 40, [0, 40, 80])
check(server.stop() == 0, "D1: openpi_style_server.py exits 0 on SIGTERM", server.stderr())

# (d2) The dial-in example; wiser's --replan-steps 10 overrides the 30 of its metadata. wiser listens
# on every address (the default), so it needs a token: both sides read WISER_TOKEN.
run_d2 = os.path.join(work, "D2")
os.environ["WISER_TOKEN"] = "e2e-token-d2"
wiser_serve = Background([wiser, "serve", "--port", "0", "--split", "test", "--filter",
                          r"^test/fruit/2$", "--picture-cache", cache, "--replan-steps", "10",
                          "--run-dir", run_d2], "wiser serve")
listening = wiser_serve.wait_for(r"wiser serve: listening on ws://[^\s:/]+:(\d+)", 120)
if check(listening is not None, "D2: wiser serve listens", wiser_serve.stderr()):
    client = Background([PYTHON, "-B", os.path.join(EXAMPLES, "dial_in_client.py"), "--url",
                         f"ws://127.0.0.1:{listening.group(1)}", "--replan-steps", "30"],
                        "dial_in_client.py")
    client_code = client.wait(RUN_S)
    check(client_code == 0, "D2: dial_in_client.py exits 0", f"exit {client_code}: {client.stderr()}")
wiser_ok("D2 example dial-in", wiser_serve.wait(60), wiser_serve.stderr())
del os.environ["WISER_TOKEN"]
hold_checks("D2", read_episodes(run_d2), 10, list(range(0, EPISODE_STEPS, 10)))

check.finish()
