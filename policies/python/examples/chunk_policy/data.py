"""The train split of `wiser demos` as arrays a policy trains on, cached at the model's resolution.

`wiser demos --out DIR` writes one HDF5 file per category and split and DIR/index.json (layout:
docs/tasks.md). Reading 1728 trajectories of full-size images for every training run would take
longer than the training, so `prepare` reduces each file once to the model's image sizes (exact
block averages, mini.pooling.area_downsample) and writes one .npz per file into a cache folder,
with a cache.json that says what it was made from. Most of that time is inflating the gzip-compressed
images; `_Inflater` does it with libdeflate. A cache made from other demonstrations or sizes is
refused, never silently reused. Files are written under a temporary name and renamed when complete.

Alignment (as recorded by wiser): frame t of a trajectory is what was observed before action t, so
a sample at frame t pairs images[t] and joint_positions[t] with actions[t : t + H].
"""
import ctypes
import ctypes.util
import hashlib
import json
import multiprocessing
import os
import sys
import time

import h5py
import numpy as np

from mini.pooling import area_downsample
from model import MAIN_SOURCE, WRIST_SOURCE

CACHE_FORMAT = "wiser-chunk-policy-cache-1"


class _Inflater:
    """Reads the frames of a gzip-compressed HDF5 image dataset with libdeflate (Debian:
    libdeflate0) instead of the zlib inside libhdf5. Inflating the images is most of the cost of
    reducing the demonstrations, and libdeflate inflates them 2.2 times faster than zlib (median of
    interleaved runs on one trajectory's main camera); the bytes are the same. Falls back to h5py's
    own read for anything else: no libdeflate, other filters (shuffle, checksums, other codecs),
    chunks that are not one frame, or a chunk stored without its filter."""

    def __init__(self):
        self.lib = self.decompressor = None
        name = ctypes.util.find_library("deflate")
        if not name:
            return
        try:
            lib = ctypes.CDLL(name)
            lib.libdeflate_alloc_decompressor.restype = ctypes.c_void_p
            lib.libdeflate_alloc_decompressor.argtypes = []
            lib.libdeflate_zlib_decompress.restype = ctypes.c_int
            lib.libdeflate_zlib_decompress.argtypes = [
                ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t, ctypes.c_void_p,
                ctypes.c_size_t, ctypes.POINTER(ctypes.c_size_t)]
            decompressor = lib.libdeflate_alloc_decompressor()
        except (OSError, AttributeError):
            return
        if decompressor:
            self.lib, self.decompressor = lib, decompressor

    def read(self, dataset):
        """The whole dataset as a numpy array, exactly as dataset[()] gives it."""
        shape = dataset.shape
        gzip_only = (dataset.compression == "gzip" and not dataset.shuffle and
                     not dataset.fletcher32 and dataset.scaleoffset is None)
        if (self.lib is None or not gzip_only or dataset.chunks != (1,) + shape[1:]
                or dataset.dtype != np.uint8):
            return dataset[()]
        out = np.empty(shape, np.uint8)
        frame_bytes = out[0].nbytes
        written = ctypes.c_size_t()
        origin = (0,) * (len(shape) - 1)
        for i in range(shape[0]):
            mask, raw = dataset.id.read_direct_chunk((i,) + origin)
            if mask != 0:  # the gzip filter was skipped for this chunk
                return dataset[()]
            code = self.lib.libdeflate_zlib_decompress(
                self.decompressor, raw, len(raw), out.ctypes.data + i * frame_bytes, frame_bytes,
                ctypes.byref(written))
            if code != 0 or written.value != frame_bytes:
                raise ValueError(f"{dataset.file.filename}{dataset.name}: frame {i} does not "
                                 f"inflate to {frame_bytes} bytes (libdeflate result {code}); "
                                 "the file is damaged: make the demonstrations again")
        return out


