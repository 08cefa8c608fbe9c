#!/usr/bin/python3
"""kill -9 in the middle of `wiser demos` and `wiser replay`, then resume: the files equal those of
an uninterrupted run.

demos: two HDF5 files (two test categories, one task each), killed once while the first file is
being written and once while the second is (the first finished, index.json listing it). After the
resume every file opens with h5py and holds exactly the datasets and attributes of the uninterrupted
run, no .partial is left, and index.json is byte-identical. With two worker processes
(`--jobs 2`) the files are byte-identical to the one-worker run's (HDF5 records no object times)
and the index equal; killing the command with -9 leaves no worker running, and the resumed run
again equals it.

replay: a run folder of three expert episodes. A replay killed before it ends leaves no replay.json;
one killed while an earlier replay.json exists leaves that file whole and unchanged. The resumed
replay writes a replay.json equal to the uninterrupted one (all but the date of its context).

usage: kill_resume_test.py WISER_BINARY WORK_DIR
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import h5py  # noqa: E402
import numpy as np  # noqa: E402

from test_support import Checks, run  # noqa: E402

wiser, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
cache = os.path.join(work, "pictures")
check = Checks()
BOUND_S = 600


def start(cmd, log):
    with open(log, "w") as err:
        return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err)


def wait_until(proc, condition, timeout_s):
    """Polls `condition` until it holds (True) or the process ends or time runs out (False)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        if condition():
            return True
        time.sleep(0.02)
    return False


def kill9(proc):
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)
    return proc.returncode == -signal.SIGKILL


def tail(path, n=1200):
    with open(path, errors="replace") as f:
        return f.read()[-n:]


# ---- demos ----------------------------------------------------------------------------------------
SELECTION = ["--split", "test", "--categories", "fruit,animal", "--filter", r"^test/(fruit|animal)/2$"]


def demos_cmd(out):
    return [wiser, "demos", "--out", out, "--picture-cache", cache, "--jobs", "1", *SELECTION]


def index_files(out):
    """The file names index.json lists, or None while it is missing or unreadable."""
    try:
        with open(os.path.join(out, "index.json")) as f:
            return [entry["file"] for entry in json.load(f)["files"]]
    except (OSError, ValueError, KeyError):
        return None


def h5_contents(path):
    """Every attribute and dataset of an HDF5 file: {name: value}, datasets as numpy arrays."""
    contents = {}
    with h5py.File(path, "r") as f:
        for key, value in f.attrs.items():
            contents["/@" + key] = value

        def visit(name, obj):
            for key, value in obj.attrs.items():
                contents[f"{name}@{key}"] = value
            if isinstance(obj, h5py.Dataset):
                contents[name] = (obj.dtype.str, obj[()])
        f.visititems(visit)
    return contents


def same(a, b):
    if isinstance(a, tuple):
        return a[0] == b[0] and np.array_equal(a[1], b[1])
    return np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b


reference = os.path.join(work, "demos_reference")
code, stderr, _ = run(demos_cmd(reference), BOUND_S)
check(code == 0, "demos: the uninterrupted run exits 0", stderr[-800:])
files = sorted(f for f in os.listdir(reference) if f.endswith(".h5")) if code == 0 else []
check(files == ["animal_test.h5", "fruit_test.h5"], "demos: two files", str(files))

killed = os.path.join(work, "demos_killed")
os.makedirs(killed)
# Kill 1: while the first file is being written (its .partial exists, nothing finished).
log = os.path.join(work, "demos_kill1.log")
proc = start(demos_cmd(killed), log)
partial_exists = wait_until(proc, lambda: any(n.endswith(".partial") for n in os.listdir(killed)),
                            BOUND_S)
time.sleep(0.5)  # into the first trajectory's writes
first_running = proc.poll() is None and index_files(killed) in (None, [])
check(partial_exists and first_running and kill9(proc),
      "demos: killed with -9 while writing the first file", tail(log))
