#!/usr/bin/python3
"""Plug a Python policy into wiser over a WebSocket.

One file, no dependencies beyond numpy, msgpack and websockets (>= 10, asyncio API): copy it into your
project or put this folder on PYTHONPATH. The protocol is openpi's: every message is one binary frame
holding one msgpack document, numpy arrays travel as maps with bin keys (see `packb`), the policy
sends its metadata map first (whichever side listens), then strict lock-step (observation in, action
chunk out). A text frame is an error report; the sender closes with code 1011 after it.

- `BasePolicy`: subclass it; set `metadata`, implement `infer` (and `reset` if you need it).
- `serve(policy, port=8000)`: the policy is the server; run `wiser eval --policy ws://HOST:PORT`.
- `dial_in(policy, "ws://HOST:PORT", token=...)`: the policy dials in to `wiser serve --port PORT`
  (the token defaults to the environment variable WISER_TOKEN, as `wiser serve` reads it).
- `PolicyClient(url)`: the environment side (what wiser does), for tests and for checking a server:
  `python3 wiser_policy.py check ws://HOST:PORT` validates the metadata, sends one synthetic
  observation and checks the reply, with the rules wiser applies (`METADATA_RULES`, `check_reply`).
- `packb` / `unpackb`: the msgpack codec with numpy arrays.

One policy state per episode stream: `serve` and `dial_in` give every connection its own policy
instance, from any of three forms: a class (`serve(MyPolicy)`: instantiated without arguments once
per connection), a zero-argument factory (`serve(lambda: MyPolicy(model))`, to share loaded weights:
called once per connection), or an instance (`serve(MyPolicy())`: each connection gets a
`copy.deepcopy` of it). Anything else is refused at start with a TypeError naming it. wiser runs
one episode at a time on a connection (`wiser eval --jobs N` opens N connections), so `reset` and
`infer` of one instance always belong to one episode.

Threading: `serve` and `dial_in` run an asyncio loop in the calling thread and call the policies'
`infer`/`reset` from one worker thread, one call at a time (also across connections, so one GPU model
shared by the instances is never called concurrently), and the loop keeps answering health checks while
the model runs. Keep-alive pings are off: wiser's `--step-timeout` bounds every exchange instead.
"""
import argparse
import asyncio
import concurrent.futures
import copy
import http
import inspect
import json
import logging
import os
import signal
import sys
import threading
import time
import traceback

import msgpack
import numpy as np
import websockets

__all__ = [
    "CONTROL_MODES", "METADATA_RULES", "AuthenticationError", "BasePolicy", "EvaluationError", "MetadataError",
    "PolicyClient", "PolicyServer", "ProtocolError", "ReplyError", "ServerError", "check_metadata",
    "action_size", "check_reply", "dial_in", "example_observation", "metadata_problem", "packb", "serve",
    "unpackb",
]

log = logging.getLogger("wiser_policy")

# Shapes of what wiser sends (see docs/policies.md).
MAIN_IMAGE_SHAPE = (224, 448, 3)
WRIST_IMAGE_SHAPE = (128, 128, 3)
STATE_SIZE = 9
ACTION_SIZE = 8
EPISODE_STEPS = 120
# The reset ("retract") configuration: 7 arm joints (rad), 2 fingers (m).
RESET_STATE = (0.0, np.pi / 8, 0.0, -5 * np.pi / 8, 0.0, 3 * np.pi / 4, np.pi / 4, 0.04, 0.04)
# The robots (`wiser/robot` in every observation, --robot): their arm joints. The state is the arm
# joints then 2 fingers (Panda 9, xArm6 8); a pd_joint_pos row the arm targets then the gripper
# (Panda 8, xArm6 7). The shapes above are the Panda's.
ARM_JOINTS = {"panda": 7, "xarm6": 6}
OPTIONAL_OBSERVATIONS = ("first_image", "depth", "segmentation", "point_cloud", "tcp_pose")
# Input/output adapters (docs/policies.md#adapters): the observation keys, square image size and
# gripper sign of the policy families wiser can feed unmodified. Each preset sets all three; the
# metadata keys wiser/image_size and wiser/gripper (or wiser's flags) override one field.
ADAPTER_PRESETS = {
    "wiser": {"keys": "wiser", "image_size": 0, "gripper": "open_positive"},
    "droid": {"keys": "droid", "image_size": 224, "gripper": "closed_fraction"},
    "libero": {"keys": "libero", "image_size": 224, "gripper": "close_positive"},
}
GRIPPER_CONVENTIONS = ("open_positive", "close_positive", "closed_fraction")
MAX_ADAPTER_IMAGE_SIZE = 1024
# The valid range of each action entry (pd_joint_pos): the Panda's URDF limits of the 7 arm joints
# (rad), then the gripper in wiser's sign; wiser clamps entries outside them (a test compares this
# table with wiser's own).
ACTION_RANGES = (
    (-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698),
    (-2.8973, 2.8973), (-0.0175, 3.7525), (-2.8973, 2.8973), (-1.0, 1.0),
)
# The control modes a policy may declare as metadata `control_mode` and the width of their action
# rows (docs/policies.md#control-modes; tasks/control_modes.h). "OSC_POSE" is osc_pose.
CONTROL_MODES = {"pd_joint_pos": 8, "pd_joint_delta_pos": 8, "pd_ee_delta_pose": 7, "pd_ee_pose": 7,
                 "osc_pose": 7}

# The metadata keys wiser reads and what it accepts, in the order it checks them: the same table as
# wiser's handshake (policies/metadata_rules.cc; a test compares the two and their verdicts). "type":
# "int" (an integer in [min, max]), "bool", "names" (a list of names from "names") or "name" (one of
# them). A key that is absent takes its default (None: the adapter's); keys not listed are ignored.
METADATA_RULES = (
    {"key": "replan_steps", "type": "int", "min": 1, "max": EPISODE_STEPS, "default": 20},
    {"key": "needs_wrist_camera", "type": "bool", "default": True},
    {"key": "wiser/episode_events", "type": "bool", "default": False},
    {"key": "wiser/observations", "type": "names", "default": [],
     "names": list(OPTIONAL_OBSERVATIONS) + ["wrist_image"]},
    {"key": "control_mode", "type": "name", "default": "pd_joint_pos",
     "names": list(CONTROL_MODES) + ["OSC_POSE"]},
    {"key": "wiser/adapter", "type": "name", "default": "wiser", "names": list(ADAPTER_PRESETS)},
    {"key": "wiser/image_size", "type": "int", "min": 0, "max": MAX_ADAPTER_IMAGE_SIZE,
     "default": None},
    {"key": "wiser/gripper", "type": "name", "default": None, "names": list(GRIPPER_CONVENTIONS)},
)

