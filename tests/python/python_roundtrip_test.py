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
import unittest
import urllib.error
import urllib.request

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import numpy as np  # noqa: E402
import websockets  # noqa: E402

import wiser_policy  # noqa: E402
from wiser_policy import packb, unpackb  # noqa: E402

JOIN_S = 30  # bound on every wait: a hang fails the test instead of blocking CI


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


class ServeTest(unittest.TestCase):
    """serve() as wiser eval sees it."""

    @classmethod
    def setUpClass(cls):
        cls.made = Made({"replan_steps": 5, "wiser/episode_events": True, "name": "rec"})
        cls.server = wiser_policy.PolicyServer(cls.made, "127.0.0.1", 0)
        ready = threading.Event()
        cls.thread = threading.Thread(target=cls.server.run, args=(ready.set,), daemon=True)
        cls.thread.start()
        assert ready.wait(JOIN_S), "server did not start"
        cls.url = f"ws://127.0.0.1:{cls.server.port}"

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()
        cls.thread.join(JOIN_S)
        assert not cls.thread.is_alive(), "server did not stop"

    def client(self):
        return wiser_policy.PolicyClient(self.url, timeout=JOIN_S)

    def test_port_zero_binds_a_real_port(self):
        self.assertGreater(self.server.port, 0)

    def test_metadata_reset_and_infer(self):
        with self.client() as client:
            self.assertEqual(client.metadata,
                             {"replan_steps": 5, "wiser/episode_events": True, "name": "rec"})
            info = {"prompt": "Pick up the cat.", "wiser/task_id": "test/animal/4", "wiser/episode": 0}
            self.assertEqual(client.reset(info), {})
            self.assertEqual(self.made.last.resets[-1], info)  # "endpoint" is not passed on
            obs = wiser_policy.example_observation(client.metadata, step=20)
            obs["observation/state"][:7] = np.arange(7) * 0.1
            reply = client.infer(obs)
            seen = self.made.last.observations[-1]
            self.assertNotIn("endpoint", seen)
            self.assertEqual(seen["wiser/step"], 20)
            np.testing.assert_array_equal(seen["observation/image"], obs["observation/image"])
            self.assertEqual(seen["observation/image"].dtype, np.uint8)
            self.assertEqual(seen["observation/wrist_image"].shape, (128, 128, 3))
            actions = wiser_policy.check_reply(reply)
            self.assertEqual((actions.shape, actions.dtype), ((5, 8), np.float32))
            np.testing.assert_array_equal(actions[:, :7], np.tile(obs["observation/state"][:7], (5, 1)))
            np.testing.assert_array_equal(actions[:, 7], np.ones(5, np.float32))
            self.assertEqual(reply["policy_timing"], {"model_ms": 1.5})
            self.assertIn("infer_ms", reply["server_timing"])
            # Lock-step keeps going on the same connection.
            self.assertEqual(client.infer(obs)["actions"].shape, (5, 8))

    def test_exception_is_a_text_frame_then_close_1011(self):
        client = self.client()
        try:
            obs = wiser_policy.example_observation(client.metadata)
            obs["prompt"] = "boom"
            with self.assertRaises(wiser_policy.ServerError) as caught:
                client.infer(obs)
            self.assertIn("Traceback", caught.exception.text)
            self.assertIn("RuntimeError: boom: the model failed", caught.exception.text)
            self.assertEqual(caught.exception.close_code, 1011)
        finally:
            client.close()
        # The server itself keeps serving new connections.
        with self.client() as again:
            self.assertEqual(again.infer(wiser_policy.example_observation())["actions"].shape, (5, 8))

    def test_every_connection_gets_its_own_instance(self):
        before = len(self.made.instances)
        with self.client() as a, self.client() as b:
            a.reset({"prompt": "a", "wiser/task_id": "test/animal/0", "wiser/episode": 0})
            b.reset({"prompt": "b", "wiser/task_id": "test/animal/1", "wiser/episode": 0})
            a.infer(wiser_policy.example_observation(a.metadata, prompt="a"))
            b.infer(wiser_policy.example_observation(b.metadata, prompt="b"))
        made = self.made.instances[before:]
        self.assertEqual(len(made), 2)
        self.assertEqual([[r["prompt"] for r in p.resets] for p in made], [["a"], ["b"]])
        self.assertEqual([[o["prompt"] for o in p.observations] for p in made], [["a"], ["b"]])

    def test_text_frame_from_the_client_is_an_error(self):
        async def talk():
            async with websockets.connect(self.url, compression=None) as ws:
                unpackb(await ws.recv())
                await ws.send("hello")
                text = await asyncio.wait_for(ws.recv(), JOIN_S)
                await asyncio.wait_for(ws.wait_closed(), JOIN_S)
                return text, ws.close_code
        text, code = asyncio.run(talk())
        self.assertIn("text frame", text)
        self.assertEqual(code, 1011)

    def test_unknown_endpoint_is_an_error(self):
        with self.client() as client:
            with self.assertRaises(wiser_policy.ServerError) as caught:
                client._request({"endpoint": "dance"})
            self.assertIn("unknown endpoint 'dance'", caught.exception.text)

    def test_healthz(self):
        with urllib.request.urlopen(f"http://127.0.0.1:{self.server.port}/healthz", timeout=JOIN_S) as r:
            self.assertEqual(r.status, 200)
        with self.assertRaises(urllib.error.HTTPError):  # any other plain GET is not a WebSocket
            urllib.request.urlopen(f"http://127.0.0.1:{self.server.port}/", timeout=JOIN_S)


