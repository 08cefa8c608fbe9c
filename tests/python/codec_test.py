#!/usr/bin/python3
"""Unit tests of the msgpack/numpy codec in policies/python/wiser_policy.py (openpi's convention).

usage: codec_test.py [WISER_BINARY WORK_DIR]   (both ignored: the codec needs neither)
"""
import os
import struct
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import msgpack  # noqa: E402
import numpy as np  # noqa: E402

import wiser_policy  # noqa: E402
from test_support import Checks  # noqa: E402
from wiser_policy import packb, unpackb  # noqa: E402

check = Checks()


def bin8(text):
    """msgpack bin 8 of an ASCII key."""
    return bytes([0xC4, len(text)]) + text.encode()


def byte_example_from_policy_protocols():
    # {"a": float32[2]}: 81 a1 61 84 c4 0b "__ndarray__" c3 c4 04 "data" c4 08 <8 bytes>
    #                    c4 05 "dtype" a3 "<f4" c4 05 "shape" 91 02
    values = np.array([1.5, -2.25], dtype=np.float32)
    expected = (b"\x81\xa1a\x84" + bin8("__ndarray__") + b"\xc3" +
                bin8("data") + b"\xc4\x08" + struct.pack("<2f", 1.5, -2.25) +
                bin8("dtype") + b"\xa3<f4" + bin8("shape") + b"\x91\x02")
    check(packb({"a": values}) == expected, "byte example: packb writes exactly these bytes",
          packb({"a": values}).hex())
    decoded = unpackb(expected)
    check(list(decoded) == ["a"] and decoded["a"].dtype == np.float32
          and decoded["a"].tolist() == [1.5, -2.25], "byte example: unpackb reads it back",
          repr(decoded))


def array_round_trips():
    rng = np.random.default_rng(7)
    arrays = [
        rng.integers(0, 256, (224, 448, 3), dtype=np.uint8),
        rng.standard_normal((20, 8)).astype(np.float32),
        rng.standard_normal((20, 8)),
        rng.integers(0, 65535, (4, 5), dtype=np.uint16),
        rng.integers(-9, 9, (3,), dtype=np.int64),
        np.array([True, False, True]),
        np.array(3.5),                        # 0-d
        np.zeros((0, 8), np.float32),         # empty
        np.arange(12.0).reshape(3, 4).T,      # not C-contiguous
        np.arange(4, dtype=">f4"),            # big-endian keeps its byte order
    ]
    for array in arrays:
        back = unpackb(packb({"x": array}))["x"]
        check(isinstance(back, np.ndarray) and back.dtype == array.dtype
              and back.shape == array.shape and np.array_equal(back, array)
              and back.flags.writeable,
              f"round trip of {array.dtype.str} {array.shape}: equal, writeable",
              f"got {type(back).__name__} {getattr(back, 'dtype', None)} {getattr(back, 'shape', None)}")


def dtype_strings_on_the_wire():
    for dtype, text in [(np.float32, "<f4"), (np.float64, "<f8"), (np.uint8, "|u1"),
                        (np.uint16, "<u2"), (np.bool_, "|b1")]:
        raw = msgpack.unpackb(packb(np.zeros(2, dtype)), raw=False)
        check(raw[b"dtype"] == text and raw[b"shape"] == [2] and raw[b"__ndarray__"] is True,
              f"{text} on the wire: dtype, shape and the __ndarray__ marker", repr(raw))


def numpy_scalars():
    for value in [np.int64(-3), np.float32(1.25), np.uint8(200), np.bool_(True)]:
        back = unpackb(packb(value))
        raw = msgpack.unpackb(packb(value), raw=False)
        check(type(back) is type(value) and back == value and raw[b"__npgeneric__"] is True,
              f"numpy scalar {value.dtype.str}: same type and value, __npgeneric__ marker",
              f"{back!r} ({type(back).__name__}); {raw!r}")
    # np.float64 subclasses float: it travels as a plain msgpack float.
    check(packb(np.float64(0.5)) == msgpack.packb(0.5), "np.float64 travels as a plain float")


