#!/usr/bin/python3
"""wiser_policy's transports in one process, without wiser: `serve()` against `PolicyClient`, and
`dial_in()` against a small fake of `wiser serve` built on websockets.

usage: python_roundtrip_test.py [WISER_BINARY WORK_DIR]   (both ignored)
"""
import asyncio
import os
import re
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import numpy as np  # noqa: E402
import websockets  # noqa: E402

import wiser_policy  # noqa: E402
from test_support import Checks  # noqa: E402
from wiser_policy import packb, unpackb  # noqa: E402

JOIN_S = 30  # bound on every wait: a hang fails the test instead of blocking CI

check = Checks()


class RecordingPolicy(wiser_policy.BasePolicy):
    """Holds the arm where it is; records what it was asked; raises on the prompt "boom"."""

    def __init__(self, metadata):
        super().__init__(metadata)
        self.observations = []
        self.resets = []

    def infer(self, obs):
        self.observations.append(obs)
        if obs["prompt"] == "boom":
            raise RuntimeError("boom: the model failed")
        chunk = np.tile(np.append(obs["observation/state"][:7], 1.0), (5, 1)).astype(np.float32)
        return {"actions": chunk, "policy_timing": {"model_ms": 1.5}}

    def reset(self, info):
        self.resets.append(info)


class Made:
    """A factory of RecordingPolicy that keeps every instance it made (one per connection)."""

    def __init__(self, metadata):
        self.metadata = metadata
        self.instances = []

    def __call__(self):
        policy = RecordingPolicy(self.metadata)
        self.instances.append(policy)
        return policy

    @property
    def last(self):
        return self.instances[-1]


class FormPolicy(wiser_policy.BasePolicy):
    """A policy whose constructor takes no arguments, as the documented `serve(MyPolicy)` needs.
    Each reply says how many queries this instance has answered, so a test sees whether a
    connection met a fresh instance."""

    METADATA = {"replan_steps": 5, "name": "form"}

    def __init__(self):
        super().__init__(self.METADATA)
        self.queries = 0

    def infer(self, obs):
        self.queries += 1
        chunk = np.tile(np.append(obs["observation/state"][:7], 1.0), (5, 1)).astype(np.float32)
        return {"actions": chunk, "queries": self.queries}


def make_form_policy():
    return FormPolicy()


# The three documented forms of the `policy` argument of serve and dial_in, each made fresh.
FORMS = {"class": lambda: FormPolicy, "function": lambda: make_form_policy,
         "instance": lambda: FormPolicy()}
# Values that are none of the forms, and what the TypeError must say.
NOT_POLICIES = {
    "a number": (lambda: 42, "got 42 (type int)"),
    "a class without infer": (lambda: dict, "the policy class dict has no infer method"),
    "a class that needs arguments": (lambda: RecordingPolicy,
                                     "missing a required argument: 'metadata'"),
    "a factory that needs arguments": (lambda: lambda model: FormPolicy(),
                                       "missing a required argument: 'model'"),
}
SERVE_FORM = ("import sys; sys.path[:0] = [{here!r}]; import python_roundtrip_test as t; "
              "t.wiser_policy.serve(t.FORMS[{form!r}](), '127.0.0.1', 0)")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(policy):
    """A PolicyServer on a free port, running in a thread: (server, thread)."""
    server = wiser_policy.PolicyServer(policy, "127.0.0.1", 0)
    ready = threading.Event()
    thread = threading.Thread(target=server.run, args=(ready.set,), daemon=True)
    thread.start()
    if not check(ready.wait(JOIN_S), "the server starts"):
        check.finish()
    return server, thread


def stop_server(server, thread):
    server.stop()
    thread.join(JOIN_S)
    check(not thread.is_alive(), "the server stops")


# serve() as wiser eval sees it.

