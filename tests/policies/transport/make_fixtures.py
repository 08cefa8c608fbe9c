#!/usr/bin/python3
"""Writes msgpack fixtures the way openpi's Python side packs them.

Run with Debian's /usr/bin/python3 (python3-msgpack, python3-numpy):
    make_fixtures.py OUT_DIR

The numpy hook follows the layout of docs/policies.md ("Wire format"): arrays
become maps with BIN keys b"__ndarray__", b"data", b"dtype", b"shape" (in that
order), numpy scalars become b"__npgeneric__" maps. transport_test decodes these
files and checks the values below; keep both sides in sync.
"""

import os
import sys

import msgpack
import numpy as np


def pack_numpy(obj):
    if isinstance(obj, np.ndarray):
        return {
            b"__ndarray__": True,
            b"data": obj.tobytes(order="C"),
            b"dtype": obj.dtype.str,
            b"shape": obj.shape,
        }
    if isinstance(obj, np.generic):
        return {b"__npgeneric__": True, b"data": obj.item(), b"dtype": obj.dtype.str}
    raise TypeError(f"cannot pack {type(obj)}")


def packb(obj):
    return msgpack.packb(obj, default=pack_numpy, use_bin_type=True)


def fixtures():
    # A LIBERO-style observation: images are (i * 7) % 256 and (i * 3 + 1) % 256
    # over the flattened C-order index.
    image = (np.arange(4 * 6 * 3, dtype=np.int64) * 7 % 256).astype(np.uint8).reshape(4, 6, 3)
    wrist = (np.arange(4 * 6 * 3, dtype=np.int64) * 3 + 1) % 256
    wrist = wrist.astype(np.uint8).reshape(4, 6, 3)
    state = np.array([0.5, -1.25, 3.0, 0.0, 1e-3, -7.75, 100.0, 0.1], dtype=np.float32)
    yield "observation", {
        "observation/image": image,
        "observation/wrist_image": wrist,
        "observation/state": state,
        "prompt": "put the red cube in the bowl",
    }

    # A policy reply with nested maps and every plain type.
    actions = (np.arange(10 * 7, dtype=np.float64) / 8.0 - 2.0).reshape(10, 7)
    yield "reply", {
        "actions": actions,
        "policy_timing": {"infer_ms": 12.5, "steps": 3},
        "server_timing": {"infer_ms": 13.75},
        "meta": {
            "name": "pi0",
            "version": [1, 2, 3],
            "ok": True,
            "missing": None,
            "negative": -5,
            "big": 2**40,
            "whole": 2.0,
            "huge": 2**64 - 1,
            "min": -(2**63),
            "blob": b"\x00\x01\xff",
            "empty_map": {},
            "empty_list": [],
            "unicode": "caf\u00e9 \u2713",
        },
    }

    # numpy scalars: data is the Python value, dtype the numpy spelling.
    yield "scalars", {
        "count": np.int64(7),
        "small": np.uint8(200),
        "score": np.float32(0.5),
        "flag": np.bool_(True),
    }

    # One small array per supported dtype.
    yield "dtypes", {
        "b1": np.array([True, False, True]),
        "u1": np.array([0, 255], dtype=np.uint8),
        "i1": np.array([-128, 127], dtype=np.int8),
        "u2": np.array([0, 65535], dtype=np.uint16),
        "i2": np.array([-32768, 32767], dtype=np.int16),
        "u4": np.array([0, 4294967295], dtype=np.uint32),
        "i4": np.array([-2147483648, 2147483647], dtype=np.int32),
        "u8": np.array([0, 2**53], dtype=np.uint64),
        "i8": np.array([-(2**53), 2**53], dtype=np.int64),
        "f2": np.array([1.5, -2.0, 65504.0, 2.0**-24], dtype=np.float16),
        "f4": np.array([0.25, -3.5], dtype=np.float32),
        "f8": np.array([0.1, -1e300], dtype=np.float64),
        "scalar0d": np.array(4.5, dtype=np.float64),
        "empty": np.zeros((0, 3), dtype=np.float32),
    }

    # The example of docs/policies.md ("Wire format"): {"a": float32[2]}.
    yield "doc_example", {"a": np.array([1.0, 2.0], dtype=np.float32)}


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: make_fixtures.py OUT_DIR")
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    for name, obj in fixtures():
        path = os.path.join(out, name + ".msgpack")
        with open(path + ".tmp", "wb") as f:
            f.write(packb(obj))
        os.replace(path + ".tmp", path)
    print(f"make_fixtures: wrote {len(list(fixtures()))} fixtures to {out} "
          f"(msgpack {msgpack.version}, numpy {np.__version__})")


if __name__ == "__main__":
    main()
