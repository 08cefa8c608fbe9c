#!/usr/bin/python3
"""Decodes the document transport_test wrote with our Pack, the way openpi's
Python client would (BIN-keyed __ndarray__ maps become numpy arrays), and checks
every value. Run with /usr/bin/python3:
    check_cpp_output.py FIXTURE_DIR
Keep the expected values in sync with PythonInteropTest in python_fixtures_test.cc.
"""

import os
import sys

import msgpack
import numpy as np


def unpack_numpy(obj):
    if b"__ndarray__" in obj:
        return np.ndarray(buffer=obj[b"data"], dtype=np.dtype(obj[b"dtype"]), shape=obj[b"shape"])
    if b"__npgeneric__" in obj:
        return np.dtype(obj[b"dtype"]).type(obj[b"data"])
    return obj


def fail(message):
    sys.exit("check_cpp_output: " + message)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: check_cpp_output.py FIXTURE_DIR")
    path = os.path.join(sys.argv[1], "cpp_output.msgpack")
    with open(path, "rb") as f:
        doc = msgpack.unpackb(f.read(), object_hook=unpack_numpy, raw=False)

    expected_keys = ["observation/image", "observation/state", "prompt", "steps", "nested"]
    if list(doc.keys()) != expected_keys:
        fail(f"keys {list(doc.keys())} != {expected_keys}")

    image = doc["observation/image"]
    want_image = (np.arange(2 * 3 * 3) * 11 % 256).astype(np.uint8).reshape(2, 3, 3)
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.shape != (2, 3, 3):
        fail(f"observation/image is {type(image)} {getattr(image, 'dtype', None)} "
             f"{getattr(image, 'shape', None)}, want uint8 (2, 3, 3)")
    if not np.array_equal(image, want_image):
        fail(f"observation/image values {image.ravel().tolist()}")

    state = doc["observation/state"]
    want_state = np.array([0.5, -1.25, 3.0], dtype=np.float32)
    if state.dtype != np.float32 or not np.array_equal(state, want_state):
        fail(f"observation/state {state!r}")

    if doc["prompt"] != "stack the blocks":
        fail(f"prompt {doc['prompt']!r}")
    if doc["steps"] != 42 or type(doc["steps"]) is not int:
        fail(f"steps {doc['steps']!r}")
    nested = doc["nested"]
    want_nested = {"flag": False, "none": None, "f64": 0.1, "list": [1, -2, "x"], "bytes": b"\x00\xfe"}
    if nested != want_nested:
        fail(f"nested {nested!r} != {want_nested!r}")
    print(f"check_cpp_output: {path} decodes as expected")


if __name__ == "__main__":
    main()