_CLOSE_NORMAL = 1000
_CLOSE_INTERNAL_ERROR = 1011


# ---------------------------------------------------------------------------------------------------
# Codec
# ---------------------------------------------------------------------------------------------------

def _encode(obj):
    """msgpack `default` hook: numpy arrays and scalars to maps with bin keys."""
    if isinstance(obj, (np.ndarray, np.generic)) and obj.dtype.kind in "OVc":
        raise TypeError(f"wiser_policy.packb: numpy dtype {obj.dtype} is not supported; "
                        "use a numeric or bool dtype")
    if isinstance(obj, np.ndarray):
        return {b"__ndarray__": True, b"data": obj.tobytes(order="C"), b"dtype": obj.dtype.str,
                b"shape": list(obj.shape)}
    if isinstance(obj, np.generic):
        return {b"__npgeneric__": True, b"data": obj.item(), b"dtype": obj.dtype.str}
    raise TypeError(f"wiser_policy.packb: cannot serialize {type(obj).__name__}: {obj!r:.80}")


def _decode(obj):
    """msgpack `object_hook`: maps with BIN keys __ndarray__/__npgeneric__ back to numpy.

    Maps whose keys are msgpack str are left alone, as openpi's client does.
    """
    if b"__ndarray__" in obj:
        dtype = np.dtype(obj[b"dtype"])
        shape = tuple(int(n) for n in obj[b"shape"])
        data = obj[b"data"]
        count = int(np.prod(shape, dtype=np.int64))
        if len(data) != count * dtype.itemsize:
            raise ValueError(f"wiser_policy.unpackb: array of shape {shape} and dtype {dtype.str} "
                             f"needs {count * dtype.itemsize} bytes, got {len(data)}")
        if count == 0:
            return np.zeros(shape, dtype)
        # A copy, so that the array is writable and owns its memory (an image is ~0.3 MB: cheap).
        return np.frombuffer(data, dtype=dtype).reshape(shape).copy()
    if b"__npgeneric__" in obj:
        return np.dtype(obj[b"dtype"]).type(obj[b"data"])
    return obj


def packb(obj) -> bytes:
    """Serialize `obj` to one msgpack document.

    numpy arrays become maps {"__ndarray__": True, "data": raw C-order bytes, "dtype": e.g. "<f4",
    "shape": [...]} and numpy scalars {"__npgeneric__": True, "data": value, "dtype": ...}, with those
    keys encoded as msgpack BIN (openpi's convention). Python str is msgpack str, bytes is bin, tuples
    are arrays. np.float64 is a Python float subclass and goes out as a plain float. Raises TypeError
    for anything else msgpack cannot hold, and for object, void and complex numpy dtypes.
    """
    return msgpack.packb(obj, default=_encode, use_bin_type=True)


def unpackb(data: bytes):
    """Deserialize one msgpack document (the inverse of `packb`).

    Arrays come back as writable numpy arrays. Raises ValueError (msgpack's errors derive from it) for
    bytes that are not exactly one msgpack document, e.g. a truncated one or trailing bytes.
    """
    return msgpack.unpackb(data, object_hook=_decode, raw=False)


# ---------------------------------------------------------------------------------------------------
# Policy interface
# ---------------------------------------------------------------------------------------------------

class BasePolicy:
    """A policy served to wiser. Subclass it, or pass any object with the same members.

    `metadata` is sent to wiser on connect. Keys wiser reads (unknown keys are ignored):
      "replan_steps": int             rows of each chunk executed before the next query (default 20)
      "needs_wrist_camera": bool      False omits observation/wrist_image (default True)
      "wiser/observations": [...]     extra observations, any of OPTIONAL_OBSERVATIONS
      "wiser/episode_events": bool    True: `reset` is called at each episode start
      "control_mode": str             the action space of the rows, one of CONTROL_MODES (default
                                      "pd_joint_pos"; docs/policies.md#control-modes)
    """

    def __init__(self, metadata=None):
        self.metadata = dict(metadata or {})

    def infer(self, obs: dict) -> dict:
        """Answer one observation map with {"actions": ndarray (H, 8) float32/float64, ...}.

        Rows are control steps at 20 Hz; columns are 7 absolute arm joint-position targets (rad) and
        the gripper command in [-1, 1] (-1 closed, +1 open), or, with metadata "control_mode", that
        mode's action_size(metadata) numbers. Optional "policy_timing" and
        "server_timing" maps of milliseconds are logged by wiser. Raising sends the traceback to wiser,
        which ends the episode with error `server_error`.
        """
        raise NotImplementedError("BasePolicy.infer: override it in your policy class")

    def reset(self, info: dict) -> None:
        """Called at each episode start when metadata has "wiser/episode_events": True.

        `info` holds "prompt", "wiser/task_id" and "wiser/episode". The default does nothing.
        """


class ProtocolError(Exception):
    """A peer sent something the protocol does not allow (wrong frame type, not a map, ...)."""


class MetadataError(ProtocolError):
    """Metadata wiser would refuse at the handshake (its error `handshake_invalid`)."""


def _json_text(value):
    """A value as wiser prints it in messages: compact JSON, keys sorted, arrays and bins summarised."""
    def plain(v):
        if isinstance(v, np.ndarray):
            return {"ndarray": v.dtype.str, "shape": list(v.shape)}
        if isinstance(v, np.generic):  # as it travels: a map with __npgeneric__
            return {"__npgeneric__": True, "data": v.item(), "dtype": v.dtype.str}
        if isinstance(v, (bytes, bytearray)):
            return {"bin_bytes": len(v)}
        if isinstance(v, dict):
            return {str(k.decode() if isinstance(k, bytes) else k): plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        return v
    return json.dumps(plain(value), separators=(",", ":"), sort_keys=True, ensure_ascii=False)


def _type_name(value):
    """The msgpack type of a decoded value, as wiser names it."""
    if value is None:
        return "nil"
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, (bytes, bytearray)):
        return "bin"
    if isinstance(value, (list, tuple)):
        return "array"
    return "map"


