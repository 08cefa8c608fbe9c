"""Shared helpers of the Python end-to-end tests: checks, processes with timeouts, run folders."""
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

PYTHON = "/usr/bin/python3"
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
EXAMPLES = os.path.join(ROOT, "policies", "python", "examples")
PORT_RE = re.compile(r"ws://[^\s:/]+:(\d+)")


class Checks:
    """Prints `ok`/`FAIL` per check and remembers the failures; `finish()` exits 0 or 1."""

    def __init__(self):
        self.failures = []
        self.count = 0
        self._lock = threading.Lock()

    def __call__(self, condition, what, detail=""):
        with self._lock:
            self.count += 1
            print(("ok   " if condition else "FAIL ") + what + ("" if condition or not detail else
                                                                 f"\n     {detail}"), flush=True)
            if not condition:
                self.failures.append(what)
        return bool(condition)

    def raises(self, exception, call, what, needle=""):
        """Checks that call() raises `exception` with `needle` in its text; returns the exception
        (None if it raised none or another)."""
        try:
            call()
        except exception as error:
            self(needle in str(error), what, f"raised {error!r}; wanted {needle!r} in its text")
            return error
        except Exception as error:  # noqa: BLE001 (the check reports whatever it was)
            self(False, what, f"raised {error!r}, not {exception.__name__}")
            return None
        self(False, what, f"raised no {exception.__name__}")
        return None

    def finish(self):
        print(f"{self.count - len(self.failures)} of {self.count} checks passed", flush=True)
        for failure in self.failures:
            print("failed: " + failure)
        sys.exit(1 if self.failures else 0)


class Background:
    """A child process whose stderr is collected by a thread (so it never blocks on a full pipe)."""

    def __init__(self, cmd, name):
        self.name, self.cmd = name, cmd
        self.lines = []
        self._cond = threading.Condition()
        self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True, errors="replace")
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stderr:
            with self._cond:
                self.lines.append(line)
                self._cond.notify_all()
        with self._cond:
            self.lines.append(None)  # end of output
            self._cond.notify_all()

    def wait_for(self, pattern, timeout_s):
        """The first match of `pattern` in a stderr line, or None after `timeout_s` or at exit."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        seen = 0
        with self._cond:
            while True:
                while seen < len(self.lines):
                    line = self.lines[seen]
                    seen += 1
                    if line is None:
                        return None
                    match = regex.search(line)
                    if match:
                        return match
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)

    def port(self, timeout_s=30):
        match = self.wait_for(PORT_RE, timeout_s)
        return int(match.group(1)) if match else None

    def wait(self, timeout_s):
        """Exit code, or None if still running after `timeout_s` (then it is killed)."""
        try:
            return self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.kill()
            return None

    def stop(self, timeout_s=10):
        """SIGTERM, then SIGKILL; returns the exit code (None if it had to be killed)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        return self.wait(timeout_s)

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)

    def stderr(self, last_chars=1500):
        self._reader.join(2 if self.proc.poll() is not None else 0)
        with self._cond:
            return "".join(line for line in self.lines if line)[-last_chars:]


def run(cmd, timeout_s):
    """(exit code or None on timeout, stderr text, elapsed s)."""
    start = time.monotonic()
    try:
        done = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                              errors="replace", timeout=timeout_s)
        return done.returncode, done.stderr, time.monotonic() - start
    except OSError as error:  # e.g. the binary does not exist
        return None, f"cannot run {cmd[0]}: {error}", time.monotonic() - start
    except subprocess.TimeoutExpired as expired:
        stderr = expired.stderr or b""
        stderr = stderr.decode(errors="replace") if isinstance(stderr, bytes) else stderr
        return None, stderr, time.monotonic() - start


def run_out(cmd, timeout_s):
    """(exit code or None on timeout, stdout, stderr): for checks on what a command prints."""
    try:
        p = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                           errors="replace", timeout=timeout_s)
        return p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired as e:
        out, err = e.stdout or "", e.stderr or ""
        return (None, out.decode(errors="replace") if isinstance(out, bytes) else out,
                err.decode(errors="replace") if isinstance(err, bytes) else err)


def tail(text, n=900):
    """The last `n` characters of `text`, indented under a check's line."""
    return (text or "")[-n:].replace("\n", "\n     ")


def fresh_work(argv):
    """(WISER_BINARY, WORK_DIR, picture cache) of a test invoked as `test.py WISER_BINARY WORK_DIR`,
    with WORK_DIR emptied."""
    wiser, work = argv[1], argv[2]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    return wiser, work, os.path.join(work, "pictures")


def read_text(path):
    with open(path) as f:
        return f.read()


def read_episodes(run_dir):
    """The records of RUN_DIR/episodes.jsonl in file order ([] if the file is missing)."""
    path = os.path.join(run_dir, "episodes.jsonl")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def free_port():
    """A port with nothing listening on it (bound and released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wiser_has(wiser, command):
    """Whether `wiser COMMAND --help` works (the subcommand exists)."""
    code, _, _ = run([wiser, command, "--help"], 30)
    return code == 0
