#!/usr/bin/python3
"""wiser against policy servers that misbehave: every error reason code, exit codes, no hangs.

Part 1 checks, without wiser, that misbehaving_server.py misbehaves as intended (seen through
wiser_policy.PolicyClient). Part 2 points `wiser eval` at each mode and checks the episode record
(outcome "error", the exact reason, a detail substring), the exit code 1, and that wiser finished
within a bound.

usage: robustness_test.py WISER_BINARY WORK_DIR
"""
import concurrent.futures
import os
import shutil
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import websockets  # noqa: E402

import wiser_policy  # noqa: E402
from test_support import (HERE, PYTHON, Background, Checks, free_port, read_episodes, run,  # noqa
                          wiser_has)

BOUND_S = 120        # no case may take longer: errors must end episodes, not hang them
ONE_TASK = ["--split", "test", "--filter", r"^test/animal/0$"]
TWO_TASKS = ["--split", "test", "--filter", r"^test/animal/(0|7)$", "--jobs", "1"]  # in order
SERVER_ERROR_TEXT = "policy exploded: test 42"

wiser, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
cache = os.path.join(work, "pictures")
check = Checks()


def start_server(mode):
    server = Background([PYTHON, "-B", os.path.join(HERE, "misbehaving_server.py"), "--mode", mode,
                         "--port", "0"], f"misbehaving_server {mode}")
    return server, server.port()


# ---- Part 1: the helper misbehaves as intended -----------------------------------------------------

def client_outcome(mode):
    """What a PolicyClient sees: an exception class name and, for replies, wiser's reason code."""
    server, port = start_server(mode)
    if port is None:
        return f"no port: {server.stderr()}"
    try:
        client = wiser_policy.PolicyClient(f"ws://127.0.0.1:{port}", timeout=3)
    except Exception as error:
        server.stop()
        return type(error).__name__
    try:
        for _ in range(3):
            obs = wiser_policy.example_observation(client.metadata)
            reply = client.infer(obs)
            wiser_policy.check_reply(reply)
        return "ok"
    except wiser_policy.ReplyError as error:
        return error.reason
    except wiser_policy.ServerError as error:
        return f"ServerError {error.close_code}" + (" text" if SERVER_ERROR_TEXT in error.text else "")
    except websockets.ConnectionClosed as error:
        return f"ConnectionClosed {error.code}"
    except Exception as error:
        return type(error).__name__
    finally:
        try:
            client.close()
        except Exception:
            pass
        server.stop()


expected_by_client = {
    "handshake-not-map": "ProtocolError", "handshake-garbage": "FormatError",
    "not-msgpack": "FormatError", "truncated": "ValueError", "too-large": "ok",
    "missing-actions": "missing_actions", "int64": "bad_dtype", "bool": "bad_dtype",
    "list": "bad_dtype", "shape-20x7": "bad_shape", "shape-1d": "bad_shape", "empty": "empty_chunk",
    "nan": "non_finite_action", "inf": "non_finite_action", "server-error": "ServerError 1011 text",
    "hang": "TimeoutError", "disconnect": "ConnectionClosed 1006",
    "close-mid-episode": "ConnectionClosed 1000", "disconnect-once": "ConnectionClosed 1006",
}
with concurrent.futures.ThreadPoolExecutor(8) as pool:
    seen = dict(zip(expected_by_client, pool.map(client_outcome, expected_by_client)))
for mode, expected in expected_by_client.items():
    got = seen[mode]
    # msgpack's exception names differ across versions: any ValueError subclass will do.
    ok = got == expected or (expected in ("FormatError", "ValueError") and
                             got in ("FormatError", "ValueError", "ExtraData", "UnpackValueError",
                                     "StackError"))
    check(ok, f"helper mode {mode}: a client sees {expected}", f"got {got}")

# ---- Part 2: wiser records each error ---------------------------------------------------------------

if not wiser_has(wiser, "eval"):
    check(False, "wiser has the eval command", f"`{wiser} eval --help` failed: part 2 not run")
    check.finish()

# name, server mode (None: nothing listens), extra flags, reason, detail substring, tasks
CASES = [
    ("missing_actions", "missing-actions", [], "missing_actions", "", ONE_TASK),
    ("connect_failed", None, ["--connect-timeout", "2"], "connect_failed", "", ONE_TASK),
    ("handshake_not_map", "handshake-not-map", [], "handshake_invalid", "", ONE_TASK),
    ("handshake_garbage", "handshake-garbage", [], "handshake_invalid", "", ONE_TASK),
    ("reply_not_msgpack", "not-msgpack", [], "reply_not_msgpack", "", ONE_TASK),
    ("reply_truncated", "truncated", [], "reply_not_msgpack", "", ONE_TASK),
    ("message_too_large", "too-large", ["--max-message-mb", "1"], "message_too_large", "", ONE_TASK),
    ("bad_dtype_int64", "int64", [], "bad_dtype", "", ONE_TASK),
    ("bad_dtype_bool", "bool", [], "bad_dtype", "", ONE_TASK),
    ("bad_dtype_list", "list", [], "bad_dtype", "", ONE_TASK),
    ("bad_shape_20x7", "shape-20x7", [], "bad_shape", "(20, 7)", ONE_TASK),
    ("bad_shape_1d", "shape-1d", [], "bad_shape", "", ONE_TASK),
    ("empty_chunk", "empty", [], "empty_chunk", "", ONE_TASK),
    ("non_finite_nan", "nan", [], "non_finite_action", "", ONE_TASK),
    ("non_finite_inf", "inf", [], "non_finite_action", "", ONE_TASK),
    ("server_error", "server-error", [], "server_error", SERVER_ERROR_TEXT, ONE_TASK),
    ("step_timeout", "hang", ["--step-timeout", "1"], "step_timeout", "", ONE_TASK),
    ("disconnected", "disconnect", [], "disconnected", "", ONE_TASK),
    ("disconnected_close_1000", "close-mid-episode", [], "disconnected", "", ONE_TASK),
]