def _rule_problem(rule, value):
    """Why `value` breaks `rule`, in wiser's words, or None."""
    key = rule["key"]
    if rule["type"] == "int":
        if not isinstance(value, int) or isinstance(value, bool) or not (
                rule["min"] <= value <= rule["max"]):
            return (f"{key} must be an integer in [{rule['min']}, {rule['max']}], got "
                    f"{_json_text(value)}")
    elif rule["type"] == "bool":
        if not isinstance(value, bool):
            return f"{key} must be true or false, got {_json_text(value)}"
    elif rule["type"] == "names":
        if not isinstance(value, (list, tuple)):
            return f"{key} must be a list of names, got {_json_text(value)}"
        for name in value:
            if not isinstance(name, str) or name not in rule["names"]:
                return (f"{key}: unknown name {_json_text(name)}; valid: "
                        + ", ".join(rule["names"]))
    elif rule["type"] == "name":
        if not isinstance(value, str) or value not in rule["names"]:
            return f"{key} must be one of {', '.join(rule['names'])}, got {_json_text(value)}"
    return None


def adapter_of(metadata=None) -> dict:
    """The adapter wiser applies for `metadata` (without wiser's --adapter, --image-size and
    --gripper flags, which override it): {"keys", "image_size", "gripper"}."""
    metadata = metadata or {}
    adapter = dict(ADAPTER_PRESETS[metadata.get("wiser/adapter", "wiser")])
    if "wiser/image_size" in metadata:
        adapter["image_size"] = int(metadata["wiser/image_size"])
    if "wiser/gripper" in metadata:
        adapter["gripper"] = metadata["wiser/gripper"]
    return adapter


def gripper_to_wiser(value, convention):
    """A gripper value in `convention` as wiser's (+1 open, -1 closed), as wiser converts it."""
    if convention == "close_positive":
        return -value
    if convention == "closed_fraction":
        return 1.0 - 2.0 * value
    return value


def control_mode_of(metadata) -> str:
    """The control mode a policy with `metadata` acts in (OSC_POSE is osc_pose)."""
    mode = (metadata or {}).get("control_mode", "pd_joint_pos")
    return "osc_pose" if mode == "OSC_POSE" else mode


def action_size(metadata, robot="panda") -> int:
    """The width of the action rows wiser expects from a policy with `metadata` driving `robot`
    (an observation's wiser/robot): the Panda's 8 (the xArm6's 7) in pd_joint_pos and
    pd_joint_delta_pos, 7 in the end-effector modes."""
    width = CONTROL_MODES[control_mode_of(metadata)]
    return ARM_JOINTS[robot] + 1 if width == ACTION_SIZE else width


def metadata_problem(metadata):
    """The first reason wiser would refuse `metadata` at the handshake, or None if it accepts it."""
    if not isinstance(metadata, dict):
        return f"metadata must be a map, got {_type_name(metadata)}"
    for rule in METADATA_RULES:
        if rule["key"] in metadata:
            problem = _rule_problem(rule, metadata[rule["key"]])
            if problem:
                return problem
    return None


def check_metadata(metadata) -> dict:
    """Check `metadata` as wiser's handshake does and return it; raises MetadataError naming the key,
    the value and what is valid."""
    problem = metadata_problem(metadata)
    if problem:
        raise MetadataError(problem)
    return metadata


def _respond(policy, frame) -> bytes:
    """Decode one request frame, dispatch it to the policy, encode the reply. Runs in the worker."""
    if isinstance(frame, str):
        raise ProtocolError(f"expected a binary frame holding one msgpack map, got a text frame: "
                            f"{frame[:200]!r}")
    request = unpackb(frame)
    if not isinstance(request, dict):
        raise ProtocolError(f"expected a msgpack map, got {type(request).__name__}")
    endpoint = request.pop("endpoint", "infer")
    if endpoint == "reset":
        policy.reset(request)
        return packb({})
    if endpoint != "infer":
        raise ProtocolError(f"unknown endpoint {endpoint!r}; valid: infer, reset")
    start = time.monotonic()
    reply = policy.infer(request)
    infer_ms = (time.monotonic() - start) * 1000.0
    if not isinstance(reply, dict):
        raise TypeError(f"{type(policy).__name__}.infer must return a dict, got {type(reply).__name__}")
    reply = dict(reply)
    reply.setdefault("server_timing", {"infer_ms": infer_ms})
    return packb(reply)


def _metadata_frame(policy) -> bytes:
    metadata = getattr(policy, "metadata", {})
    if not isinstance(metadata, dict):
        raise TypeError(f"policy metadata must be a dict, got {type(metadata).__name__}")
    return packb(metadata)


def _describe(value):
    """`value` as an error message names it: its repr (cut short) and its type."""
    text = repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} (type {type(value).__name__})"


def _factory_problem(factory):
    """Why `factory` cannot be called without arguments, or None (also when Python cannot tell)."""
    try:
        inspect.signature(factory).bind()
    except TypeError as error:
        return str(error)
    except ValueError:  # no signature to inspect (some builtins): find out when it is called
        return None
    return None


def _checked(factory):
    """`factory` wrapped so that what it returns must be a policy (something with `infer`)."""
    def make():
        policy = factory()
        if not callable(getattr(policy, "infer", None)):
            raise TypeError(f"wiser_policy: the policy factory {_describe(factory)} returned "
                            f"{_describe(policy)}, which has no infer method; a factory must "
                            "return a policy (e.g. a BasePolicy subclass instance)")
        return policy
    return make