check(not [n for n in os.listdir(killed) if n.endswith(".h5")],
      "demos: after kill 1 no file looks complete", str(os.listdir(killed)))

# Kill 2: the resumed run finishes one file (index.json lists it) and is killed in the second.
log = os.path.join(work, "demos_kill2.log")
proc = start(demos_cmd(killed), log)
one_done = wait_until(proc, lambda: index_files(killed) is not None and len(index_files(killed)) == 1
                      and any(n.endswith(".partial") for n in os.listdir(killed)), BOUND_S)
time.sleep(0.5)
check(one_done and proc.poll() is None and kill9(proc),
      "demos: resumed, then killed with -9 while writing the second file", tail(log))
listed = index_files(killed) or []
check(len(listed) == 1 and os.path.exists(os.path.join(killed, listed[0])),
      "demos: after kill 2 index.json is whole and lists the one finished file", str(listed))

# Resume to the end.
code, stderr, _ = run(demos_cmd(killed), BOUND_S)
check(code == 0 and "1 already done, 1 to record" in stderr,
      "demos: the second resume keeps the finished file and records the other", stderr[-800:])
check(not [n for n in os.listdir(killed) if n.endswith(".partial") or n.endswith(".part")],
      "demos: no partial or temporary file is left", str(os.listdir(killed)))
for name in files:
    try:
        got, want = h5_contents(os.path.join(killed, name)), h5_contents(os.path.join(reference, name))
    except (OSError, ValueError) as error:
        check(False, f"demos: {name} opens with h5py", str(error))
        continue
    check(True, f"demos: {name} opens with h5py")
    differing = sorted(k for k in set(got) | set(want)
                       if k not in got or k not in want or not same(got[k], want[k]))
    check(not differing and len(got) > 15,
          f"demos: {name} holds the same {len(want)} datasets and attributes as the uninterrupted run",
          "differ: " + ", ".join(differing[:10]))
with open(os.path.join(killed, "index.json"), "rb") as a, \
        open(os.path.join(reference, "index.json"), "rb") as b:
    check(a.read() == b.read(), "demos: index.json is byte-identical to the uninterrupted run's")


# ---- demos in two worker processes ------------------------------------------------------------------
def same_as_reference(out, what):
    for name in files:
        got, want = h5_contents(os.path.join(out, name)), h5_contents(os.path.join(reference, name))
        differing = sorted(k for k in set(got) | set(want)
                           if k not in got or k not in want or not same(got[k], want[k]))
        check(not differing, f"{what}: {name} equals the one-worker run's", ", ".join(differing[:10]))
        with open(os.path.join(out, name), "rb") as a, open(os.path.join(reference, name), "rb") as b:
            check(a.read() == b.read(), f"{what}: {name} is byte-identical to the one-worker run's")
    with open(os.path.join(out, "index.json"), "rb") as a, \
            open(os.path.join(reference, "index.json"), "rb") as b:
        check(a.read() == b.read(), f"{what}: index.json equals the one-worker run's")


def processes_naming(text):
    """Pids of live processes whose command line holds `text` (a zombie's reads empty)."""
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                if text.encode() in f.read():
                    pids.append(int(entry))
        except OSError:
            pass
    return pids


def demos_jobs2_cmd(out):
    return [wiser, "demos", "--out", out, "--picture-cache", cache, "--jobs", "2", *SELECTION]


parallel = os.path.join(work, "demos_jobs2")
code, stderr, _ = run(demos_jobs2_cmd(parallel), BOUND_S)
check(code == 0, "demos --jobs 2: exits 0", stderr[-800:])
same_as_reference(parallel, "demos --jobs 2")

parallel_killed = os.path.join(work, "demos_jobs2_killed")
log = os.path.join(work, "demos_jobs2_kill.log")
proc = start(demos_jobs2_cmd(parallel_killed), log)
check(wait_until(proc, lambda: len(processes_naming(parallel_killed)) == 3, 60),
      "demos --jobs 2: the command and its two worker processes run", tail(log))
