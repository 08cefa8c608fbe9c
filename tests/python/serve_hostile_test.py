#!/usr/bin/python3
"""`wiser serve` under hostile clients, its token and its slots.

1. One run with a token: idle clients (a TCP connection that sends nothing, a WebSocket that never
   sends its metadata), garbage (bytes that are not HTTP, a WebSocket whose metadata is not msgpack),
   wrong and missing tokens, plain HTTP (GET / and a health check), a second valid policy while the
   only slot is taken, and a policy with other metadata. None of them stops the run or lands in
   episodes.jsonl; each gets its fitting answer (close 1008 / 1002 / 1013, HTTP 401 / 426 / 200) and
   a line in RUN/connections.jsonl; the valid client (the dial-in example, token from WISER_TOKEN)
   completes the run with no error episode, and the token is in no log or run file.
2. Binding a non-loopback address: refused (exit 2) without a token, allowed with --no-token; bad
   token flags are usage errors.
3. --jobs 2 with --token-file: two policies (dial_in(token=...)) evaluate in parallel; a third is
   told that every slot is taken (close 1013).

usage: serve_hostile_test.py WISER_BINARY WORK_DIR
"""
import asyncio
import http.client
import json
import os
import shutil
import socket
import sys
import time

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import msgpack  # noqa: E402
import websockets  # noqa: E402

from test_support import EXAMPLES, HERE, PYTHON, Background, Checks, read_episodes, run  # noqa: E402

RUN_S = 600
# The metadata of the examples' HoldPolicy(20): what the valid client sends.
HOLD_METADATA = msgpack.packb({"replan_steps": 20, "needs_wrist_camera": True,
                               "wiser/observations": [], "wiser/episode_events": True})
TOKEN = "hostile-test-token-7f3a"
HANDSHAKE_S = 3.0

wiser, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
cache = os.path.join(work, "pictures")
check = Checks()
os.environ.pop("WISER_TOKEN", None)


def read_connections(run_dir):
    """RUN_DIR/connections.jsonl as a list of dicts ([] while it is missing)."""
    path = os.path.join(run_dir, "connections.jsonl")
    return [json.loads(line) for line in open(path)] if os.path.exists(path) else []


def events(log, name):
    return [e for e in log if e.get("event") == name]


def serve(run_dir, *args, env_token=None):
    if env_token is not None:
        os.environ["WISER_TOKEN"] = env_token
    try:
        proc = Background([wiser, "serve", "--port", "0", "--picture-cache", cache, "--run-dir",
                           run_dir, *args], "wiser serve")
    finally:
        os.environ.pop("WISER_TOKEN", None)
    listening = proc.wait_for(r"^wiser serve: listening on ws://[^\s:/]+:(\d+)\s*$", 120)
    return proc, (int(listening.group(1)) if listening else None)


def auth(token):
    return {"Authorization": f"Bearer {token}"} if token else None


async def ws_client(url, token, send=None, hold_s=30.0):
    """Opens a WebSocket (with `token`), sends `send` (if any) and waits for the server to close it.
    Returns ("http", status) if the upgrade was refused, else ("close", code, reason, seconds)."""
    start = time.monotonic()
    try:
        ws = await websockets.connect(url, extra_headers=auth(token), ping_interval=None,
                                      compression=None, open_timeout=10, close_timeout=5)
    except websockets.InvalidStatusCode as error:
        return ("http", error.status_code)
    try:
        if send is not None:
            await ws.send(send)
        await asyncio.wait_for(ws.recv(), hold_s)
        return ("message", None, "", time.monotonic() - start)
    except websockets.ConnectionClosed:
        return ("close", ws.close_code, ws.close_reason, time.monotonic() - start)
    except asyncio.TimeoutError:
        return ("open", None, "", time.monotonic() - start)
    finally:
        await ws.close()


def raw_tcp(port, data, hold_s=30.0):
    """Sends `data` (may be empty) over plain TCP and reads until the server closes: (bytes read,
    seconds until the close)."""
    start = time.monotonic()
    with socket.create_connection(("127.0.0.1", port), timeout=hold_s) as s:
        if data:
            s.sendall(data)
        got = b""
        try:
            while True:
                chunk = s.recv(4096)
                if not chunk:
                    break
                got += chunk
        except (socket.timeout, ConnectionResetError):
            pass
    return got, time.monotonic() - start