def _instances(policy, entry="serve"):
    """A callable making the policy instance of one connection, from any of the three forms:

    - a class (e.g. a BasePolicy subclass): instantiated without arguments once per connection;
    - a zero-argument factory (e.g. `lambda: MyPolicy(model)`): called once per connection;
    - an instance (anything with an `infer` method): deep-copied once per connection.

    A class is tested first: it has `infer` too (unbound), and taking it for an instance would send
    its class attributes as metadata and call `infer` without `self`. Checks now what can be checked
    (a class or factory must be callable without arguments, an instance must be copyable), so that a
    bad value fails at start, not at the first connection. Raises TypeError naming the value;
    `entry` ("serve" or "dial_in") is the function its hint shows.
    """
    if isinstance(policy, type):
        if not callable(getattr(policy, "infer", None)):
            raise TypeError(f"wiser_policy: the policy class {policy.__qualname__} has no infer "
                            "method; subclass wiser_policy.BasePolicy and implement infer")
        problem = _factory_problem(policy)
        if problem:
            raise TypeError(f"wiser_policy: the policy class {policy.__qualname__} is instantiated "
                            f"once per connection without arguments, but {problem}; pass a "
                            f"factory instead, e.g. {entry}(lambda: {policy.__qualname__}(...))")
        return _checked(policy)
    if callable(getattr(policy, "infer", None)):
        try:
            copy.deepcopy(policy)
        except Exception as error:
            raise TypeError(
                f"wiser_policy: cannot copy {type(policy).__name__} for each connection ({error}); "
                f"pass a factory instead, e.g. {entry}(lambda: {type(policy).__qualname__}(...))"
            ) from error
        return lambda: copy.deepcopy(policy)
    if callable(policy):
        problem = _factory_problem(policy)
        if problem:
            raise TypeError(f"wiser_policy: the policy factory {_describe(policy)} is called once "
                            f"per connection without arguments, but {problem}")
        return _checked(policy)
    raise TypeError(f"wiser_policy: expected a policy class, a zero-argument factory returning a "
                    f"policy, or a policy instance (with an infer method), got {_describe(policy)}")


async def _send_error(ws, text: str) -> None:
    """Report an error the openpi way: a text frame with the traceback, then close 1011."""
    try:
        await ws.send(text)
        await ws.close(code=_CLOSE_INTERNAL_ERROR, reason="policy error; traceback in the text frame")
    except websockets.ConnectionClosed:
        pass


class _Failed:
    """What _in_worker returns when the call raised; `summary` is the exception's last line."""

    def __init__(self, summary):
        self.summary = summary


async def _in_worker(executor, ws, what, fn, *args):
    """`fn(*args)` in the policy's worker thread. If it raises, logs `what` with the traceback, sends
    the traceback to the peer (then close 1011) and returns a _Failed."""
    try:
        return await asyncio.get_running_loop().run_in_executor(executor, fn, *args)
    except Exception as error:
        text = traceback.format_exc()
        log.error("%s:\n%s", what, text)
        await _send_error(ws, text)
        return _Failed("".join(traceback.format_exception_only(type(error), error)).strip())


# ---------------------------------------------------------------------------------------------------
# Transport 1: the policy is the server (`wiser eval --policy ws://HOST:PORT`)
# ---------------------------------------------------------------------------------------------------

class PolicyServer:
    """An openpi-style WebSocket server for one policy.

    Each connection gets its own policy instance (see the module notes: `policy` is a factory or an
    instance copied per connection), its metadata map, then lock-step requests and replies. An
    exception in the policy sends its traceback as a text frame and closes that connection with 1011;
    the server keeps serving. `GET /healthz` answers 200. `run()` blocks until `stop()` (callable from
    any thread) or, when run in the main thread, SIGINT/SIGTERM.
    """

    def __init__(self, policy, host="0.0.0.0", port=8000, *, max_message_bytes=None):
        """`port` 0 picks a free port (read `self.port` once running). `max_message_bytes` limits
        incoming frames (None: no limit, as openpi)."""
        self._make_policy = _instances(policy)
        self.host = host
        self.port = port
        self.max_message_bytes = max_message_bytes
        self._loop = None
        self._stopped = None

    def run(self, ready=None) -> None:
        """Serve until stopped. Prints `wiser_policy: serving on ws://HOST:PORT` on stderr once bound,
        then calls `ready()` if given."""
        asyncio.run(self._main(ready))

    def stop(self) -> None:
        """Ask a running server to shut down (thread-safe; a no-op if it is not running)."""
        loop, stopped = self._loop, self._stopped
        if loop is not None and stopped is not None:
            loop.call_soon_threadsafe(stopped.set)

    async def _main(self, ready):
        self._loop = asyncio.get_running_loop()
        self._stopped = asyncio.Event()
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._loop.add_signal_handler(sig, self._stopped.set)
        self._executor = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="wiser-policy")
        try:
            async with websockets.serve(
                    self._handle, self.host, self.port, compression=None,
                    max_size=self.max_message_bytes, ping_interval=None, close_timeout=5,
                    process_request=self._process_request) as server:
                self.port = server.sockets[0].getsockname()[1]
                print(f"wiser_policy: serving on ws://{self.host}:{self.port}", file=sys.stderr,
                      flush=True)
                if ready is not None:
                    ready()
                await self._stopped.wait()
        finally:
            self._executor.shutdown(wait=False)
            self._loop = None

    @staticmethod
    async def _process_request(path, request_headers):
        if path.split("?", 1)[0] == "/healthz":
            return http.HTTPStatus.OK, [("Content-Type", "text/plain")], b"ok\n"
        return None

    def _connection_policy(self):
        """A new connection's policy instance and its metadata frame (in the worker thread)."""
        policy = self._make_policy()
        return policy, _metadata_frame(policy)

    async def _handle(self, ws):
        peer = ws.remote_address
        log.info("connection from %s", peer)
        try:
            made = await _in_worker(self._executor, ws, f"cannot make the policy for {peer}",
                                    self._connection_policy)
            if isinstance(made, _Failed):
                return
            policy, metadata = made
            await ws.send(metadata)
            while True:
                frame = await ws.recv()
                reply = await _in_worker(self._executor, ws,
                                         f"policy error, closing the connection from {peer}",
                                         _respond, policy, frame)
                if isinstance(reply, _Failed):
                    return
                await ws.send(reply)
        except websockets.ConnectionClosed:
            pass
        finally:
            log.info("connection from %s closed", peer)