def nested_python_values():
    doc = {"prompt": "pick", "wiser/step": 20, "ok": True, "none": None, "blob": b"\x00\x01",
           "list": [1, 2.5, "x", {"y": np.ones(2, np.float32)}], "tuple": (1, 2)}
    back = unpackb(packb(doc))
    check(back["prompt"] == "pick" and back["wiser/step"] == 20 and back["blob"] == b"\x00\x01"
          and back["tuple"] == [1, 2] and back["list"][:3] == [1, 2.5, "x"]
          and np.array_equal(back["list"][3]["y"], np.ones(2, np.float32)),
          "nested Python values round-trip (a tuple as a list)", repr(back))


def str_keyed_map_is_not_an_array():
    # The same map with msgpack STR keys stays a plain dict, as in openpi's client.
    doc = {"__ndarray__": True, "data": b"\x00" * 8, "dtype": "<f4", "shape": [2]}
    back = unpackb(msgpack.packb({"actions": doc}, use_bin_type=True))
    check(back["actions"] == doc, "a str-keyed __ndarray__ map stays a dict", repr(back))
    scalar = {"__npgeneric__": True, "data": 1, "dtype": "<i8"}
    check(unpackb(msgpack.packb(scalar, use_bin_type=True)) == scalar,
          "a str-keyed __npgeneric__ map stays a dict")


def decodes_what_plain_msgpack_writes():
    # A fixture written without wiser_policy, as a C++ encoder would.
    data = np.arange(6, dtype=np.uint16).tobytes()
    doc = {"observation/segmentation": {b"__ndarray__": True, b"data": data, b"dtype": "<u2",
                                        b"shape": [2, 3]}}
    back = unpackb(msgpack.packb(doc, use_bin_type=True))["observation/segmentation"]
    check(np.array_equal(back, np.arange(6, dtype=np.uint16).reshape(2, 3)),
          "decodes an array that plain msgpack wrote", repr(back))


def errors():
    check.raises(TypeError, lambda: packb(np.array([object()])), "packb: an object array is refused")
    check.raises(TypeError, lambda: packb({"x": object()}), "packb: an object is refused")
    whole = packb({"actions": np.zeros((20, 8), np.float32)})
    check.raises(ValueError, lambda: unpackb(whole[:-3]), "unpackb: a truncated message is refused")
    check.raises(ValueError, lambda: unpackb(whole + b"\x01"), "unpackb: trailing bytes are refused")
    bad = {b"__ndarray__": True, b"data": b"\x00" * 7, b"dtype": "<f4", b"shape": [2]}
    check.raises(ValueError, lambda: unpackb(msgpack.packb(bad, use_bin_type=True)),
                 "unpackb: too few data bytes, named", "needs 8 bytes, got 7")


def check_reply_reason_codes():
    ok = np.zeros((20, 8), np.float32)
    check(wiser_policy.check_reply({"actions": ok}) is ok, "check_reply returns valid actions as is")
    nan = ok.copy()
    nan[3, 2] = np.nan
    cases = [({}, "missing_actions", ""),
             ({"actions": ok.astype(np.int64)}, "bad_dtype", "<i8"),
             ({"actions": ok.tolist()}, "bad_dtype", "list"),
             ({"actions": np.zeros((20, 7))}, "bad_shape", "expected (H, 8), got (20, 7)"),
             ({"actions": np.zeros((0, 8))}, "empty_chunk", ""),
             ({"actions": nan}, "non_finite_action", "row 3")]
    for reply, reason, detail in cases:
        error = check.raises(wiser_policy.ReplyError,
                             lambda: wiser_policy.check_reply(unpackb(packb(reply))),
                             f"check_reply: {reason} raises ReplyError")
        if error is not None:
            check(error.reason == reason and detail in error.detail,
                  f"check_reply: reason {reason}, detail names {detail!r}",
                  f"{error.reason}: {error.detail}")


if __name__ == "__main__":
    for case in (byte_example_from_policy_protocols, array_round_trips, dtype_strings_on_the_wire,
                 numpy_scalars, nested_python_values, str_keyed_map_is_not_an_array,
                 decodes_what_plain_msgpack_writes, errors, check_reply_reason_codes):
        case()
    check.finish()