def http_get(port, path):
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        connection.request("GET", path)
        return connection.getresponse().status
    finally:
        connection.close()


def dial_in_other_policy(url):
    """wiser_policy.dial_in with a policy whose metadata differs from the run's: the text of the
    ConnectionError it raises ("" if it returned)."""
    sys.path.insert(0, EXAMPLES)
    import wiser_policy
    from openpi_style_server import HoldPolicy
    try:
        wiser_policy.dial_in(HoldPolicy(7), url, token=TOKEN, connect_timeout=10, max_reconnects=0)
    except ConnectionError as error:
        return str(error)
    return ""


async def gather_in_threads(*calls):
    loop = asyncio.get_running_loop()
    return await asyncio.gather(*(loop.run_in_executor(None, call) for call in calls))


# ---- 1. hostile clients around one valid policy ---------------------------------------------------
run_1 = os.path.join(work, "hostile")
# The valid policy (the dial-in example's HoldPolicy, gated) holds its first query until the idle
# clients have timed out, so it is under evaluation when their handshake timeout ends however fast
# the twelve episodes run (a fixed count held only while episodes were slow: twelve took 2 s here).
wiser_serve, port = serve(run_1, "--host", "127.0.0.1", "--split", "test", "--filter",
                          r"^test/animal/", "--handshake-timeout", str(HANDSHAKE_S),
                          "--connect-timeout", "120", env_token=TOKEN)
check(port is not None, "1: wiser serve (token from WISER_TOKEN) listens", wiser_serve.stderr())
url = f"ws://127.0.0.1:{port}"


async def hostile():
    """Hostile clients around the valid policy: the idle ones start first and hold on while it
    dials in; once it is being evaluated, another valid one and another policy try their luck."""
    loop = asyncio.get_running_loop()
    idle_ws = asyncio.ensure_future(ws_client(url, TOKEN))  # upgrades, never sends metadata
    idle_tcp = loop.run_in_executor(None, raw_tcp, port, b"")
    await asyncio.sleep(0.3)
    os.environ["WISER_TOKEN"] = TOKEN  # the example client reads it, unchanged
    client = Background([PYTHON, "-B", os.path.join(HERE, "gated_dial_in_client.py"), url, run_1,
                         "2", str(HANDSHAKE_S + 20)], "gated_dial_in_client.py")
    os.environ.pop("WISER_TOKEN", None)
    others = asyncio.gather(
        ws_client(url, TOKEN, send=b"\xc1\xff"),  # two bytes of garbage as metadata
        ws_client(url, "not-the-token", send=msgpack.packb({})),
        ws_client(url, None, send=msgpack.packb({})),
        gather_in_threads(lambda: raw_tcp(port, b"\x16\x03\x01\x00\xff garbage\r\n\r\n"),
                          lambda: http_get(port, "/"), lambda: http_get(port, "/healthz")))
    connected = await loop.run_in_executor(
        None, lambda: wiser_serve.wait_for(r"wiser serve: \S+ connected", 120))
    during = await asyncio.gather(ws_client(url, TOKEN, send=HOLD_METADATA),
                                  ws_client(url, TOKEN, send=msgpack.packb({"replan_steps": 7})),
                                  loop.run_in_executor(None, dial_in_other_policy, url))
    return client, connected, await idle_ws, await idle_tcp, await others, during


client, connected, idle_ws, idle_tcp, others, (full, other_policy, other_dial_in) = \
    asyncio.run(hostile())
garbage_ws, wrong_token, no_token, (garbage_tcp, plain_get, health) = others
check(connected is not None, "1: the valid policy connects", wiser_serve.stderr())
check(idle_ws[0] == "close" and idle_ws[1] == 1008 and "no first message" in idle_ws[2],
      "1: the idle WebSocket is closed with 1008 (no metadata in time)", repr(idle_ws))
check(idle_ws[0] == "close" and idle_ws[3] < HANDSHAKE_S + 5,
      "1: ... within the handshake timeout", repr(idle_ws))