def serve(policy, host="0.0.0.0", port=8000, *, max_message_bytes=None) -> None:
    """Serve `policy` (a class or a zero-argument factory, called once per connection, or an
    instance, copied per connection; TypeError for anything else) until SIGINT/SIGTERM; see
    `PolicyServer`. Port 0 picks a free port; the bound port is printed on stderr as
    `wiser_policy: serving on ws://HOST:PORT`."""
    PolicyServer(policy, host, port, max_message_bytes=max_message_bytes).run()


# ---------------------------------------------------------------------------------------------------
# Transport 2: the policy dials in (`wiser serve --port PORT`)
# ---------------------------------------------------------------------------------------------------

class AuthenticationError(ConnectionError):
    """wiser refused the token (HTTP 401): it was missing or not the one `wiser serve` expects."""


async def _connect(url, timeout_s, max_size, token=None):
    """Open a WebSocket, retrying with backoff while nothing listens, for at most `timeout_s`. A
    `token` goes out as `Authorization: Bearer <token>`; a 401 answer raises AuthenticationError at
    once (retrying would not help)."""
    deadline = time.monotonic() + timeout_s
    delay_s = 0.05
    headers = {"Authorization": f"Bearer {token}"} if token else None
    while True:
        try:
            return await websockets.connect(url, compression=None, max_size=max_size,
                                            ping_interval=None, close_timeout=5,
                                            extra_headers=headers,
                                            open_timeout=max(1.0, deadline - time.monotonic()))
        except websockets.InvalidStatusCode as error:
            if error.status_code == http.HTTPStatus.UNAUTHORIZED:
                raise AuthenticationError(
                    f"wiser_policy: {url} refused the connection (HTTP 401): "
                    + ("the token is not the one wiser serve expects" if token else
                       "wiser serve requires a token: pass token=... or set WISER_TOKEN")) from None
            raise
        # InvalidMessage: the peer closed during the HTTP upgrade (e.g. wiser serve shutting down).
        except (OSError, asyncio.TimeoutError, websockets.InvalidMessage) as error:
            if time.monotonic() + delay_s > deadline:
                raise ConnectionError(f"wiser_policy: cannot connect to {url} within {timeout_s:g} s: "
                                      f"{error}") from error
            await asyncio.sleep(delay_s)
            delay_s = min(delay_s * 2, 1.0)


# Close codes after which dialing in again cannot help: wiser refused this policy's metadata
# (1008 policy violation, 1002 protocol error, 1003 unsupported data).
_CLOSE_REFUSED = (1002, 1003, 1008)
# wiser serve's code for a policy whose metadata differs from that of the policy the run evaluates
# (policies/dial_in_server.h, kCloseOtherPolicy). A close frame's reason holds at most 123 bytes,
# so wiser sends a short one and the full message is here.
_CLOSE_OTHER_POLICY = 4008
_OTHER_POLICY_MESSAGE = (
    "this policy's metadata differs from that of the policy the run evaluates (the run folder "
    "pinned the policy it started with; wiser serve's log shows both metadata maps). To evaluate "
    "this policy, start `wiser serve` again with a new --run-dir, or with --allow-policy-change "
    "to take it into this run")
_CLOSE_TRY_AGAIN_LATER = 1013
# Close codes with which wiser ends a connection whose episode it recorded as an error: 1011 (the
# episode ended in error, e.g. non_finite_action), 1001 (no reply in time or the exchange failed:
# step_timeout, disconnected). (A malformed reply, 1003, is taken as a refusal above.)
_CLOSE_EPISODE_ERROR = (1001, 1011)


class EvaluationError(ConnectionError):
    """wiser ended the evaluation (close 1000), but episodes this policy served ended in error.
    `errors` lists what went wrong, in order ("the policy raised ...", "wiser closed with code
    1011 (...)"); the run folder holds wiser's reason for each episode."""

    def __init__(self, url, errors, ended=None):
        """`ended`: how the evaluation ended as seen from here, when not by wiser's close 1000."""
        count = len(errors)
        ended = ended or f"{url} ended the evaluation, but"
        super().__init__(
            f"wiser_policy.dial_in: {ended} {count} "
            f"episode{'' if count == 1 else 's'} this policy served ended in error; first: "
            f"{errors[0]}" + (f"; last: {errors[-1]}" if count > 1 else "")
            + " (RUN/episodes.jsonl has wiser's reason for each)")
        self.errors = list(errors)


def dial_in(policy, url="ws://127.0.0.1:8000", *, token=None, connect_timeout=60.0, max_reconnects=10,
            max_message_bytes=None) -> None:
    """Serve `policy` to a `wiser serve` at `url` (the policy is the WebSocket client). As with
    `serve`, each connection gets its own instance (a class's or a factory's, or a copy of an
    instance; TypeError for anything else).

    `token`: sent as `Authorization: Bearer <token>`; None (the default) takes the environment
    variable WISER_TOKEN, if set. Connects (retrying for up to `connect_timeout` s while nothing
    listens), sends the metadata map, then answers observations in lock-step. Returns when wiser
    closes with code 1000 (the evaluation is over). If wiser has every policy connection of its run
    taken (close 1013, `wiser serve --jobs N`), waits and dials in again; if the connection drops
    otherwise, or the policy raises (its traceback is sent as a text frame, then close 1011), dials
    in again; at most `max_reconnects` times in all, then raises ConnectionError naming the last
    reason. Raises AuthenticationError (a ConnectionError) if wiser refuses the token,
    ConnectionError at once if it refuses the metadata (close 1008 or 1002, with wiser's reason;
    4008 when the run evaluates another policy, with the ways out),
    ConnectionError if a (re)connect does not succeed in time, and EvaluationError (a
    ConnectionError) when wiser ends the evaluation after episodes this policy served ended in
    error (the policy raised, or wiser closed with 1011 or 1001). So a script that lets the
    exception out, or maps ConnectionError to exit code 1, exits non-zero whenever the evaluation
    did not run cleanly.
    """
    if token is None:
        token = os.environ.get("WISER_TOKEN") or None
    asyncio.run(_dial_in(policy, url, token, connect_timeout, max_reconnects, max_message_bytes))


