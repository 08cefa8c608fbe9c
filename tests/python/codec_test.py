#!/usr/bin/python3
"""Unit tests of the msgpack/numpy codec in policies/python/wiser_policy.py (openpi's convention).

usage: codec_test.py [WISER_BINARY WORK_DIR]   (both ignored: the codec needs neither)
"""
import os
import struct
import sys
import unittest

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "policies",
                                "python"))
import msgpack  # noqa: E402
import numpy as np  # noqa: E402

import wiser_policy  # noqa: E402
from wiser_policy import packb, unpackb  # noqa: E402


def bin8(text):
    """msgpack bin 8 of an ASCII key."""
    return bytes([0xC4, len(text)]) + text.encode()


class CodecTest(unittest.TestCase):
    def test_byte_example_from_policy_protocols(self):
        # {"a": float32[2]}: 81 a1 61 84 c4 0b "__ndarray__" c3 c4 04 "data" c4 08 <8 bytes>
        #                    c4 05 "dtype" a3 "<f4" c4 05 "shape" 91 02
        values = np.array([1.5, -2.25], dtype=np.float32)
        expected = (b"\x81\xa1a\x84" + bin8("__ndarray__") + b"\xc3" +
                    bin8("data") + b"\xc4\x08" + struct.pack("<2f", 1.5, -2.25) +
                    bin8("dtype") + b"\xa3<f4" + bin8("shape") + b"\x91\x02")
        self.assertEqual(packb({"a": values}), expected)
        decoded = unpackb(expected)
        self.assertEqual(list(decoded), ["a"])
        self.assertEqual(decoded["a"].dtype, np.float32)
        self.assertEqual(decoded["a"].tolist(), [1.5, -2.25])

    def test_array_round_trips(self):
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
            with self.subTest(dtype=array.dtype.str, shape=array.shape):
                back = unpackb(packb({"x": array}))["x"]
                self.assertIsInstance(back, np.ndarray)
                self.assertEqual(back.dtype, array.dtype)
                self.assertEqual(back.shape, array.shape)
                np.testing.assert_array_equal(back, array)
                self.assertTrue(back.flags.writeable)

    def test_dtype_strings_on_the_wire(self):
        for dtype, text in [(np.float32, "<f4"), (np.float64, "<f8"), (np.uint8, "|u1"),
                            (np.uint16, "<u2"), (np.bool_, "|b1")]:
            raw = msgpack.unpackb(packb(np.zeros(2, dtype)), raw=False)
            self.assertEqual(raw[b"dtype"], text)
            self.assertEqual(raw[b"shape"], [2])
            self.assertIs(raw[b"__ndarray__"], True)

    def test_numpy_scalars(self):
        for value in [np.int64(-3), np.float32(1.25), np.uint8(200), np.bool_(True)]:
            with self.subTest(dtype=value.dtype.str):
                back = unpackb(packb(value))
                self.assertIs(type(back), type(value))
                self.assertEqual(back, value)
                raw = msgpack.unpackb(packb(value), raw=False)
                self.assertIs(raw[b"__npgeneric__"], True)
        # np.float64 subclasses float: it travels as a plain msgpack float.
        self.assertEqual(packb(np.float64(0.5)), msgpack.packb(0.5))

    def test_nested_python_values(self):
        doc = {"prompt": "pick", "wiser/step": 20, "ok": True, "none": None, "blob": b"\x00\x01",
               "list": [1, 2.5, "x", {"y": np.ones(2, np.float32)}], "tuple": (1, 2)}
        back = unpackb(packb(doc))
        self.assertEqual(back["prompt"], "pick")
        self.assertEqual(back["wiser/step"], 20)
        self.assertEqual(back["blob"], b"\x00\x01")
        self.assertEqual(back["tuple"], [1, 2])
        self.assertEqual(back["list"][:3], [1, 2.5, "x"])
        np.testing.assert_array_equal(back["list"][3]["y"], np.ones(2, np.float32))

    def test_str_keyed_map_is_not_an_array(self):
        # The same map with msgpack STR keys stays a plain dict, as in openpi's client.
        doc = {"__ndarray__": True, "data": b"\x00" * 8, "dtype": "<f4", "shape": [2]}
        back = unpackb(msgpack.packb({"actions": doc}, use_bin_type=True))
        self.assertEqual(back["actions"], doc)
        scalar = {"__npgeneric__": True, "data": 1, "dtype": "<i8"}
        self.assertEqual(unpackb(msgpack.packb(scalar, use_bin_type=True)), scalar)

    def test_decodes_what_plain_msgpack_writes(self):
        # A fixture written without wiser_policy, as a C++ encoder would.
        data = np.arange(6, dtype=np.uint16).tobytes()
        doc = {"observation/segmentation": {b"__ndarray__": True, b"data": data, b"dtype": "<u2",
                                            b"shape": [2, 3]}}
        back = unpackb(msgpack.packb(doc, use_bin_type=True))["observation/segmentation"]
        np.testing.assert_array_equal(back, np.arange(6, dtype=np.uint16).reshape(2, 3))

    def test_errors(self):
        with self.assertRaises(TypeError):
            packb(np.array([object()]))
        with self.assertRaises(TypeError):
            packb({"x": object()})
        whole = packb({"actions": np.zeros((20, 8), np.float32)})
        with self.assertRaises(ValueError):
            unpackb(whole[:-3])                    # truncated
        with self.assertRaises(ValueError):
            unpackb(whole + b"\x01")               # trailing bytes
        bad = {b"__ndarray__": True, b"data": b"\x00" * 7, b"dtype": "<f4", b"shape": [2]}
        with self.assertRaisesRegex(ValueError, "needs 8 bytes, got 7"):
            unpackb(msgpack.packb(bad, use_bin_type=True))

    def test_check_reply_reason_codes(self):
        ok = np.zeros((20, 8), np.float32)
        self.assertIs(wiser_policy.check_reply({"actions": ok}), ok)
        nan = ok.copy()
        nan[3, 2] = np.nan
        cases = [({}, "missing_actions", ""),
                 ({"actions": ok.astype(np.int64)}, "bad_dtype", "<i8"),
                 ({"actions": ok.tolist()}, "bad_dtype", "list"),
                 ({"actions": np.zeros((20, 7))}, "bad_shape", "expected (H, 8), got (20, 7)"),
                 ({"actions": np.zeros((0, 8))}, "empty_chunk", ""),
                 ({"actions": nan}, "non_finite_action", "row 3")]
        for reply, reason, detail in cases:
            with self.subTest(reason=reason):
                with self.assertRaises(wiser_policy.ReplyError) as caught:
                    wiser_policy.check_reply(unpackb(packb(reply)))
                self.assertEqual(caught.exception.reason, reason)
                self.assertIn(detail, caught.exception.detail)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])