check(idle_tcp[0] == b"" and idle_tcp[1] < HANDSHAKE_S + 5,
      "1: the idle TCP connection is closed within the handshake timeout", repr(idle_tcp))
check(garbage_ws[:2] == ("close", 1002) and "not msgpack" in garbage_ws[2],
      "1: garbage metadata is closed with 1002 and the reason", repr(garbage_ws))
check(wrong_token == ("http", 401), "1: a wrong token gets HTTP 401 before the upgrade",
      repr(wrong_token))
check(no_token == ("http", 401), "1: no token gets HTTP 401", repr(no_token))
check(b"101" not in garbage_tcp[0], "1: bytes that are not HTTP are dropped", repr(garbage_tcp))
check(plain_get == 426 and health == 200, "1: plain HTTP: GET / 426, GET /healthz 200",
      f"{plain_get} {health}")
check(full[:2] == ("close", 1013) and "taken" in full[2],
      "1: a second valid policy is told every slot is taken (1013)", repr(full))
check(other_policy[:2] == ("close", 4008)
      and other_policy[2] == "metadata differs from the policy this run evaluates",
      "1: a policy with other metadata is refused (4008) with a reason that fits the close frame",
      repr(other_policy))
check("refused this policy (close 4008)" in other_dial_in and "--allow-policy-change" in other_dial_in
      and "--run-dir" in other_dial_in,
      "1: dial_in maps 4008 to the full message with the ways out", repr(other_dial_in))

client_code = client.wait(RUN_S)
check(client_code == 0, "1: the dial-in client exits 0 (wiser closed with 1000)",
      f"exit {client_code}: {client.stderr()}")
code = wiser_serve.wait(120)
stderr = wiser_serve.stderr(100000)
check(code == 0, "1: wiser serve exits 0", stderr[-2000:])
records = read_episodes(run_1)
check(len(records) == 12 and all(r.get("outcome") != "error" for r in records),
      "1: twelve episodes, none in error", repr([(r.get("outcome"), r.get("reason")) for r in records]))
log = read_connections(run_1)
kinds = [e.get("event") for e in log]
for name, count in [("listening", 1), ("unauthorized", 2), ("rejected", 2), ("timeout", 2),
                    ("bad_request", 1), ("http", 1), ("health", 1), ("full", 1), ("connected", 1)]:
    check(len(events(log, name)) >= count, f"1: connections.jsonl has {count}+ '{name}' line(s)",
          repr(kinds))
check(all("time" in e and ("peer" in e or e["event"] == "listening") for e in log),
      "1: every line has a time and a peer", repr(log[:3]))
timeouts = [e["time"] for e in events(log, "timeout")]
connects = [e["time"] for e in events(log, "connected")]
check(timeouts and connects and min(connects) < min(timeouts),
      "1: the valid policy was evaluating before the idle clients timed out", f"{connects} {timeouts}")
check("refused (unauthorized, HTTP 401)" in stderr and "refused (timeout" in stderr,
      "1: refusals are on stderr too", stderr[-1500:])
refusal = [line for line in stderr.splitlines() if "close 4008" in line]
check(refusal and '"replan_steps":7' in refusal[0] and '"replan_steps":20' in refusal[0]
      and "--allow-policy-change" in refusal[0] and "--run-dir" in refusal[0],
      "1: wiser serve's refusal names both metadata maps and the ways out", repr(refusal))
leaks = [name for name in os.listdir(run_1) if os.path.isfile(os.path.join(run_1, name)) and
         TOKEN in open(os.path.join(run_1, name), errors="replace").read()]
check(TOKEN not in stderr and not leaks, "1: the token is in no log or run file", repr(leaks))

# ---- 2. binding beyond loopback, token flags ------------------------------------------------------
TASK = ["--split", "test", "--filter", r"^test/animal/0$"]
code, stderr, _ = run([wiser, "serve", "--host", "0.0.0.0", "--port", "0", *TASK, "--run-dir",
                       os.path.join(work, "open")], 60)
check(code == 2 and "refusing to listen on 0.0.0.0 without a token" in stderr
      and "--no-token" in stderr, "2: 0.0.0.0 without a token is refused (exit 2)", stderr[-600:])
check(not os.path.exists(os.path.join(work, "open")),
      "2: ... and leaves no run folder behind", str(os.listdir(work)))