def _check_from_wiser_serve(url, frame):
    """Raises ConnectionError unless `frame` (the first one after the metadata) is what wiser serve
    sends first: an observation or a reset event, both of which carry wiser/task_id. A policy server
    (openpi style) sends its own metadata map instead, and two policies would answer each other."""
    try:
        message = unpackb(frame) if isinstance(frame, bytes) else None
    except Exception:  # noqa: BLE001 - whatever it is, it is not wiser's
        message = None
    if isinstance(message, dict) and "wiser/task_id" in message:
        return
    raise ConnectionError(
        f"wiser_policy.dial_in: {url} is not a wiser serve: its first message is not an observation "
        "(a policy server sends its metadata map first). dial_in connects to `wiser serve --port "
        "PORT`; to evaluate a policy server, run `wiser eval --policy ws://HOST:PORT` against it")


async def _dial_in(policy, url, token, connect_timeout, max_reconnects, max_size):
    make_policy = _instances(policy, "dial_in")
    executor = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="wiser-policy")
    loop = asyncio.get_running_loop()
    reconnects = 0
    errors = []  # what went wrong with the episodes served, in order (see EvaluationError)
    try:
        while True:
            policy = await loop.run_in_executor(executor, make_policy)
            metadata = _metadata_frame(policy)
            try:
                ws = await _connect(url, connect_timeout, max_size, token)
            except ConnectionError as error:
                if not errors or isinstance(error, AuthenticationError):
                    raise
                # wiser has most likely ended the run (it stops early after repeated errors).
                raise EvaluationError(url, errors, f"{error}, after") from error
            log.info("connected to %s", url)
            wait_s = 0.0
            try:
                await ws.send(metadata)
                first = True
                while True:
                    frame = await ws.recv()
                    if first:
                        _check_from_wiser_serve(url, frame)
                        first = False
                    reply = await _in_worker(executor, ws,
                                             f"policy error, closing the connection to {url}",
                                             _respond, policy, frame)
                    if isinstance(reply, _Failed):
                        why = f"the policy raised {reply.summary}"
                        errors.append(why)
                        break
                    await ws.send(reply)
            except websockets.ConnectionClosed as closed:
                code = closed.rcvd.code if closed.rcvd is not None else 1006
                reason = closed.rcvd.reason if closed.rcvd is not None else ""
                if code == _CLOSE_NORMAL:
                    if errors:
                        raise EvaluationError(url, errors) from None
                    log.info("%s closed the connection (1000): evaluation over", url)
                    return
                if code == _CLOSE_OTHER_POLICY:
                    raise ConnectionError(f"wiser_policy.dial_in: {url} refused this policy (close "
                                          f"{code}): {_OTHER_POLICY_MESSAGE}") from None
                if code in _CLOSE_REFUSED:
                    raise ConnectionError(f"wiser_policy.dial_in: {url} refused this policy (close "
                                          f"{code}): {reason}") from None
                why = f"connection closed with code {code}" + (f" ({reason})" if reason else "")
                if code in _CLOSE_EPISODE_ERROR:
                    errors.append(f"wiser closed with code {code}" +
                                  (f" ({reason})" if reason else ""))
                if code == _CLOSE_TRY_AGAIN_LATER:
                    wait_s = min(30.0, 2.0 ** reconnects)
            finally:
                await ws.close()
            reconnects += 1
            if reconnects > max_reconnects:
                raise ConnectionError(f"wiser_policy.dial_in: {why}; gave up after {max_reconnects} "
                                      "reconnects")
            log.warning("%s; dialing in again%s (%d of at most %d)", why,
                        f" in {wait_s:g} s" if wait_s else "", reconnects, max_reconnects)
            await asyncio.sleep(wait_s)
    finally:
        executor.shutdown(wait=False)


# ---------------------------------------------------------------------------------------------------
# Environment side: what wiser does, for tests and for checking a policy server
# ---------------------------------------------------------------------------------------------------

class ServerError(Exception):
    """The server sent a text frame (an error report). `text` holds it; `close_code` is the close code
    that followed (1011 from openpi-style servers), or None if the connection stayed open."""

    def __init__(self, text, close_code=None):
        super().__init__(f"server error (close code {close_code}): {text}")
        self.text = text
        self.close_code = close_code


class PolicyClient:
    """A synchronous client for an openpi-style policy server (the role `wiser eval` plays).

    >>> client = PolicyClient("ws://127.0.0.1:8000")
    >>> client.metadata                        # the server's metadata map
    >>> reply = client.infer(example_observation(client.metadata))

    Not thread-safe: one caller at a time. Use as a context manager or call `close()`.
    """

    def __init__(self, url="ws://127.0.0.1:8000", *, connect_timeout=10.0, timeout=None,
                 max_message_bytes=None):
        """Connects (retrying for up to `connect_timeout` s) and reads the metadata map. `timeout`
        bounds each reply in seconds (None: wait forever). Raises ConnectionError, ServerError,
        ProtocolError."""
        self.url = url
        self.timeout = timeout
        self._loop = asyncio.new_event_loop()
        self._ws = None
        try:
            self._ws = self._run(_connect(url, connect_timeout, max_message_bytes))
            metadata = self._receive()
        except BaseException:
            self.close()
            raise
        if not isinstance(metadata, dict):
            self.close()
            raise ProtocolError(f"metadata must be a msgpack map, got {type(metadata).__name__}")
        self.metadata = metadata

    def infer(self, obs: dict) -> dict:
        """Send one observation map and return the reply map. Adds "endpoint": "infer" when the server
        declared "wiser/episode_events", as wiser does."""
        if self.metadata.get("wiser/episode_events"):
            obs = {**obs, "endpoint": "infer"}
        return self._request(obs)

    def reset(self, info: dict) -> dict:
        """Send an episode-start event {"endpoint": "reset", **info} and return the reply. Only
        servers whose metadata has "wiser/episode_events": True expect it."""
        return self._request({**info, "endpoint": "reset"})

    @property
    def close_code(self):
        """The connection's close code once closed, else None."""
        ws = getattr(self, "_ws", None)
        return None if ws is None else ws.close_code

    def close(self) -> None:
        """Close the connection (normal close, 1000) unless the server already did. Idempotent."""
        if self._loop.is_closed():
            return
        if getattr(self, "_ws", None) is not None:
            self._run(self._ws.close())
        self._loop.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _run(self, coroutine):
        return self._loop.run_until_complete(coroutine)

    def _request(self, message: dict) -> dict:
        self._run(self._ws.send(packb(message)))
        reply = self._receive()
        if not isinstance(reply, dict):
            raise ProtocolError(f"reply must be a msgpack map, got {type(reply).__name__}")
        return reply

    def _receive(self):
        frame = self._run(asyncio.wait_for(self._ws.recv(), self.timeout))
        if isinstance(frame, str):
            # An error report; the server closes next. Wait briefly for that to learn the code.
            try:
                self._run(asyncio.wait_for(self._ws.wait_closed(), 5))
            except asyncio.TimeoutError:
                pass
            raise ServerError(frame, self._ws.close_code)
        return unpackb(frame)