def read_index(demos_dir, split="train"):
    """The files of `split` listed in DIR/index.json, with their trajectories; raises ValueError if
    there are none or a listed file is missing."""
    path = os.path.join(demos_dir, "index.json")
    if not os.path.exists(path):
        raise ValueError(f"{demos_dir}: no index.json; make the demonstrations with "
                         f"`wiser demos --out {demos_dir} --split {split}`")
    with open(path) as f:
        index = json.load(f)
    files = [e for e in index["files"] if e["split"] == split]
    if not files:
        splits = sorted({e["split"] for e in index["files"]})
        raise ValueError(f"{path}: no {split} files (found splits: {', '.join(splits) or 'none'})")
    for e in files:
        if not os.path.exists(os.path.join(demos_dir, e["file"])):
            raise ValueError(f"{path}: lists {e['file']}, which is missing")
        bad = [t["group"] for t in e["trajectories"] if t["outcome"] != "success"]
        if bad:
            print(f"data: {e['file']}: {len(bad)} unsuccessful trajectories kept ({bad[:3]} ...)",
                  file=sys.stderr)
    return index, files


def source_digest(demos_dir, files):
    """sha256 over every trajectory's id, instruction and final simulator-state hash: two
    demonstration sets with the same digest hold the same trajectories."""
    h = hashlib.sha256()
    for e in sorted(files, key=lambda e: e["file"]):
        with h5py.File(os.path.join(demos_dir, e["file"]), "r") as f:
            h.update(str(f.attrs["catalog_version"]).encode())
            for group in sorted(f.keys()):
                a = f[group].attrs
                h.update(f"{group}|{a['task_id']}|{a['instruction']}|{a['final_state_hash']}\n"
                         .encode())
    return h.hexdigest()


def _reduce_file(job):
    """Worker: one HDF5 file -> one .npz of reduced arrays (atomically)."""
    src, dst, main_size, wrist_size = job
    inflater = _Inflater()
    out = {"main": [], "wrist": [], "state": [], "actions": []}
    meta = []
    with h5py.File(src, "r") as f:
        for group in sorted(f.keys()):
            g = f[group]
            wrist = g["wrist_rgb"]
            sizes = (tuple(g["main_rgb"].shape[1:3]), tuple(wrist.shape[1:3]))
            if sizes != (MAIN_SOURCE, WRIST_SOURCE):
                raise ValueError(f"{src}/{group}: images are {sizes[0]} (main) and {sizes[1]} "
                                 f"(wrist); this policy expects {MAIN_SOURCE} and {WRIST_SOURCE} "
                                 "(wiser demos' defaults)")
            out["main"].append(area_downsample(inflater.read(g["main_rgb"]), main_size))
            out["wrist"].append(area_downsample(inflater.read(wrist), wrist_size))
            out["state"].append(g["joint_positions"][()].astype(np.float32))
            out["actions"].append(g["actions"][()].astype(np.float32))
            a = g.attrs
            meta.append({"group": group, "task_id": str(a["task_id"]), "episode": int(a["episode"]),
                         "instruction": str(a["instruction"]), "frames": int(g["actions"].shape[0]),
                         "outcome": str(a["outcome"])})
    arrays = {k: np.stack(v) for k, v in out.items()}
    tmp = dst + ".partial.npz"
    np.savez(tmp, meta=np.array(json.dumps(meta)), **arrays)
    os.replace(tmp, dst)
    return os.path.basename(src), len(meta)