class InstanceTest(unittest.TestCase):
    """serve() given an instance: a deep copy per connection; one that cannot be copied fails early."""

    def test_an_instance_is_copied_for_each_connection(self):
        template = RecordingPolicy({"replan_steps": 5})
        server = wiser_policy.PolicyServer(template, "127.0.0.1", 0)
        ready = threading.Event()
        thread = threading.Thread(target=server.run, args=(ready.set,), daemon=True)
        thread.start()
        try:
            self.assertTrue(ready.wait(JOIN_S))
            url = f"ws://127.0.0.1:{server.port}"
            for _ in range(2):
                with wiser_policy.PolicyClient(url, timeout=JOIN_S) as client:
                    self.assertEqual(client.metadata, {"replan_steps": 5})
                    client.infer(wiser_policy.example_observation(client.metadata))
            self.assertEqual(template.observations, [])  # the copies saw the queries
        finally:
            server.stop()
            thread.join(JOIN_S)

    def test_an_instance_that_cannot_be_copied_is_refused_at_start(self):
        policy = RecordingPolicy({})
        policy.lock = threading.Lock()
        with self.assertRaisesRegex(TypeError, "pass a factory instead"):
            wiser_policy.PolicyServer(policy, "127.0.0.1", 0)


class ServeFormsTest(unittest.TestCase):
    """wiser_policy.serve (in a process of its own, as a user runs it) with each form of policy."""

    def serve_process(self, form):
        code = SERVE_FORM.format(here=os.path.dirname(os.path.abspath(__file__)), form=form)
        proc = subprocess.Popen([sys.executable, "-B", "-c", code], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.addCleanup(proc.stderr.close)
        self.addCleanup(proc.wait, JOIN_S)
        self.addCleanup(proc.terminate)
        for line in proc.stderr:  # ends when the process exits
            match = re.search(r"serving on ws://127\.0\.0\.1:(\d+)", line)
            if match:
                return f"ws://127.0.0.1:{match.group(1)}"
        self.fail(f"serve({form}) did not start (exit {proc.wait(JOIN_S)})")

    def test_every_form_serves_its_metadata_and_a_fresh_instance_per_connection(self):
        for form in FORMS:
            with self.subTest(form=form):
                url = self.serve_process(form)
                for _ in range(2):
                    with wiser_policy.PolicyClient(url, timeout=JOIN_S) as client:
                        self.assertEqual(client.metadata, FormPolicy.METADATA)
                        queries = [client.infer(wiser_policy.example_observation())["queries"]
                                   for _ in range(2)]
                        self.assertEqual(queries, [1, 2])

    def test_a_value_that_is_no_policy_is_refused_naming_it(self):
        for what, (value, needle) in NOT_POLICIES.items():
            with self.subTest(what=what):
                # In a thread, so that a serve that takes the value runs on there and fails the
                # check instead of blocking the test.
                result = {}

                def target():
                    try:
                        wiser_policy.serve(value(), "127.0.0.1", 0)
                    except Exception as error:
                        result["error"] = error
                thread = threading.Thread(target=target, daemon=True)
                thread.start()
                thread.join(5)
                self.assertFalse(thread.is_alive(), "serve took the value and is serving it")
                self.assertIsInstance(result.get("error"), TypeError)
                self.assertIn(needle, str(result["error"]))

    def test_a_factory_that_returns_no_policy_fails_the_connection_naming_it(self):
        server = wiser_policy.PolicyServer(lambda: "not a policy", "127.0.0.1", 0)
        ready = threading.Event()
        thread = threading.Thread(target=server.run, args=(ready.set,), daemon=True)
        thread.start()
        try:
            self.assertTrue(ready.wait(JOIN_S))
            with self.assertRaises(wiser_policy.ServerError) as caught:
                wiser_policy.PolicyClient(f"ws://127.0.0.1:{server.port}", timeout=JOIN_S)
            self.assertIn("returned 'not a policy' (type str), which has no infer method",
                          caught.exception.text)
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
                                    max_size=None):
            self._ready.set()
            await self._stop.wait()

    async def _handle(self, ws):
        index = self.connections
        self.connections += 1
        try:
            await asyncio.wait_for(self.script(ws, index), JOIN_S)
        except Exception as error:  # reported by the test, never swallowed
            self.errors.append(f"connection {index}: {error!r}")

    def stop_soon(self):
        """From a script: stop listening once the running connections are done."""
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