def example_observation(metadata=None, *, step=0, prompt="Pick up the cube with the cat and put it "
                        "on the picture of a dog.", rng=None) -> dict:
    """A synthetic observation with every key, shape and dtype wiser would send for `metadata`
    (in its adapter's keys and image size, `adapter_of(metadata)`).

    Images are random (from `rng`, a numpy Generator; default seed 0); the state is that of the reset
    configuration (arm retracted, fingers open): its joints, or for the libero keys its TCP pose and
    fingers (as wiser sends at step 0). Handy for trying a policy offline:
    `policy.infer(example_observation(policy.metadata))`.
    """
    metadata = metadata or {}
    adapter = adapter_of(metadata)
    rng = rng if rng is not None else np.random.default_rng(0)
    size = adapter["image_size"]
    main_shape = (size, size, 3) if size else MAIN_IMAGE_SHAPE
    wrist_shape = (size, size, 3) if size else WRIST_IMAGE_SHAPE
    image = rng.integers(0, 256, main_shape, dtype=np.uint8)
    keys = {"wiser": ("observation/image", "observation/wrist_image"),
            "libero": ("observation/image", "observation/wrist_image"),
            "droid": ("observation/exterior_image_1_left", "observation/wrist_image_left")}
    main_key, wrist_key = keys[adapter["keys"]]
    obs = {main_key: image}
    if adapter["keys"] == "droid":
        obs["observation/joint_position"] = np.array(RESET_STATE[:7], dtype=np.float32)
        obs["observation/gripper_position"] = np.zeros(1, dtype=np.float32)  # open
    elif adapter["keys"] == "libero":
        # TCP position in the robot base frame, axis-angle orientation, the two finger positions.
        obs["observation/state"] = np.array([0.615, 0.0, 0.17, np.pi, 0.0, 0.0, 0.04, -0.04],
                                            dtype=np.float32)
    else:
        obs["observation/state"] = np.array(RESET_STATE, dtype=np.float32)
    obs.update({"prompt": prompt, "wiser/task_id": "test/animal/4", "wiser/episode": 0,
                "wiser/step": int(step)})
    if metadata.get("needs_wrist_camera", True):
        obs[wrist_key] = rng.integers(0, 256, wrist_shape, dtype=np.uint8)
    wanted = metadata.get("wiser/observations", [])
    h, w = MAIN_IMAGE_SHAPE[:2]
    if "first_image" in wanted:
        obs["observation/first_image"] = image.copy()
    if "depth" in wanted:
        obs["observation/depth"] = np.full((h, w), 1.2, dtype=np.float32)
    if "segmentation" in wanted:
        obs["observation/segmentation"] = np.zeros((h, w), dtype=np.uint16)
    if "point_cloud" in wanted:
        obs["observation/point_cloud"] = rng.uniform(-0.3, 0.3, (500, 3)).astype(np.float32)
        obs["observation/point_cloud_rgb"] = rng.integers(0, 256, (500, 3), dtype=np.uint8)
    if "tcp_pose" in wanted:
        obs["observation/tcp_pose"] = np.array([0.3, 0.0, 0.3, 0.0, 1.0, 0.0, 0.0], np.float32)
    return obs


class ReplyError(ValueError):
    """A reply wiser would reject; `reason` is wiser's error code (e.g. "bad_shape")."""

    def __init__(self, reason, detail):
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail


def check_reply(reply, width=ACTION_SIZE) -> np.ndarray:
    """Check a reply as wiser does and return its actions. Raises ReplyError with wiser's reason code:
    missing_actions, bad_dtype, bad_shape, empty_chunk or non_finite_action (this checks every row;
    wiser needs at least the rows it executes to be finite). `width`: the width of a row in the
    policy's control mode (`action_size(metadata)`; 8 in pd_joint_pos)."""
    if not isinstance(reply, dict) or "actions" not in reply:
        raise ReplyError("missing_actions", "the reply map has no 'actions'")
    actions = reply["actions"]
    if not isinstance(actions, np.ndarray) or actions.dtype not in (np.float32, np.float64):
        got = actions.dtype.str if isinstance(actions, np.ndarray) else type(actions).__name__
        raise ReplyError("bad_dtype", f"actions must be a float32 or float64 array, got {got}")
    if actions.ndim != 2 or actions.shape[1] != width:
        raise ReplyError("bad_shape", f"expected (H, {width}), got {tuple(actions.shape)}")
    if actions.shape[0] == 0:
        raise ReplyError("empty_chunk", "the action chunk has no rows (H = 0)")
    if not np.isfinite(actions).all():
        row = int(np.argwhere(~np.isfinite(actions))[0][0])
        raise ReplyError("non_finite_action", f"row {row} holds NaN or Inf")
    return actions