def run_wiser(name, mode, flags, tasks):
    """Runs one case: (exit code or None, stderr, elapsed s, records)."""
    server, port = (None, free_port()) if mode is None else start_server(mode)
    if port is None:
        server.stop()
        return "no port", server.stderr(), 0.0, []
    run_dir = os.path.join(work, name)
    cmd = [wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", *tasks, "--picture-cache", cache,
           "--run-dir", run_dir, *flags]
    try:
        code, stderr, elapsed = run(cmd, BOUND_S)
    finally:
        if server is not None:
            server.stop()
    return code, stderr, elapsed, read_episodes(run_dir)


def single_error_case(case):
    name, mode, flags, reason, detail, tasks = case
    code, stderr, elapsed, records = run_wiser(name, mode, flags, tasks)
    results = [(code == 1, f"{name}: wiser exits 1", f"exit {code}; stderr: {stderr[-600:]}"),
               (code is not None and elapsed < BOUND_S,
                f"{name}: wiser finishes within {BOUND_S} s (took {elapsed:.1f} s)", "")]
    record = records[0] if len(records) == 1 else {}
    results.append((len(records) == 1, f"{name}: one episode record", f"{len(records)} records"))
    results.append((record.get("outcome") == "error" and record.get("reason") == reason,
                    f"{name}: outcome error, reason {reason}",
                    f"got {record.get('outcome')!r} {record.get('reason')!r}: {record.get('detail')!r}"))
    if detail:
        results.append((detail in record.get("detail", ""), f"{name}: detail names {detail!r}",
                        repr(record.get("detail"))))
        results.append((detail in stderr, f"{name}: stderr shows the detail", stderr[-600:]))
    return results


# The first case alone (it fills the picture cache), then the rest side by side.
results = [single_error_case(CASES[0])]
with concurrent.futures.ThreadPoolExecutor(min(4, os.cpu_count() or 1)) as pool:
    results += list(pool.map(single_error_case, CASES[1:]))
for case_results in results:
    for condition, what, detail in case_results:
        check(condition, what, detail)

# Reconnect between episodes: the first episode loses its connection, the second is served.
code, stderr, elapsed, records = run_wiser("disconnect_once", "disconnect-once", [], TWO_TASKS)
check(code == 1 and elapsed < BOUND_S, "disconnect_once: wiser exits 1 in time",
      f"exit {code}; {elapsed:.0f} s; {stderr[-600:]}")
check(len(records) == 2, "disconnect_once: both episodes recorded (--on-error continue)",
      f"{len(records)} records")
if len(records) == 2:
    check(records[0].get("outcome") == "error" and records[0].get("reason") == "disconnected",
          "disconnect_once: first episode is error disconnected",
          f"{records[0].get('outcome')} {records[0].get('reason')}")
    check(records[1].get("outcome") in ("success", "failure"),
          "disconnect_once: second episode ran (wiser reconnected)",
          f"{records[1].get('outcome')} {records[1].get('reason')}: {records[1].get('detail')}")

# --on-error: continue records every task, stop ends the run at the first error episode.
code, stderr, elapsed, records = run_wiser("on_error_continue", "shape-20x7", [], TWO_TASKS)
check(code == 1 and len(records) == 2 and all(r.get("reason") == "bad_shape" for r in records),
      "--on-error continue (default): two bad_shape records, exit 1",
      f"exit {code}; {[(r.get('task_id'), r.get('reason')) for r in records]}")
code, stderr, elapsed, records = run_wiser("on_error_stop", "shape-20x7", ["--on-error", "stop"],
                                           TWO_TASKS)
check(code == 1 and len(records) == 1 and records[0].get("reason") == "bad_shape",
      "--on-error stop: stops after the first error episode, exit 1",
      f"exit {code}; {[(r.get('task_id'), r.get('reason')) for r in records]}; {stderr[-400:]}")

# A bad flag value is a usage error.
code, stderr, _ = run([wiser, "eval", "--policy", "ws://127.0.0.1:1", "--on-error", "maybe"], 60)
check(code == 2 and "on-error" in stderr, "--on-error maybe: exit 2 naming the flag",
      f"exit {code}: {stderr[-300:]}")

check.finish()