def prepare(demos_dir, cache_dir, main_size, wrist_size, jobs=2):
    """Make (or check and reuse) the cache of the train split at the given image sizes.

    Returns the cache description (cache.json's content). Raises ValueError if `cache_dir` holds a
    cache of other demonstrations or sizes (delete it or pick another folder).
    """
    _, files = read_index(demos_dir, "train")
    digest = source_digest(demos_dir, files)
    want = {"format": CACHE_FORMAT, "source_digest": digest, "main_size": list(main_size),
            "wrist_size": list(wrist_size), "files": sorted(e["file"] for e in files)}
    os.makedirs(cache_dir, exist_ok=True)
    info_path = os.path.join(cache_dir, "cache.json")
    if os.path.exists(info_path):
        with open(info_path) as f:
            have = json.load(f)
        same = {k: have.get(k) for k in want} == want
        if same and all(os.path.exists(os.path.join(cache_dir, _npz(n))) for n in want["files"]):
            return have
        if not same:
            diff = [k for k in want if have.get(k) != want[k]]
            raise ValueError(f"{cache_dir}: holds a cache of other demonstrations or sizes "
                             f"(differs in {', '.join(diff)}); delete it or choose another --cache")
    todo = [(os.path.join(demos_dir, n), os.path.join(cache_dir, _npz(n)), tuple(main_size),
             tuple(wrist_size)) for n in want["files"]
            if not os.path.exists(os.path.join(cache_dir, _npz(n)))]
    start = time.monotonic()
    print(f"data: reducing {len(todo)} of {len(want['files'])} files to main {main_size[0]}x"
          f"{main_size[1]}, wrist {wrist_size[0]}x{wrist_size[1]} in {cache_dir}",
          file=sys.stderr, flush=True)
    with multiprocessing.get_context("fork").Pool(max(1, min(jobs, len(todo) or 1))) as pool:
        for i, (name, n) in enumerate(pool.imap_unordered(_reduce_file, todo), 1):
            print(f"data: {i}/{len(todo)} {name} ({n} trajectories, "
                  f"{time.monotonic() - start:.0f} s)", file=sys.stderr, flush=True)
    want["prepare_s"] = round(time.monotonic() - start, 1)
    tmp = info_path + ".partial"
    with open(tmp, "w") as f:
        json.dump(want, f, indent=2, sort_keys=True)
    os.replace(tmp, info_path)
    return want


def _npz(h5_name):
    return os.path.splitext(h5_name)[0] + ".npz"


class Demonstrations:
    """All cached trajectories in memory: images uint8, states and actions float32, per trajectory
    its instruction, task id and episode. `select` keeps a subset (by category and episode)."""

    def __init__(self, cache_dir):
        with open(os.path.join(cache_dir, "cache.json")) as f:
            self.info = json.load(f)
        paths = [os.path.join(cache_dir, _npz(name)) for name in self.info["files"]]
        self.meta, counts = [], []
        for path in paths:
            with np.load(path) as z:
                meta = json.loads(str(z["meta"]))
            self.meta.extend(meta)
            counts.append(len(meta))
        frames = {m["frames"] for m in self.meta}
        if len(frames) != 1:
            raise ValueError(f"{cache_dir}: trajectories of different lengths {sorted(frames)}")
        self.frames = frames.pop()
        # Filled file by file into arrays allocated once: the full split is several GB.
        n = len(self.meta)
        self.main = self.wrist = self.state = self.actions = None
        row = 0
        for path, count in zip(paths, counts):
            with np.load(path) as z:
                for key in ("main", "wrist", "state", "actions"):
                    part = z[key]
                    if getattr(self, key) is None:
                        setattr(self, key, np.empty((n,) + part.shape[1:], part.dtype))
                    getattr(self, key)[row:row + count] = part
            row += count

    def trajectories(self, categories=None, exclude_categories=(), episodes=None,
                     exclude_episodes=()):
        """Indices of the trajectories that match (None = any)."""
        keep = []
        for i, m in enumerate(self.meta):
            category = m["task_id"].split("/")[1]
            if categories is not None and category not in categories:
                continue
            if category in exclude_categories or m["episode"] in exclude_episodes:
                continue
            if episodes is not None and m["episode"] not in episodes:
                continue
            keep.append(i)
        return np.array(keep, np.int64)

    def categories(self):
        return sorted({m["task_id"].split("/")[1] for m in self.meta})