check(wait_until(proc, lambda: any(n.endswith(".partial") for n in os.listdir(parallel_killed)), 60)
      and kill9(proc), "demos --jobs 2: killed with -9 while writing", tail(log))
deadline = time.monotonic() + 10
while processes_naming(parallel_killed) and time.monotonic() < deadline:
    time.sleep(0.02)
check(not processes_naming(parallel_killed), "demos --jobs 2: no worker outlives the killed command",
      str(processes_naming(parallel_killed)))
code, stderr, _ = run(demos_jobs2_cmd(parallel_killed), BOUND_S)
check(code == 0, "demos --jobs 2: the resumed run exits 0", stderr[-800:])
same_as_reference(parallel_killed, "demos --jobs 2 resumed")

# ---- replay ---------------------------------------------------------------------------------------
run_dir = os.path.join(work, "run")
code, stderr, _ = run([wiser, "eval", "--policy", "expert", "--split", "test", "--filter",
                       r"^test/fruit/[0-2]$", "--frames=false", "--picture-cache", cache,
                       "--run-dir", run_dir], BOUND_S)
check(code == 0, "replay: the expert run of three episodes exits 0", stderr[-800:])


def replay_cmd(folder):
    return [wiser, "replay", folder, "--jobs", "1", "--picture-cache", cache]


def verdict(folder):
    """replay.json without the date and command line of its context; None if missing; 'torn' if not
    whole JSON."""
    path = os.path.join(folder, "replay.json")
    if not os.path.exists(path):
        return None
    try:
        with open(path) as f:
            data = json.load(f)
    except ValueError:
        return "torn"
    for key in ("date", "command_line"):
        data.get("context", {}).pop(key, None)
    return data


uninterrupted = os.path.join(work, "replay_reference")
shutil.copytree(run_dir, uninterrupted)
code, stderr, _ = run(replay_cmd(uninterrupted), BOUND_S)
want = verdict(uninterrupted)
check(code == 0 and isinstance(want, dict) and want.get("verified") == 3,
      "replay: the uninterrupted replay verifies 3 episodes", stderr[-800:])
with open(os.path.join(uninterrupted, "replay.json")) as f:
    recorded = json.load(f).get("context", {}).get("command_line")
check(recorded == ["wiser", *replay_cmd(uninterrupted)[1:]],
      "replay: replay.json records the command line as given, --jobs included", str(recorded))

killed_run = os.path.join(work, "replay_killed")
shutil.copytree(run_dir, killed_run)
log = os.path.join(work, "replay_kill1.log")
proc = start(replay_cmd(killed_run), log)
# Kill once the first episode was verified (its progress line), before the last.
started = wait_until(proc, lambda: "1 verified" in tail(log, 100000), BOUND_S)
check(started and proc.poll() is None and kill9(proc),
      "replay: killed with -9 after its first episode", tail(log))
check(verdict(killed_run) is None, "replay: the killed replay left no replay.json",
      str(verdict(killed_run)))
code, stderr, _ = run(replay_cmd(killed_run), BOUND_S)
check(code == 0 and verdict(killed_run) == want,
      "replay: the resumed replay writes the uninterrupted run's replay.json", stderr[-800:])
with open(os.path.join(killed_run, "replay.json"), "rb") as f:
    before = f.read()
log = os.path.join(work, "replay_kill2.log")
proc = start(replay_cmd(killed_run), log)
started = wait_until(proc, lambda: "1 verified" in tail(log, 100000), BOUND_S)
check(started and proc.poll() is None and kill9(proc),
      "replay: a second replay killed with -9 after its first episode", tail(log))
with open(os.path.join(killed_run, "replay.json"), "rb") as f:
    check(f.read() == before, "replay: the earlier replay.json is left whole and unchanged")
check(not [n for n in os.listdir(killed_run) if n.endswith(".part")],
      "replay: no temporary file is left beside replay.json", str(os.listdir(killed_run)))
check.finish()