code, stderr, _ = run([wiser, "serve", "--port", "0", "--no-token", "--connect-timeout", "0.5",
                       *TASK, "--run-dir", os.path.join(work, "no_token")], 120)
check(code == 1 and "listening on ws://0.0.0.0:" in stderr and "connect_failed" in stderr,
      "2: --no-token listens on 0.0.0.0 (then no policy comes: connect_failed)", stderr[-600:])
missing = os.path.join(work, "no-such-token-file")
code, stderr, _ = run([wiser, "serve", "--token-file", missing, *TASK, "--run-dir",
                       os.path.join(work, "bad")], 60)
check(code == 2 and f"--token-file '{missing}' cannot be read" in stderr,
      "2: an unreadable --token-file is a usage error naming it", stderr[-400:])
code, stderr, _ = run([wiser, "serve", "--token-file", missing, "--no-token", *TASK, "--run-dir",
                       os.path.join(work, "bad")], 60)
check(code == 2 and "exclude each other" in stderr, "2: --token-file with --no-token exits 2",
      stderr[-400:])
os.environ["WISER_TOKEN"] = "two words"
code, stderr, _ = run([wiser, "serve", *TASK, "--run-dir", os.path.join(work, "bad")], 60)
os.environ.pop("WISER_TOKEN")
check(code == 2 and "WISER_TOKEN holds a character other than visible ASCII" in stderr,
      "2: a WISER_TOKEN with a space is a usage error", stderr[-400:])
empty = os.path.join(work, "empty-token")
open(empty, "w").write("\n")
code, stderr, _ = run([wiser, "serve", "--token-file", empty, *TASK, "--run-dir",
                       os.path.join(work, "bad")], 60)
check(code == 2 and "is empty" in stderr, "2: an empty token file exits 2", stderr[-400:])

# ---- 3. --jobs 2, token from a file -----------------------------------------------------------------
token_file = os.path.join(work, "token")
with open(token_file, "w") as f:
    f.write("file-token-42\n")
run_3 = os.path.join(work, "jobs2")
wiser_serve, port = serve(run_3, "--token-file", token_file, "--jobs", "2", "--split", "test",
                          "--filter", r"^test/animal/[0-3]$", "--connect-timeout", "120")
check(port is not None, "3: wiser serve --jobs 2 listens on 0.0.0.0 with --token-file",
      wiser_serve.stderr())
url = f"ws://127.0.0.1:{port}"
DIAL = ("import sys; sys.path[:0] = [{examples!r}, {python!r}]; import wiser_policy; "
        "from openpi_style_server import HoldPolicy; "
        "wiser_policy.dial_in(HoldPolicy(20), {url!r}, token='file-token-42')")
code_text = DIAL.format(examples=EXAMPLES, python=os.path.join(EXAMPLES, ".."), url=url)
clients = [Background([PYTHON, "-B", "-c", code_text], f"dial-in {i}") for i in range(2)]
deadline = time.monotonic() + 120
while time.monotonic() < deadline and \
        len(events(read_connections(run_3), "connected")) < 2 and wiser_serve.proc.poll() is None:
    time.sleep(0.1)
check(len(events(read_connections(run_3), "connected")) == 2, "3: two policies connect",
      wiser_serve.stderr())
third = asyncio.run(ws_client(url, "file-token-42", send=HOLD_METADATA))
check(third[:2] == ("close", 1013) and "all 2 policy connections are taken" in third[2],
      "3: a third is told 'all 2 policy connections are taken' (1013)", repr(third))
for i, c in enumerate(clients):
    code = c.wait(RUN_S)
    check(code == 0, f"3: dial-in client {i} exits 0", f"exit {code}: {c.stderr()}")
code = wiser_serve.wait(120)
check(code == 0, "3: wiser serve --jobs 2 exits 0", wiser_serve.stderr())
records = read_episodes(run_3)
check(len(records) == 4 and all(r.get("outcome") != "error" for r in records),
      "3: four episodes, none in error", repr([(r.get("outcome"), r.get("reason")) for r in records]))
peers = {e["peer"] for e in events(read_connections(run_3), "connected")}
check(len(peers) == 2, "3: two distinct connections evaluated", repr(peers))
check.finish()
