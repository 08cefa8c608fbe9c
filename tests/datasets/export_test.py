#!/usr/bin/python3
"""End-to-end test of `wiser export`: a tiny `wiser demos` set exported, every
exported value read back by readers that share no code with the writers and
compared with the HDF5 source (read with h5py), resume, and the CLI's errors.

  Parquet: npm's hyparquet (JavaScript) and parquet-wasm (Rust arrow-rs),
           installed once into NPM_DIR (npm install --prefix NPM_DIR).
  Video:   ffprobe (frame count, rate, size, codec) and ffmpeg's decoder
           (frames within codec error of the recorded ones).

usage: export_test.py WISER_BINARY WORK_DIR NPM_DIR FORMAT
FORMAT: lerobot-v2.1
"""
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

wiser, work, npm_dir, fmt = sys.argv[1:5]
npm_dir = os.path.abspath(npm_dir)
here = os.path.dirname(os.path.abspath(__file__))
failures = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what, flush=True)
    if not condition:
        failures.append(what)
    return condition


def run(*args, **kw):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, **kw)


def ensure_npm():
    """The Parquet readers: installed once, never silently skipped."""
    wanted = ["hyparquet", "parquet-wasm", "apache-arrow"]
    if all(os.path.isdir(os.path.join(npm_dir, "node_modules", p)) for p in wanted):
        return
    os.makedirs(npm_dir, exist_ok=True)
    r = run("npm", "install", "--prefix", npm_dir, "--no-audit", "--no-fund", *wanted)
    if r.returncode != 0:
        print(r.stdout[-2000:], r.stderr[-2000:])
        sys.exit("export_test: npm install of the Parquet readers failed (see above); "
                 "the test needs them and does not skip")


def demos(out):
    """Seven trajectories: train/fruit/0 (6 starts) and test/fruit/2."""
    if os.path.exists(os.path.join(out, "index.json")):
        return
    r = run(wiser, "demos", "--out", out, "--picture-cache", os.path.join(work, "pictures"),
            "--jobs", "2", "--split", "both", "--categories", "fruit",
            "--filter", r"^(train/fruit/0|test/fruit/2)$")
    if r.returncode != 0:
        sys.exit("export_test: wiser demos failed: " + r.stderr[-2000:])


def h5_episodes(demos_dir):
    """(split, file, group) in the order the export numbers them."""
    index = json.load(open(os.path.join(demos_dir, "index.json")))
    refs = []
    for f in index["files"]:
        for t in f["trajectories"]:
            refs.append((0 if f["split"] == "train" else 1, f["split"], f["file"], t["group"], t))
    refs.sort(key=lambda r: (r[0], r[1], r[2], r[3]))
    return [(r[1], os.path.join(demos_dir, r[2]), r[3], r[4]) for r in refs]


def ffprobe(path):
    r = run("ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
            "stream=codec_name,width,height,r_frame_rate,nb_read_frames,pix_fmt", "-of", "json", path)
    if r.returncode != 0:
        return None
    return json.loads(r.stdout)["streams"][0]


def decode(path, width, height):
    r = subprocess.run(["ffmpeg", "-v", "error", "-i", path, "-f", "rawvideo", "-pix_fmt", "rgb24",
                        "-"], capture_output=True)
    if r.returncode != 0:
        return None
    return np.frombuffer(r.stdout, np.uint8).reshape(-1, height, width, 3)


def psnr(a, b):
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return 99.0 if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)


def tree_bytes(root):
    out = {}
    for path in sorted(glob.glob(os.path.join(root, "**", "*"), recursive=True)):
        if os.path.isfile(path) and "/.wiser-export/" not in path:
            out[os.path.relpath(path, root)] = open(path, "rb").read()
    return out


