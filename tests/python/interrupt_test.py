#!/usr/bin/python3
"""Interrupts and a dial-in client that gave up: how `wiser eval` and `wiser serve` end.

1. SIGTERM during `wiser eval` (expert, nine episodes): exit 143, a message that says how many
   planned episodes the folder holds and the command that resumes; every line of episodes.jsonl is
   whole. Running that command finishes the run (exit 0, each planned episode once).
2. SIGINT while `wiser serve` waits for its first policy: exit 130, the same message; the progress
   line said how long it waits (--connect-timeout).
3. A dial-in client that gives up (a policy that always raises, max_reconnects=1): `wiser serve`
   (connect timeout 1800 s) ends once the policy has been gone for its reconnect timeout (the
   handshake timeout, 2 s), exit 1, naming why and the command that resumes.

usage: interrupt_test.py WISER_BINARY WORK_DIR
"""
import json
import os
import shlex
import shutil
import signal
import sys
import time

from test_support import EXAMPLES, PYTHON, Background, Checks, run

BOUND_S = 600
check = Checks()
wiser, work = sys.argv[1:3]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
cache = os.path.join(work, "pictures")


def lines(run_dir):
    """episodes.jsonl's lines ([] while it is missing)."""
    path = os.path.join(run_dir, "episodes.jsonl")
    return open(path).read().splitlines() if os.path.exists(path) else []


def resume_command(stderr, command):
    """The words of the `COMMAND: resume with: ...` line, or None."""
    for line in stderr.splitlines():
        prefix = f"{command}: resume with: "
        if line.startswith(prefix):
            return shlex.split(line[len(prefix):])
    return None


# ---- 1. SIGTERM during eval, then resume ---------------------------------------------------------
run_1 = os.path.join(work, "eval")
eval_cmd = [wiser, "eval", "--policy", "expert", "--split", "test", "--filter",
            r"^test/fruit/[0-8]$", "--frames=false", "--picture-cache", cache, "--run-dir", run_1]
proc = Background(eval_cmd, "wiser eval")
deadline = time.monotonic() + BOUND_S
while time.monotonic() < deadline and proc.proc.poll() is None and not lines(run_1):
    time.sleep(0.02)
running = proc.proc.poll() is None and len(lines(run_1)) >= 1
check(running, "1: eval recorded its first episode and is still running", proc.stderr())
if running:
    proc.proc.send_signal(signal.SIGTERM)
code = proc.wait(60)
stderr = proc.stderr(100000)
recorded = lines(run_1)
check(code == 143, "1: SIGTERM ends eval with exit 143", f"exit {code}: {stderr[-800:]}")
check(f"eval: interrupted by SIGTERM: {len(recorded)} of 9 planned episodes are recorded in {run_1}"
      in stderr, "1: ... saying how many planned episodes the folder holds", stderr[-800:])
whole = True
for line in recorded:
    try:
        json.loads(line)
    except ValueError:
        whole = False
check(whole and 1 <= len(recorded) < 9, "1: every line of episodes.jsonl is whole",
      f"{len(recorded)} lines")
resume = resume_command(stderr, "eval")
check(resume is not None and resume[1:] == eval_cmd[1:] and resume[0] == "wiser",
      "1: ... and the command that resumes, quoted for the shell", repr(resume))
code, stderr, _ = run([wiser, *resume[1:]] if resume else eval_cmd, BOUND_S)
records = [json.loads(line) for line in lines(run_1)]
keys = sorted((r.get("task_id"), r.get("episode")) for r in records)
check(code == 0 and len(keys) == 9 and len(set(keys)) == 9,
      "1: the resumed run finishes: exit 0, each of the nine episodes once",
      f"exit {code}, {keys}: {stderr[-600:]}")
check(f"{len(recorded)} already in {run_1}" in stderr,
      "1: ... keeping the episodes recorded before the interrupt", stderr[-600:])

# ---- 2. SIGINT while serve waits -------------------------------------------------------------------
run_2 = os.path.join(work, "serve_wait")
serve = Background([wiser, "serve", "--host", "127.0.0.1", "--port", "0", "--split", "test",
                    "--filter", r"^test/fruit/0$", "--picture-cache", cache, "--run-dir", run_2],
                   "wiser serve")
waiting = serve.wait_for(r"waiting up to 1800 s \(--connect-timeout\) for a policy to dial in", 60)
check(waiting is not None, "2: serve says it waits, and for how long", serve.stderr())
if serve.proc.poll() is None:
    serve.proc.send_signal(signal.SIGINT)
code = serve.wait(60)
stderr = serve.stderr(100000)
check(code == 130, "2: SIGINT ends serve with exit 130", f"exit {code}: {stderr[-800:]}")
check(f"serve: interrupted by SIGINT: 0 of 1 planned episodes are recorded in {run_2}" in stderr
      and (resume_command(stderr, "serve") or [""])[1:2] == ["serve"],
      "2: ... saying what is recorded and the command that resumes", stderr[-800:])

# ---- 3. a dial-in client that gave up ----------------------------------------------------------------
run_3 = os.path.join(work, "serve_gave_up")
serve = Background([wiser, "serve", "--host", "127.0.0.1", "--port", "0", "--split", "test",
                    "--filter", r"^test/fruit/[0-5]$", "--fail-fast", "0", "--handshake-timeout",
                    "2", "--picture-cache", cache, "--run-dir", run_3], "wiser serve")
port = serve.port(60)
check(port is not None, "3: serve listens", serve.stderr())
RAISING = ("import sys; sys.path[:0] = [{examples!r}, {python!r}]; import wiser_policy\n"
           "from openpi_style_server import HoldPolicy\n"
           "class Raising(HoldPolicy):\n"
           "    def infer(self, obs):\n"
           "        raise RuntimeError('always')\n"
           "wiser_policy.dial_in(Raising(), 'ws://127.0.0.1:{port}', max_reconnects=1)\n")
start = time.monotonic()
client = Background([PYTHON, "-B", "-c", RAISING.format(examples=EXAMPLES, python=os.path.dirname(EXAMPLES),
                                                    port=port)],
                    "raising client")
client_code = client.wait(120)
gave_up = time.monotonic()
check(client_code not in (0, None), "3: the client gives up (exit non-zero)",
      f"exit {client_code}: {client.stderr()}")
code = serve.wait(120)
ended = time.monotonic()
stderr = serve.stderr(100000)
check(code == 1 and "the policy went away and none dialed in again" in stderr
      and "reconnect timeout of 2 s" in stderr,
      "3: serve ends (exit 1): the policy went away and did not come back",
      f"exit {code}: {stderr[-1200:]}")
# Not a timing assertion: the connect timeout is 1800 s, so ending at all within the 120 s this
# test waits shows that serve stopped waiting for the policy that gave up.
check(code is not None and ended - gave_up < 120, "3: ... without waiting out --connect-timeout",
      f"{ended - gave_up:.1f} s after the client gave up")
check("waiting up to 2 s (--reconnect-timeout)" in stderr,
      "3: its progress line says it waits for the policy to come back, and how long", stderr[-1200:])
check((resume_command(stderr, "serve") or [""])[1:2] == ["serve"],
      "3: ... and names the command that resumes", stderr[-600:])
check.finish()
