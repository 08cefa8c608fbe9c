#!/usr/bin/python3
"""A policy server that breaks the protocol in one chosen way, for robustness_test.py.

usage: misbehaving_server.py --mode MODE [--port 0] [--host 127.0.0.1]

Prints `misbehaving_server: serving on ws://HOST:PORT` on stderr once it listens; runs until SIGTERM
(exit 0). Modes (the wiser reason code each should produce in brackets):
  handshake-not-map  metadata is a msgpack array            [handshake_invalid]
  handshake-garbage  metadata is not msgpack                [handshake_invalid]
  not-msgpack        reply is not msgpack                   [reply_not_msgpack]
  truncated          reply is a msgpack map cut short       [reply_not_msgpack]
  too-large          reply is a valid 2 MiB map             [message_too_large with --max-message-mb 1]
  missing-actions    reply has "action", not "actions"      [missing_actions]
  int64 | bool | list  actions of that type                 [bad_dtype]
  shape-20x7 | shape-1d  actions of shape (20, 7) / (8,)    [bad_shape]
  empty              actions of shape (0, 8)                [empty_chunk]
  nan | inf          NaN in row 0 / +Inf in row 5           [non_finite_action]
  server-error       wiser_policy.serve() with a policy that raises  [server_error]
  hang               never replies                          [step_timeout]
  disconnect         answers 2 queries, then drops the TCP connection   [disconnected]
  close-mid-episode  answers 2 queries, then closes with code 1000      [disconnected]
  disconnect-once    like disconnect on the first connection; later ones are served normally
"""
import argparse
import asyncio
import os
import signal
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import numpy as np  # noqa: E402
import websockets  # noqa: E402

import wiser_policy  # noqa: E402
from wiser_policy import packb, unpackb  # noqa: E402

SERVER_ERROR_TEXT = "policy exploded: test 42"
MODES = ["handshake-not-map", "handshake-garbage", "not-msgpack", "truncated", "too-large",
         "missing-actions", "int64", "bool", "list", "shape-20x7", "shape-1d", "empty", "nan", "inf",
         "server-error", "hang", "disconnect", "close-mid-episode", "disconnect-once"]


def hold(obs, rows=20, dtype=np.float32):
    """A chunk that holds the current arm joints with the gripper open."""
    return np.tile(np.append(obs["observation/state"][:7], 1.0), (rows, 1)).astype(dtype)


def bad_reply(mode, obs):
    """The reply frame for the reply-level modes."""
    good = hold(obs)
    if mode == "not-msgpack":
        return b"\xc1\xc1 this is not msgpack"
    if mode == "truncated":
        return packb({"actions": good})[:-7]
    if mode == "too-large":
        return packb({"actions": good, "padding": b"\0" * (2 << 20)})
    if mode == "missing-actions":
        return packb({"action": good})
    if mode == "int64":
        return packb({"actions": good.astype(np.int64)})
    if mode == "bool":
        return packb({"actions": good > 0})
    if mode == "list":
        return packb({"actions": good.tolist()})
    if mode == "shape-20x7":
        return packb({"actions": good[:, :7].copy()})
    if mode == "shape-1d":
        return packb({"actions": good[0].copy()})
    if mode == "empty":
        return packb({"actions": good[:0].copy()})
    if mode == "nan":
        good[0, 0] = np.nan
        return packb({"actions": good})
    if mode == "inf":
        good[5, 7] = np.inf
        return packb({"actions": good})
    raise ValueError(mode)


class Misbehaving:
    def __init__(self, mode):
        self.mode = mode
        self.connections = 0

    async def handle(self, ws):
        index = self.connections
        self.connections += 1
        try:
            if self.mode == "handshake-not-map":
                await ws.send(packb([1, 2, 3]))
            elif self.mode == "handshake-garbage":
                await ws.send(b"\xc1\xc1\xc1")
            else:
                await ws.send(packb({}))
            answered = 0
            while True:
                obs = unpackb(await ws.recv())
                if obs.get("endpoint") == "reset":
                    await ws.send(packb({}))
                    continue
                if self.mode == "hang":
                    await ws.wait_closed()  # never answer; end when wiser gives up
                    return
                dropping = self.mode in ("disconnect", "close-mid-episode") or (
                    self.mode == "disconnect-once" and index == 0)
                if dropping and answered == 2:
                    if self.mode == "close-mid-episode":
                        await ws.close(1000)
                    else:
                        ws.transport.abort()
                    return
                if dropping or self.mode == "disconnect-once" or self.mode.startswith("handshake"):
                    await ws.send(packb({"actions": hold(obs)}))
                else:
                    await ws.send(bad_reply(self.mode, obs))
                answered += 1
        except websockets.ConnectionClosed:
            pass


class Exploding(wiser_policy.BasePolicy):
    def infer(self, obs):
        raise RuntimeError(SERVER_ERROR_TEXT)


async def main_raw(mode, host, port):
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    server = Misbehaving(mode)
    async with websockets.serve(server.handle, host, port, compression=None, max_size=None,
                                ping_interval=None) as ws_server:
        bound = ws_server.sockets[0].getsockname()[1]
        print(f"misbehaving_server: serving on ws://{host}:{bound} (mode {mode})", file=sys.stderr,
              flush=True)
        await stop.wait()


def main():
    parser = argparse.ArgumentParser(description="A policy server that breaks the protocol.")
    parser.add_argument("--mode", required=True, choices=MODES)
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=0)
    args = parser.parse_args()
    if args.mode == "server-error":
        wiser_policy.serve(Exploding(), args.host, args.port)
    else:
        asyncio.run(main_raw(args.mode, args.host, args.port))


if __name__ == "__main__":
    main()