def serve_as_wiser_eval_sees_it():
    made = Made({"replan_steps": 5, "wiser/episode_events": True, "name": "rec"})
    server, thread = start_server(made)
    url = f"ws://127.0.0.1:{server.port}"

    def client():
        return wiser_policy.PolicyClient(url, timeout=JOIN_S)

    try:
        check(server.port > 0, "serve: port 0 binds a real port", str(server.port))

        with client() as c:
            check(c.metadata == {"replan_steps": 5, "wiser/episode_events": True, "name": "rec"},
                  "serve: the client reads the metadata", repr(c.metadata))
            info = {"prompt": "Pick up the cat.", "wiser/task_id": "test/animal/4", "wiser/episode": 0}
            check(c.reset(info) == {}, "serve: reset replies {}")
            check(made.last.resets[-1] == info, "serve: reset reaches the policy without endpoint",
                  repr(made.last.resets[-1]))
            obs = wiser_policy.example_observation(c.metadata, step=20)
            obs["observation/state"][:7] = np.arange(7) * 0.1
            reply = c.infer(obs)
            seen = made.last.observations[-1]
            check("endpoint" not in seen and seen["wiser/step"] == 20,
                  "serve: the policy sees the observation without endpoint", repr(sorted(seen)))
            check(np.array_equal(seen["observation/image"], obs["observation/image"])
                  and seen["observation/image"].dtype == np.uint8
                  and seen["observation/wrist_image"].shape == (128, 128, 3),
                  "serve: the images arrive whole (uint8, wrist 128 x 128)")
            actions = wiser_policy.check_reply(reply)
            check((actions.shape, actions.dtype) == ((5, 8), np.float32)
                  and np.array_equal(actions[:, :7], np.tile(obs["observation/state"][:7], (5, 1)))
                  and np.array_equal(actions[:, 7], np.ones(5, np.float32)),
                  "serve: the reply's actions are the policy's chunk", repr(actions))
            check(reply["policy_timing"] == {"model_ms": 1.5} and "infer_ms" in reply["server_timing"],
                  "serve: the reply carries policy and server timing", repr(reply))
            # Lock-step keeps going on the same connection.
            check(c.infer(obs)["actions"].shape == (5, 8), "serve: a second query on the connection")

        c = client()
        try:
            obs = wiser_policy.example_observation(c.metadata)
            obs["prompt"] = "boom"
            error = check.raises(wiser_policy.ServerError, lambda: c.infer(obs),
                                 "serve: a policy exception reaches the client as ServerError")
            if error is not None:
                check("Traceback" in error.text and "RuntimeError: boom: the model failed" in error.text
                      and error.close_code == 1011,
                      "serve: ... a text frame with the traceback, then close 1011",
                      f"{error.close_code}: {error.text[-300:]}")
        finally:
            c.close()
        # The server itself keeps serving new connections.
        with client() as again:
            check(again.infer(wiser_policy.example_observation())["actions"].shape == (5, 8),
                  "serve: the server keeps serving new connections")

        before = len(made.instances)
        with client() as a, client() as b:
            a.reset({"prompt": "a", "wiser/task_id": "test/animal/0", "wiser/episode": 0})
            b.reset({"prompt": "b", "wiser/task_id": "test/animal/1", "wiser/episode": 0})
            a.infer(wiser_policy.example_observation(a.metadata, prompt="a"))
            b.infer(wiser_policy.example_observation(b.metadata, prompt="b"))
        instances = made.instances[before:]
        check(len(instances) == 2
              and [[r["prompt"] for r in p.resets] for p in instances] == [["a"], ["b"]]
              and [[o["prompt"] for o in p.observations] for p in instances] == [["a"], ["b"]],
              "serve: every connection gets its own instance", str(len(instances)))

        async def talk():
            async with websockets.connect(url, compression=None) as ws:
                unpackb(await ws.recv())
                await ws.send("hello")
                text = await asyncio.wait_for(ws.recv(), JOIN_S)
                await asyncio.wait_for(ws.wait_closed(), JOIN_S)
                return text, ws.close_code
        text, code = asyncio.run(talk())
        check("text frame" in text and code == 1011,
              "serve: a text frame from the client is an error (close 1011)", f"{code}: {text}")

        with client() as c:
            error = check.raises(wiser_policy.ServerError, lambda: c._request({"endpoint": "dance"}),
                                 "serve: an unknown endpoint is a ServerError")
            if error is not None:
                check("unknown endpoint 'dance'" in error.text, "serve: ... naming the endpoint",
                      error.text)

        with urllib.request.urlopen(f"http://127.0.0.1:{server.port}/healthz", timeout=JOIN_S) as r:
            check(r.status == 200, "serve: GET /healthz is 200", str(r.status))
        check.raises(urllib.error.HTTPError,  # any other plain GET is not a WebSocket
                     lambda: urllib.request.urlopen(f"http://127.0.0.1:{server.port}/", timeout=JOIN_S),
                     "serve: any other plain GET is an HTTP error")
    finally:
        stop_server(server, thread)