class DialInTest(unittest.TestCase):
    """dial_in() as wiser serve sees it."""

    def setUp(self):
        self.policy = Made({"needs_wrist_camera": False, "wiser/episode_events": True})
        self.port = free_port()
        self.url = f"ws://127.0.0.1:{self.port}"

    def finish(self, fake, thread):
        thread.join(JOIN_S)
        fake.stop()
        self.assertFalse(thread.is_alive(), "dial_in did not return")
        self.assertEqual(fake.errors, [])

    def test_retries_until_wiser_listens_then_returns_on_close_1000(self):
        seen = {}

        async def script(ws, index):
            seen["metadata"] = unpackb(await ws.recv())  # the policy speaks first
            await ws.send(packb({"endpoint": "reset", "prompt": "Pick up the cat.",
                                 "wiser/task_id": "test/animal/4", "wiser/episode": 0}))
            seen["reset_reply"] = unpackb(await ws.recv())
            for step in (0, 20):
                await ws.send(packb(observation(step)))
                seen[step] = unpackb(await ws.recv())
            await ws.close(1000)

        thread, result = run_dial_in(self.policy, self.url, connect_timeout=JOIN_S)
        fake = FakeWiserServe(self.port, script, start_delay_s=0.7)  # nothing listens at first
        self.finish(fake, thread)
        self.assertNotIn("error", result)
        self.assertEqual(fake.connections, 1)
        self.assertEqual(seen["metadata"], {"needs_wrist_camera": False, "wiser/episode_events": True})
        self.assertEqual(seen["reset_reply"], {})
        self.assertEqual(self.policy.last.resets[0]["wiser/task_id"], "test/animal/4")
        self.assertEqual([o["wiser/step"] for o in self.policy.last.observations], [0, 20])
        self.assertEqual(seen[20]["actions"].shape, (5, 8))

    def test_reconnects_after_a_drop(self):
        async def script(ws, index):
            self.assertEqual(unpackb(await ws.recv())["wiser/episode_events"], True)
            await ws.send(packb(observation(0)))
            unpackb(await ws.recv())
            if index == 0:
                ws.transport.abort()  # the network drops: no close frame
            else:
                await ws.close(1000)

        fake = FakeWiserServe(self.port, script)
        thread, result = run_dial_in(self.policy, self.url, connect_timeout=JOIN_S)
        self.finish(fake, thread)
        self.assertNotIn("error", result)
        self.assertEqual(fake.connections, 2)
        self.assertEqual(len(self.policy.instances), 2)  # a fresh instance for the new connection

    def test_policy_exception_sends_text_closes_1011_and_dials_again(self):
        seen = {}

        async def script(ws, index):
            unpackb(await ws.recv())
            if index == 0:
                await ws.send(packb(observation(0, prompt="boom")))
                seen["text"] = await ws.recv()
                await ws.wait_closed()
                seen["code"] = ws.close_code
            else:
                await ws.close(1000)

        fake = FakeWiserServe(self.port, script)
        thread, result = run_dial_in(self.policy, self.url, connect_timeout=JOIN_S)
        self.finish(fake, thread)
        self.assertIsInstance(seen["text"], str)
        self.assertIn("RuntimeError: boom", seen["text"])
        self.assertEqual(seen["code"], 1011)
        self.assertEqual(fake.connections, 2)
        # wiser then ended the evaluation (1000), but an episode had failed: not a clean end.
        self.assertIsInstance(result.get("error"), wiser_policy.EvaluationError)
        self.assertIsInstance(result["error"], ConnectionError)  # what dial_in scripts catch
        self.assertIn("ended the evaluation, but 1 episode this policy served ended in error; "
                      "first: the policy raised RuntimeError: boom: the model failed",
                      str(result["error"]))

    def test_an_episode_wiser_ended_in_error_makes_the_end_an_error(self):
        async def script(ws, index):
            unpackb(await ws.recv())
            if index < 2:
                await ws.send(packb(observation(0)))
                unpackb(await ws.recv())
                await ws.close(1011, "episode ended in error")  # e.g. non_finite_action
            else:
                await ws.close(1000, "evaluation finished")

        fake = FakeWiserServe(self.port, script)
        thread, result = run_dial_in(self.policy, self.url, connect_timeout=JOIN_S)
        self.finish(fake, thread)
        self.assertEqual(fake.connections, 3)
        error = result.get("error")
        self.assertIsInstance(error, wiser_policy.EvaluationError)
        self.assertEqual(error.errors, ["wiser closed with code 1011 (episode ended in error)"] * 2)
        self.assertIn("2 episodes this policy served ended in error", str(error))

    def test_wiser_gone_after_errors_names_the_errors(self):
        async def script(ws, index):
            unpackb(await ws.recv())
            await ws.send(packb(observation(0, prompt="boom")))
            await ws.recv()  # the traceback
            await ws.wait_closed()
            fake.stop_soon()  # wiser stopped the run (fail-fast) and is gone

        fake = FakeWiserServe(self.port, script)
        thread, result = run_dial_in(self.policy, self.url, connect_timeout=1.0)
        self.finish(fake, thread)
        error = result.get("error")
        self.assertIsInstance(error, wiser_policy.EvaluationError)
        self.assertIn("cannot connect to", str(error))
        self.assertIn("after 1 episode this policy served ended in error; first: the policy raised "
                      "RuntimeError: boom", str(error))

    def test_every_form_dials_in_with_its_metadata_and_a_fresh_instance_per_connection(self):
        for form, make in FORMS.items():
            with self.subTest(form=form):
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

                port = free_port()
                fake = FakeWiserServe(port, script)
                thread, result = run_dial_in(make(), f"ws://127.0.0.1:{port}",
                                             connect_timeout=JOIN_S)
                self.finish(fake, thread)
                self.assertNotIn("error", result)
                self.assertEqual(seen, [(FormPolicy.METADATA, [1, 2])] * 2)

    def test_a_value_that_is_no_policy_is_refused_naming_it(self):
        for what, (value, needle) in NOT_POLICIES.items():
            with self.subTest(what=what):
                with self.assertRaises(TypeError) as caught:
                    wiser_policy.dial_in(value(), self.url, connect_timeout=1.0)
                self.assertIn(needle, str(caught.exception))

    def test_gives_up_after_max_reconnects(self):
        async def script(ws, index):
            unpackb(await ws.recv())
            await ws.close(1011)

        fake = FakeWiserServe(self.port, script)
        thread, result = run_dial_in(self.policy, self.url, connect_timeout=JOIN_S, max_reconnects=2)
        self.finish(fake, thread)
        self.assertIsInstance(result.get("error"), ConnectionError)
        self.assertIn("connection closed with code 1011; gave up after 2 reconnects",
                      str(result["error"]))
        self.assertEqual(fake.connections, 3)

    def test_gives_up_when_nothing_listens(self):
        start = time.monotonic()
        with self.assertRaisesRegex(ConnectionError, "cannot connect to"):
            wiser_policy.dial_in(self.policy, self.url, connect_timeout=1.0)
        self.assertLess(time.monotonic() - start, JOIN_S)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