def check_lerobot_v21(out, refs):
    info = json.load(open(os.path.join(out, "meta", "info.json")))
    n = len(refs)
    check(info["codebase_version"] == "v2.1", "info.json codebase_version v2.1")
    check(info["fps"] == 20, "info.json fps 20")
    check(info["total_episodes"] == n and info["total_frames"] == 120 * n,
          f"info.json totals: {n} episodes, {120 * n} frames")
    check(info["total_videos"] == 2 * n and info["chunks_size"] == 1000 and info["total_chunks"] == 1,
          "info.json videos and chunks")
    check(info["splits"] == {"train": "0:6", "test": "6:7"}, "info.json splits " + str(info["splits"]))
    feats = info["features"]
    check(feats["observation.state"]["dtype"] == "float32" and feats["observation.state"]["shape"] == [9]
          and len(feats["observation.state"]["names"]) == 9, "feature observation.state float32 [9]")
    check(feats["action"]["shape"] == [8], "feature action [8]")
    for key, (h, w) in (("observation.images.main", (224, 448)), ("observation.images.wrist", (128, 128))):
        f = feats[key]
        check(f["dtype"] == "video" and f["shape"] == [h, w, 3] and
              f["names"] == ["height", "width", "channels"], f"feature {key} video [{h}, {w}, 3]")
        check(f["info"]["video.fps"] == 20 and f["info"]["video.codec"] == "h264" and
              f["info"]["video.height"] == h and f["info"]["video.width"] == w,
              f"feature {key} video info")
    for k in ("timestamp", "frame_index", "episode_index", "index", "task_index"):
        check(feats[k]["shape"] == [1], f"feature {k} shape [1]")

    episodes = [json.loads(l) for l in open(os.path.join(out, "meta", "episodes.jsonl"))]
    tasks = [json.loads(l) for l in open(os.path.join(out, "meta", "tasks.jsonl"))]
    stats = [json.loads(l) for l in open(os.path.join(out, "meta", "episodes_stats.jsonl"))]
    check(len(episodes) == n and len(stats) == n, "one episodes.jsonl and episodes_stats.jsonl line each")
    task_of = {t["task"]: t["task_index"] for t in tasks}
    check(sorted(task_of.values()) == list(range(len(tasks))), "tasks.jsonl indices 0..")
    check(info["total_tasks"] == len(tasks), "info.json total_tasks")

    files = []
    for e, (split, path, group, entry) in enumerate(refs):
        ep = episodes[e]
        check(ep["episode_index"] == e and ep["length"] == 120 and ep["tasks"] == [entry["instruction"]]
              and ep["split"] == split and ep["task_id"] == entry["task_id"],
              f"episodes.jsonl line {e}: {entry['task_id']} start {entry['episode']}")
        files.append(os.path.join(out, "data", "chunk-000", f"episode_{e:06d}.parquet"))
    r = run("node", os.path.join(here, "parquet_read.mjs"), npm_dir, *files)
    if r.returncode != 0:
        print(r.stderr[-3000:])
    read = json.loads(r.stdout or "{}")
    check(len(read) == n, "both Parquet readers read every episode file")

    columns = ["observation.state", "observation.velocity", "observation.tcp_pose", "action",
               "next.reward", "next.success", "next.done", "timestamp", "frame_index",
               "episode_index", "index", "task_index"]
    for e, (split, path, group, entry) in enumerate(refs):
        with h5py.File(path, "r") as f:
            g = f[group]
            want = {
                "observation.state": np.float32(g["joint_positions"][()]),
                "observation.velocity": np.float32(g["joint_velocities"][()]),
                "observation.tcp_pose": np.float32(g["tcp_pose"][()]),
                "action": np.float32(g["actions"][()]),
                "next.reward": np.float32(g["success"][()]),
                "next.success": g["success"][()].astype(bool),
                "next.done": np.arange(120) == 119,
                "timestamp": np.float32(np.arange(120, dtype=np.float32) / np.float32(20)),
                "frame_index": np.arange(120),
                "episode_index": np.full(120, e),
                "index": np.arange(120) + 120 * e,
                "task_index": np.full(120, task_of[entry["instruction"]]),
            }
            main = g["main_rgb"][()]
            wrist = g["wrist_rgb"][()]
        for reader in ("hyparquet", "parquet-wasm"):
            got = read.get(files[e], {}).get(reader, {})
            cols = got.get("columns", {})
            check(got.get("rows") == 120 and sorted(cols) == sorted(columns),
                  f"{reader}: episode {e} has 120 rows and the {len(columns)} columns")
            for c in columns:
                if c not in cols:
                    continue
                value = np.array(cols[c], dtype=want[c].dtype)
                check(value.shape == want[c].shape and np.array_equal(value, want[c]),
                      f"{reader}: episode {e} {c} equals the HDF5 values")
        if e == 0:
            hf = json.loads(read[files[e]]["hyparquet"]["metadata"].get("huggingface", "{}"))
            check(hf.get("info", {}).get("features", {}).get("observation.state", {}).get("length") == 9,
                  "huggingface metadata: observation.state a Sequence of length 9")
            types = read[files[e]]["parquet-wasm"]["types"]
            check(types["observation.state"].startswith("List<Float32>") or "Float32" in types["observation.state"],
                  "parquet-wasm: observation.state is a list of float32 (" + types["observation.state"] + ")")
        # Statistics: recompute the vector features' from the source.
        s = stats[e]["stats"]
        check(np.allclose(s["observation.state"]["mean"], want["observation.state"].astype(np.float64).mean(0),
                          rtol=0, atol=1e-9) and s["observation.state"]["count"] == [120],
              f"episodes_stats: episode {e} observation.state mean")
        check(np.array(s["observation.images.main"]["mean"]).shape == (3, 1, 1),
              f"episodes_stats: episode {e} image mean per channel [3, 1, 1]")

        for key, frames in (("observation.images.main", main), ("observation.images.wrist", wrist)):
            video = os.path.join(out, "videos", "chunk-000", key, f"episode_{e:06d}.mp4")
            h, w = frames.shape[1:3]
            probe = ffprobe(video)
            check(probe is not None and probe["codec_name"] == "h264" and probe["width"] == w and
                  probe["height"] == h and probe["r_frame_rate"] == "20/1" and
                  int(probe["nb_read_frames"]) == 120 and probe["pix_fmt"] == "yuv420p",
                  f"ffprobe: episode {e} {key}: h264 {w}x{h}, 20/1 fps, 120 frames ({probe})")
            decoded = decode(video, w, h)
            if check(decoded is not None and decoded.shape == frames.shape,
                     f"ffmpeg decodes episode {e} {key} to {frames.shape}"):
                values = [psnr(decoded[t], frames[t]) for t in range(120)]
                # yuv420p's chroma subsampling alone limits these scenes to
                # 30-35 dB (the wrist camera's fine detail the lowest); CRF 18
                # costs about 1 dB more.
                check(min(values) > 27.0 and np.mean(values) > 31.0,
                      f"episode {e} {key}: frames within codec error (PSNR worst "
                      f"{min(values):.1f} dB > 27, mean {np.mean(values):.1f} dB > 31)")