# serve() given an instance: a deep copy per connection; one that cannot be copied fails early.

def serve_copies_an_instance_for_each_connection():
    template = RecordingPolicy({"replan_steps": 5})
    server, thread = start_server(template)
    try:
        url = f"ws://127.0.0.1:{server.port}"
        for _ in range(2):
            with wiser_policy.PolicyClient(url, timeout=JOIN_S) as client:
                check(client.metadata == {"replan_steps": 5}, "instance: the copy serves its metadata")
                client.infer(wiser_policy.example_observation(client.metadata))
        check(template.observations == [], "instance: the copies saw the queries, not the original")
    finally:
        server.stop()
        thread.join(JOIN_S)


def serve_refuses_an_instance_that_cannot_be_copied():
    policy = RecordingPolicy({})
    policy.lock = threading.Lock()
    check.raises(TypeError, lambda: wiser_policy.PolicyServer(policy, "127.0.0.1", 0),
                 "instance: one that cannot be copied is refused at start", "pass a factory instead")


# wiser_policy.serve (in a process of its own, as a user runs it) with each form of policy.

def serve_process(form):
    """(url or None, process) of serve() run with FORMS[form] in a process of its own."""
    code = SERVE_FORM.format(here=os.path.dirname(os.path.abspath(__file__)), form=form)
    proc = subprocess.Popen([sys.executable, "-B", "-c", code], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:  # ends when the process exits
        match = re.search(r"serving on ws://127\.0\.0\.1:(\d+)", line)
        if match:
            return f"ws://127.0.0.1:{match.group(1)}", proc
    return None, proc


def serve_every_form():
    for form in FORMS:
        url, proc = serve_process(form)
        try:
            if not check(url is not None, f"serve({form}) starts", f"exit {proc.poll()}"):
                continue
            for connection in range(2):
                with wiser_policy.PolicyClient(url, timeout=JOIN_S) as client:
                    queries = [client.infer(wiser_policy.example_observation())["queries"]
                               for _ in range(2)]
                    check(client.metadata == FormPolicy.METADATA and queries == [1, 2],
                          f"serve({form}), connection {connection}: its metadata and a fresh instance",
                          f"{client.metadata} {queries}")
        finally:
            proc.terminate()
            proc.wait(JOIN_S)
            proc.stderr.close()


def serve_refuses_what_is_no_policy():
    for what, (value, needle) in NOT_POLICIES.items():
        # In a thread, so that a serve that takes the value runs on there and fails the check
        # instead of blocking the test.
        result = {}

        def target():
            try:
                wiser_policy.serve(value(), "127.0.0.1", 0)
            except Exception as error:
                result["error"] = error
        thread = threading.Thread(target=target, daemon=True)
        thread.start()
        thread.join(5)
        check(not thread.is_alive() and isinstance(result.get("error"), TypeError)
              and needle in str(result["error"]),
              f"serve refuses {what} with a TypeError naming it",
              "still serving" if thread.is_alive() else repr(result.get("error")))


def serve_fails_a_connection_whose_factory_returns_no_policy():
    server, thread = start_server(lambda: "not a policy")
    try:
        error = check.raises(
            wiser_policy.ServerError,
            lambda: wiser_policy.PolicyClient(f"ws://127.0.0.1:{server.port}", timeout=JOIN_S),
            "serve: a factory that returns no policy fails the connection")
        if error is not None:
            check("returned 'not a policy' (type str), which has no infer method" in error.text,
                  "serve: ... naming what it returned", error.text)
    finally:
        server.stop()
        thread.join(JOIN_S)


class FakeWiserServe:
    """A stand-in for `wiser serve`: a WebSocket server whose i-th connection runs `script(ws, i)`."""

    def __init__(self, port, script, start_delay_s=0.0):
        self.port, self.script, self.start_delay_s = port, script, start_delay_s
        self.connections = 0
        self.errors = []
        self._ready = threading.Event()
        self._thread = threading.Thread(target=lambda: asyncio.run(self._main()), daemon=True)
        self._thread.start()

    async def _main(self):
        await asyncio.sleep(self.start_delay_s)
        self._stop = asyncio.Event()
        self._loop = asyncio.get_running_loop()
        async with websockets.serve(self._handle, "127.0.0.1", self.port, compression=None,
                                    max_size=None) as server:
            self._listener = server.server  # the asyncio server: its listening sockets
            self._ready.set()
            await self._stop.wait()

    async def _handle(self, ws):
        index = self.connections
        self.connections += 1
        try:
            await asyncio.wait_for(self.script(ws, index), JOIN_S)
        except Exception as error:  # reported by the test, never swallowed
            self.errors.append(f"connection {index}: {error!r}")

    def stop_listening(self):
        """From a script: close the listening sockets at once; running connections go on, and a
        client that dials again finds nothing there, however fast it is."""
        self._listener.close()

    def stop_soon(self):
        """From a script: stop listening, and stop the server once the running connections are
        done."""
        self.stop_listening()
        self._stop.set()

    def stop(self):
        assert self._ready.wait(JOIN_S)
        try:
            self._loop.call_soon_threadsafe(self._stop.set)
        except RuntimeError:  # the loop is closed: stopped already (stop_soon)
            pass
        self._thread.join(JOIN_S)


def run_dial_in(policy, url, **kwargs):
    """dial_in in a thread; returns (finished, exception or None)."""
    result = {}

    def target():
        try:
            wiser_policy.dial_in(policy, url, **kwargs)
        except Exception as error:
            result["error"] = error
    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    return thread, result


def observation(step, prompt="Pick up the cat."):
    obs = wiser_policy.example_observation({"needs_wrist_camera": False}, step=step, prompt=prompt)
    obs["endpoint"] = "infer"
    return obs


# dial_in() as wiser serve sees it.

class DialIn:
    """One dial_in case: a recording policy factory, a free port and a fake `wiser serve`."""

    def __init__(self):
        self.policy = Made({"needs_wrist_camera": False, "wiser/episode_events": True})
        self.port = free_port()
        self.url = f"ws://127.0.0.1:{self.port}"

    def run(self, what, script, start_delay_s=0.0, **kwargs):
        """dial_in (kwargs: its options; connect_timeout JOIN_S unless given) against a fake wiser
        serve that runs `script` (reachable from it as self.fake); returns dial_in's result."""
        self.fake = FakeWiserServe(self.port, script, start_delay_s)
        kwargs.setdefault("connect_timeout", JOIN_S)
        thread, result = run_dial_in(self.policy, self.url, **kwargs)
        thread.join(JOIN_S)
        self.fake.stop()
        check(not thread.is_alive(), f"{what}: dial_in returns")
        check(self.fake.errors == [], f"{what}: the fake wiser serve saw no error",
              str(self.fake.errors))
        return result


def dial_in_retries_until_wiser_listens_then_returns_on_close_1000():
    case, seen = DialIn(), {}

    async def script(ws, index):
        seen["metadata"] = unpackb(await ws.recv())  # the policy speaks first
        await ws.send(packb({"endpoint": "reset", "prompt": "Pick up the cat.",
                             "wiser/task_id": "test/animal/4", "wiser/episode": 0}))
        seen["reset_reply"] = unpackb(await ws.recv())
        for step in (0, 20):
            await ws.send(packb(observation(step)))
            seen[step] = unpackb(await ws.recv())
        await ws.close(1000)

    what = "dial_in retries until wiser listens"
    result = case.run(what, script, start_delay_s=0.7)  # nothing listens at first
    check("error" not in result and case.fake.connections == 1, f"{what}: one connection, no error",
          f"{case.fake.connections} connections; {result}")
    check(seen.get("metadata") == {"needs_wrist_camera": False, "wiser/episode_events": True}
          and seen.get("reset_reply") == {}, f"{what}: the metadata first, then reset's reply",
          repr(seen))
    check(case.policy.last.resets[0]["wiser/task_id"] == "test/animal/4"
          and [o["wiser/step"] for o in case.policy.last.observations] == [0, 20]
          and seen[20]["actions"].shape == (5, 8), f"{what}: reset and queries reach the policy")


def dial_in_reconnects_after_a_drop():
    case, events = DialIn(), []

    async def script(ws, index):
        events.append(unpackb(await ws.recv())["wiser/episode_events"])
        await ws.send(packb(observation(0)))
        unpackb(await ws.recv())
        if index == 0:
            ws.transport.abort()  # the network drops: no close frame
        else:
            await ws.close(1000)

    what = "dial_in reconnects after a drop"
    result = case.run(what, script)
    check("error" not in result and case.fake.connections == 2 and events == [True, True],
          f"{what}: two connections, no error", f"{case.fake.connections}; {result}; {events}")
    check(len(case.policy.instances) == 2, f"{what}: a fresh instance for the new connection")


def dial_in_policy_exception_sends_text_closes_1011_and_dials_again():
    case, seen = DialIn(), {}

    async def script(ws, index):
        unpackb(await ws.recv())
        if index == 0:
            await ws.send(packb(observation(0, prompt="boom")))
            seen["text"] = await ws.recv()
            await ws.wait_closed()
            seen["code"] = ws.close_code
        else:
            await ws.close(1000)

    what = "dial_in, a policy exception"
    result = case.run(what, script)
    check(isinstance(seen.get("text"), str) and "RuntimeError: boom" in seen["text"]
          and seen.get("code") == 1011 and case.fake.connections == 2,
          f"{what}: a text frame with the traceback, close 1011, then dials again", repr(seen))
    # wiser then ended the evaluation (1000), but an episode had failed: not a clean end.
    error = result.get("error")
    check(isinstance(error, wiser_policy.EvaluationError)
          and isinstance(error, ConnectionError)  # what dial_in scripts catch
          and "ended the evaluation, but 1 episode this policy served ended in error; "
              "first: the policy raised RuntimeError: boom: the model failed" in str(error),
          f"{what}: the end is an EvaluationError naming the error", repr(error))


def dial_in_an_episode_wiser_ended_in_error_makes_the_end_an_error():
    case = DialIn()

    async def script(ws, index):
        unpackb(await ws.recv())
        if index < 2:
            await ws.send(packb(observation(0)))
            unpackb(await ws.recv())
            await ws.close(1011, "episode ended in error")  # e.g. non_finite_action
        else:
            await ws.close(1000, "evaluation finished")

    what = "dial_in, episodes wiser ended in error"
    result = case.run(what, script)
    error = result.get("error")
    check(case.fake.connections == 3 and isinstance(error, wiser_policy.EvaluationError)
          and error.errors == ["wiser closed with code 1011 (episode ended in error)"] * 2
          and "2 episodes this policy served ended in error" in str(error),
          f"{what}: the end is an EvaluationError counting them", f"{case.fake.connections}; {error!r}")


def dial_in_wiser_gone_after_errors_names_the_errors():
    case = DialIn()
    async def script(ws, index):
        unpackb(await ws.recv())
        # Wiser will have stopped the run (fail-fast) and be gone when the policy dials again:
        # nothing listens from before the error on.
        case.fake.stop_listening()
        await ws.send(packb(observation(0, prompt="boom")))
        await ws.recv()  # the traceback
        await ws.wait_closed()
        case.fake.stop_soon()

    what = "dial_in, wiser gone after errors"
    result = case.run(what, script, connect_timeout=1.0)
    error = result.get("error")
    check(isinstance(error, wiser_policy.EvaluationError) and "cannot connect to" in str(error)
          and "after 1 episode this policy served ended in error; first: the policy raised "
              "RuntimeError: boom" in str(error), f"{what}: the error names them", repr(error))


def dial_in_every_form():
    for form, make in FORMS.items():
        seen = []

        async def script(ws, index):
            metadata = unpackb(await ws.recv())
            queries = []
            for step in (0, 5):
                await ws.send(packb(observation(step)))
                queries.append(unpackb(await ws.recv())["queries"])
            seen.append((metadata, queries))
            if index == 0:
                ws.transport.abort()  # a drop: dial_in dials in again with a new instance
            else:
                await ws.close(1000)

        case = DialIn()
        case.policy = make()
        what = f"dial_in({form})"
        result = case.run(what, script)
        check("error" not in result and seen == [(FormPolicy.METADATA, [1, 2])] * 2,
              f"{what}: its metadata and a fresh instance per connection", f"{seen}; {result}")


def dial_in_refuses_what_is_no_policy():
    url = DialIn().url
    for what, (value, needle) in NOT_POLICIES.items():
        check.raises(TypeError, lambda: wiser_policy.dial_in(value(), url, connect_timeout=1.0),
                     f"dial_in refuses {what} with a TypeError naming it", needle)


def dial_in_gives_up_after_max_reconnects():
    case = DialIn()

    async def script(ws, index):
        unpackb(await ws.recv())
        await ws.close(1011)

    what = "dial_in, max_reconnects 2"
    result = case.run(what, script, max_reconnects=2)
    error = result.get("error")
    check(isinstance(error, ConnectionError)
          and "connection closed with code 1011; gave up after 2 reconnects" in str(error)
          and case.fake.connections == 3, f"{what}: gives up after 3 connections", repr(error))


def dial_in_gives_up_when_nothing_listens():
    case = DialIn()
    start = time.monotonic()
    check.raises(ConnectionError,
                 lambda: wiser_policy.dial_in(case.policy, case.url, connect_timeout=1.0),
                 "dial_in gives up when nothing listens", "cannot connect to")
    check(time.monotonic() - start < JOIN_S, "dial_in: ... within its connect timeout")


if __name__ == "__main__":
    for case in (serve_as_wiser_eval_sees_it, serve_copies_an_instance_for_each_connection,
                 serve_refuses_an_instance_that_cannot_be_copied, serve_every_form,
                 serve_refuses_what_is_no_policy,
                 serve_fails_a_connection_whose_factory_returns_no_policy,
                 dial_in_retries_until_wiser_listens_then_returns_on_close_1000,
                 dial_in_reconnects_after_a_drop,
                 dial_in_policy_exception_sends_text_closes_1011_and_dials_again,
                 dial_in_an_episode_wiser_ended_in_error_makes_the_end_an_error,
                 dial_in_wiser_gone_after_errors_names_the_errors, dial_in_every_form,
                 dial_in_refuses_what_is_no_policy, dial_in_gives_up_after_max_reconnects,
                 dial_in_gives_up_when_nothing_listens):
        case()
    check.finish()
