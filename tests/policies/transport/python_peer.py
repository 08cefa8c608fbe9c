#!/usr/bin/python3
"""An openpi-style WebSocket peer built on Python's websockets and msgpack, for
transport_test's interop cases. Run with /usr/bin/python3 (python3-websockets,
python3-msgpack, python3-numpy):

  python_peer.py server
      Serves one connection on 127.0.0.1 (any free port, printed as the first line
      of stdout) the way openpi's policy server does: compression off, no size
      limit, GET /healthz -> 200, metadata map on connect, then for each
      observation a reply {"actions": (4, n) float32, "server_timing": {...}}
      where row i is observation/state + i. A prompt of "raise" gets openpi's
      error path: a text frame with a traceback, then close code 1011.

  python_peer.py client PORT
      Connects to ws://127.0.0.1:PORT like openpi's client, reads the metadata,
      sends two observations and checks each reply's actions (state * 2), then
      closes. Exits non-zero with a message on any mismatch.

The numpy hooks follow docs/policies.md, "Wire format" (BIN keys
__ndarray__/data/dtype/shape).
"""

import asyncio
import http
import sys

import msgpack
import numpy as np
import websockets


def pack_hook(obj):
    if isinstance(obj, np.ndarray):
        return {b"__ndarray__": True, b"data": obj.tobytes(), b"dtype": obj.dtype.str,
                b"shape": obj.shape}
    if isinstance(obj, np.generic):
        return {b"__npgeneric__": True, b"data": obj.item(), b"dtype": obj.dtype.str}
    raise TypeError(f"cannot pack {type(obj)}")


def unpack_hook(obj):
    if b"__ndarray__" in obj:
        return np.ndarray(buffer=obj[b"data"], dtype=np.dtype(obj[b"dtype"]), shape=obj[b"shape"])
    if b"__npgeneric__" in obj:
        return np.dtype(obj[b"dtype"]).type(obj[b"data"])
    return obj


def packb(obj):
    return msgpack.packb(obj, default=pack_hook, use_bin_type=True)


def unpackb(data):
    return msgpack.unpackb(data, object_hook=unpack_hook, raw=False)


async def serve():
    done = asyncio.get_running_loop().create_future()

    async def health(path, request_headers):
        if path == "/healthz":
            return http.HTTPStatus.OK, [], b"OK\n"
        return None

    async def handler(ws, path=None):
        try:
            await ws.send(packb({"server": "python_peer", "action_horizon": 4}))
            async for message in ws:
                obs = unpackb(message)
                if obs.get("prompt") == "raise":
                    await ws.send("Traceback (most recent call last):\n  ValueError: raise requested")
                    await ws.close(code=1011, reason="Internal server error")
                    break
                state = obs["observation/state"]
                actions = np.stack([state + i for i in range(4)]).astype(np.float32)
                await ws.send(packb({"actions": actions, "server_timing": {"infer_ms": 1.5}}))
        finally:
            if not done.done():
                done.set_result(None)

    async with websockets.serve(handler, "127.0.0.1", 0, compression=None, max_size=None,
                                process_request=health) as server:
        port = next(iter(server.sockets)).getsockname()[1]
        print(port, flush=True)
        await asyncio.wait_for(done, timeout=60)


async def client(port):
    async with websockets.connect(f"ws://127.0.0.1:{port}", compression=None,
                                  max_size=None) as ws:
        metadata = unpackb(await asyncio.wait_for(ws.recv(), 20))
        if metadata != {"policy": "wiser-test"}:
            sys.exit(f"python_peer client: metadata {metadata!r}")
        for step in range(2):
            state = np.array([0.5, -1.0, 2.0 + step], dtype=np.float32)
            image = np.full((2, 2, 3), step, dtype=np.uint8)
            await ws.send(packb({"observation/state": state, "observation/image": image,
                                 "prompt": "pick", "step": np.int64(step)}))
            reply = await asyncio.wait_for(ws.recv(), 20)
            if not isinstance(reply, bytes):
                sys.exit(f"python_peer client: got a text frame {reply!r}")
            actions = unpackb(reply)["actions"]
            if actions.dtype != np.float32 or not np.array_equal(actions, state[None, :] * 2):
                sys.exit(f"python_peer client: step {step} actions {actions!r}")
    print("python_peer client: ok", flush=True)


def main():
    if sys.argv[1:] == ["server"]:
        asyncio.run(serve())
    elif len(sys.argv) == 3 and sys.argv[1] == "client":
        asyncio.run(client(int(sys.argv[2])))
    else:
        sys.exit("usage: python_peer.py server | client PORT")


if __name__ == "__main__":
    main()