def main():
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    ensure_npm()
    demos_dir = os.path.join(work, "demos")
    demos(demos_dir)
    refs = h5_episodes(demos_dir)
    check(len(refs) == 7, "seven demonstrations recorded")

    # The CLI's errors.
    r = run(wiser, "export", demos_dir, os.path.join(work, "x"), "--format", "nope")
    check(r.returncode == 2 and "valid: " in r.stderr and "lerobot-v2.1" in r.stderr,
          "an unknown --format exits 2 naming the valid ones: " + r.stderr.strip()[-200:])
    r = run(wiser, "export", demos_dir, os.path.join(work, "x"), "--format", fmt, "--jobz", "2")
    check(r.returncode == 2 and "--jobz" in r.stderr, "an unknown flag exits 2")
    r = run(wiser, "export", os.path.join(work, "missing"), os.path.join(work, "x"), "--format", fmt)
    check(r.returncode == 1 and "index.json" in r.stderr, "a folder without index.json is an error naming it")

    out = os.path.join(work, fmt)
    start = time.time()
    r = run(wiser, "export", demos_dir, out, "--format", fmt, "--split", "both", "--jobs", "2")
    check(r.returncode == 0, "export exits 0" + ("" if r.returncode == 0 else ": " + r.stderr[-1500:]))
    print(r.stdout.strip(), f"({time.time() - start:.1f} s)")
    check("episodes/s" in r.stdout and "full set" in r.stdout, "the summary gives the throughput")
    if fmt == "lerobot-v2.1":
        check_lerobot_v21(out, refs)

    # Resume: kill a one-worker export after its first unit, finish it, and
    # compare every file with the uninterrupted export's.
    resumed = os.path.join(work, fmt + "-resumed")
    p = subprocess.Popen([wiser, "export", demos_dir, resumed, "--format", fmt, "--split", "both",
                          "--jobs", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    units = os.path.join(resumed, ".wiser-export", "units")
    deadline = time.time() + 120
    while time.time() < deadline and p.poll() is None and not (os.path.isdir(units) and os.listdir(units)):
        time.sleep(0.05)
    killed = p.poll() is None
    if killed:
        p.send_signal(signal.SIGKILL)
    p.wait()
    check(killed, "the one-worker export was killed after its first unit")
    r = run(wiser, "export", demos_dir, resumed, "--format", fmt, "--split", "both", "--jobs", "1")
    check(r.returncode == 0 and "already done" in r.stderr, "the resumed export exits 0 and keeps done units")
    a, b = tree_bytes(out), tree_bytes(resumed)
    check(sorted(a) == sorted(b), f"the resumed export has the same {len(a)} files")
    differ = [k for k in a if k in b and a[k] != b[k]]
    check(not differ, "every file is byte-identical to the uninterrupted export's" +
          (": " + ", ".join(differ[:5]) if differ else ""))
    check(not glob.glob(os.path.join(resumed, "**", "*.part"), recursive=True), "no temporary file left")
    r = run(wiser, "export", demos_dir, resumed, "--format", fmt, "--split", "train", "--jobs", "1")
    check(r.returncode == 1 and "split" in r.stderr, "a resume with other settings is refused: " +
          r.stderr.strip()[-200:])

    print(f"{len(failures)} failures")
    sys.exit(1 if failures else 0)


main()