def action_ranges(control_mode="pd_joint_pos"):
    """The valid range of each action entry in `control_mode` (wiser's tasks::ActionBounds; a test
    compares the two): ACTION_RANGES in pd_joint_pos, [-1, 1] for the normalised modes, metres and
    radians for pd_ee_pose."""
    mode = "osc_pose" if control_mode == "OSC_POSE" else control_mode
    if mode == "pd_joint_pos":
        return ACTION_RANGES
    if mode == "pd_ee_pose":
        return ((-1.0, 1.0),) * 3 + ((-np.pi, np.pi),) * 3 + ((-1.0, 1.0),)
    return ((-1.0, 1.0),) * CONTROL_MODES[mode]


def _entry_name(mode, column):
    if column == CONTROL_MODES[mode] - 1:
        return "gripper (in wiser's sign)"
    if mode in ("pd_joint_pos", "pd_joint_delta_pos"):
        return f"joint {column + 1}"
    names = ("x", "y", "z", "euler_x", "euler_y", "euler_z") if mode == "pd_ee_pose" else (
        "dx", "dy", "dz", "rot_x", "rot_y", "rot_z")
    return names[column]


def out_of_range(actions, metadata=None) -> list:
    """What wiser would clamp in `actions` (a chunk in the policy's control mode and its own gripper
    convention, `control_mode_of(metadata)`, `adapter_of(metadata)`): one line per action entry
    outside its valid range, naming the entry, how many rows and the range. Empty if every entry is
    in range."""
    mode = control_mode_of(metadata)
    actions = np.asarray(actions, dtype=np.float64).copy()
    actions[:, -1] = gripper_to_wiser(actions[:, -1], adapter_of(metadata)["gripper"])
    lines = []
    for column, (low, high) in enumerate(action_ranges(mode)):
        values = actions[:, column]
        rows = int(np.count_nonzero((values < low) | (values > high)))
        if rows:
            name = _entry_name(mode, column)
            lines.append(f"{name}: {rows} of {len(values)} rows outside [{low:g}, {high:g}] "
                         f"(up to {values[np.argmax(np.abs(values - (low + high) / 2))]:.4g}); "
                         "wiser clamps them and counts them in the run's summary")
    return lines


def _check_main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="wiser_policy.py",
        description="Check an openpi-style policy server the way wiser talks to it: validate its "
                    "metadata with wiser's rules, send one synthetic observation (and a reset event if "
                    "it asks for them), check the reply.")
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="check a policy server")
    check.add_argument("url", help="e.g. ws://127.0.0.1:8000")
    check.add_argument("--timeout", type=float, default=60.0,
                       help="seconds to wait for each reply (default 60)")
    check.add_argument("--connect-timeout", type=float, default=10.0,
                       help="seconds to keep retrying the connection (default 10)")
    check.add_argument("--adapter", choices=list(ADAPTER_PRESETS),
                       help="as wiser eval's --adapter: the keys, image size and gripper sign to "
                            "check with, over the metadata's wiser/adapter")
    check.add_argument("--image-size", type=int, help="as wiser eval's --image-size")
    check.add_argument("--gripper", choices=GRIPPER_CONVENTIONS, help="as wiser eval's --gripper")
    check.add_argument("--control-mode", choices=list(CONTROL_MODES) + ["OSC_POSE"],
                       help="as wiser eval's --control-mode: the mode of a policy whose metadata "
                            "names none")
    args = parser.parse_args(argv)
    if args.image_size is not None and not 0 <= args.image_size <= MAX_ADAPTER_IMAGE_SIZE:
        parser.error(f"--image-size: {args.image_size} is invalid; valid: an integer in "
                     f"[0, {MAX_ADAPTER_IMAGE_SIZE}]")
    flags = {key: value for key, value in (("wiser/adapter", args.adapter),
                                           ("wiser/image_size", args.image_size),
                                           ("wiser/gripper", args.gripper)) if value is not None}

    def failed(what, detail):
        print(f"FAILED: {what}: {detail}", file=sys.stderr)
        return 1

    if not args.url.startswith("ws://"):
        return failed("url", f"{args.url!r} is not a WebSocket URL wiser can dial; give "
                             "ws://HOST:PORT (wiser speaks plain ws://, not http:// or wss://)")
    step = "connect"
    try:
        with PolicyClient(args.url, connect_timeout=args.connect_timeout,
                          timeout=args.timeout) as client:
            print(f"metadata: {client.metadata!r}")
            step = "metadata"
            check_metadata(client.metadata)
            if client.metadata.get("wiser/episode_events"):
                step = "reset"
                client.reset({"prompt": "check", "wiser/task_id": "test/animal/4", "wiser/episode": 0})
                print("reset: ok")
            step = "infer"
            # The flags win over the metadata field by field, as wiser's do.
            adapted = {**client.metadata, **flags}
            if args.control_mode:
                declared = client.metadata.get("control_mode")
                if declared is not None and control_mode_of(client.metadata) != control_mode_of(
                        {"control_mode": args.control_mode}):
                    raise MetadataError(f"the policy declares control_mode {declared!r}, "
                                        f"--control-mode says {args.control_mode!r}")
                adapted["control_mode"] = args.control_mode
            if flags:
                print(f"adapter: {adapter_of(adapted)}")
            reply = client.infer(example_observation(adapted))
            step = "reply"
            actions = check_reply(reply, action_size(adapted))
    except asyncio.TimeoutError:
        return failed(step, f"no reply within {args.timeout:g} s (--timeout); wiser would record "
                            "step_timeout")
    except MetadataError as error:
        return failed("metadata", f"{error}; wiser would refuse the handshake (handshake_invalid)")
    except ReplyError as error:
        return failed("reply", str(error))
    except ServerError as error:
        return failed(step, f"the server sent an error report (close code {error.close_code}):\n"
                            f"{error.text}")
    except websockets.ConnectionClosed as error:
        return failed(step, f"the server closed the connection (code {error.code})")
    except (ConnectionError, ProtocolError, ValueError, OSError) as error:
        return failed(step, f"{type(error).__name__}: {error}")
    print(f"actions: shape {actions.shape}, dtype {actions.dtype}; first row {actions[0].tolist()}")
    for line in out_of_range(actions, adapted):
        print(f"WARNING: {line}", file=sys.stderr)
    for key in ("policy_timing", "server_timing"):
        if key in reply:
            print(f"{key}: {reply[key]!r}")
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(_check_main())
