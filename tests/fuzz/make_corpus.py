#!/usr/bin/python3
"""Writes the seed corpus of the fuzz targets into corpus/<target>/ (committed).

The msgpack and numpy seeds are packed by the real Python msgpack the way openpi's and wiser's Python
peers pack them; the HTTP and WebSocket seeds are byte streams as clients and servers send them; the
catalog seeds are a small valid catalog and edits of it; the asset-pack seeds are configs in the
original layout. Re-run after changing a format; libFuzzer grows its own corpus from these.

usage: make_corpus.py [CORPUS_DIR]   (default: corpus/ beside this file)
"""
import json
import os
import shutil
import struct
import sys

import msgpack
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "corpus")


def write(target, name, data):
    folder = os.path.join(out, target)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def nd(array):
    """An array the openpi way: a map with bin keys."""
    array = np.ascontiguousarray(array)
    return {b"__ndarray__": True, b"data": array.tobytes(), b"dtype": array.dtype.str,
            b"shape": list(array.shape)}


def npgeneric(value):
    return {b"__npgeneric__": True, b"data": value.item(), b"dtype": value.dtype.str}


def pack(obj):
    return msgpack.packb(obj, use_bin_type=True)


# ---- msgpack and ndarray -------------------------------------------------------------------------
rng = np.random.default_rng(0)  # seeds only; any fixed values would do
documents = {
    "empty_map": {},
    "metadata": {"replan_steps": 10, "needs_wrist_camera": False,
                 "wiser/observations": ["depth", "tcp_pose"], "wiser/episode_events": True},
    "scalars": [None, True, False, 0, 1, -1, 127, 128, -33, 255, 256, 65535, 65536, 2**32, -2**63,
                2**64 - 1, 1.5, -0.0, float("inf"), "", "str", b"", b"bin", "x" * 40, "y" * 300],
    "nested": {"a": [{"b": [[[]]]}, {"c": {"d": [1, 2, {"e": None}]}}]},
    "reply": {"actions": nd(rng.standard_normal((20, 8)).astype("<f4")),
              "policy_timing": {"infer_ms": 12.5}},
    "reply_f8": {"actions": nd(np.zeros((1, 8), "<f8"))},
    "bad_shape": {"actions": nd(np.zeros((20, 7), "<f4"))},
    "observation": {"observation/image": nd(np.zeros((8, 16, 3), "|u1")),
                    "observation/state": nd(np.zeros(9, "<f4")), "prompt": "Pick up the cube",
                    "wiser/step": 0, "endpoint": "infer"},
    "npgeneric": [npgeneric(np.float32(1.5)), npgeneric(np.int64(-3)), npgeneric(np.bool_(True)),
                  npgeneric(np.uint8(7)), npgeneric(np.float64(2.25))],
}
for dtype in ["|b1", "|u1", "|i1", "<u2", "<i2", "<u4", "<i4", "<u8", "<i8", "<f2", "<f4", "<f8"]:
    documents["dtype_" + dtype[1:]] = nd(np.arange(6).reshape(2, 3).astype(dtype))
documents["zero_d"] = nd(np.array(3.0, "<f4"))
documents["empty_dim"] = nd(np.zeros((0, 8), "<f4"))
documents["str_keys"] = {"__ndarray__": True, "data": b"\0" * 8, "dtype": "<f4", "shape": [2]}
for name, doc in documents.items():
    write("msgpack", name, pack(doc))
    write("ndarray", name, pack(doc))
# Wire oddities: ext types, the reserved byte, truncation, trailing bytes, long headers.
raw = {
    "ext": b"\xd4\x01\x00", "reserved": b"\xc1", "truncated_str": b"\xda\x00\x10abc",
    "trailing": b"\x80\x80", "map32": b"\xdf\x00\x00\x00\x01\xa1a\xc0",
    "array32_huge": b"\xdd\xff\xff\xff\xff", "float32": b"\xca\x3f\xc0\x00\x00",
    "doc_example": bytes.fromhex("81a16184c40b5f5f6e6461727261795f5fc3c40464617461c408") +
    struct.pack("<2f", 1.0, 2.0) + bytes.fromhex("c40564747970650a33") + b"<f4" +
    bytes.fromhex("c40573686170659102"),
}
# The byte example of docs/policies.md ("Wire format"), built exactly.
raw["doc_example"] = (b"\x81\xa1a\x84\xc4\x0b__ndarray__\xc3\xc4\x04data\xc4\x08" +
                      struct.pack("<2f", 1.0, 2.0) + b"\xc4\x05dtype\xa3<f4\xc4\x05shape\x91\x02")
for name, data in raw.items():
    write("msgpack", name, data)
    write("ndarray", name, data)


# ---- WebSocket frames ----------------------------------------------------------------------------
def frame(opcode, payload, masked, fin=True):
    head = bytes([(0x80 if fin else 0) | opcode])
    n = len(payload)
    bit = 0x80 if masked else 0
    if n < 126:
        head += bytes([bit | n])
    elif n < 65536:
        head += bytes([bit | 126]) + struct.pack(">H", n)
    else:
        head += bytes([bit | 127]) + struct.pack(">Q", n)
    if masked:
        key = b"\x12\x34\x56\x78"
        payload = bytes(b ^ key[i % 4] for i, b in enumerate(payload))
        head += key
    return head + payload


def close_payload(code, reason=b""):
    return struct.pack(">H", code) + reason


UPGRADE = ("GET / HTTP/1.1\r\nHost: 127.0.0.1:8765\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
           "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
           "User-Agent: Python/3.11 websockets/10.4\r\n")
metadata = pack(documents["metadata"])
reply = pack(documents["reply"])
for masked_name, token_header in [("no_token", ""), ("token", "Authorization: Bearer fuzz-token\r\n"),
                                  ("wrong_token", "Authorization: Bearer nope\r\n"),
                                  ("basic", "Authorization: Basic Zm9vOmJhcg==\r\n")]:
    request = UPGRADE + token_header + "\r\n"
    write("ws_server", "upgrade_" + masked_name, request)
    write("ws_server", "dial_in_" + masked_name,
          request.encode() + frame(2, metadata, True) + frame(2, reply, True) +
          frame(8, close_payload(1000), True))
request = (UPGRADE + "Authorization: Bearer fuzz-token\r\n\r\n").encode()
write("ws_server", "fragmented", request + frame(2, metadata[:5], True, fin=False) +
      frame(0, metadata[5:], True))
write("ws_server", "ping_text_close", request + frame(9, b"hi", True) + frame(1, b"Traceback", True) +
      frame(8, close_payload(1011, b"boom"), True))
write("ws_server", "unmasked", request + frame(2, metadata, False))
write("ws_server", "huge_length", request + b"\x82\xff\x00\x00\x01\x00\x00\x00\x00\x00\x01\x02\x03\x04")
write("ws_server", "health", "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
write("ws_server", "head_health", "HEAD /health?x=1 HTTP/1.1\r\nHost: x\r\n\r\n")
write("ws_server", "plain_get", "GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
write("ws_server", "post", "POST /infer HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\n\r\n{}")
write("ws_server", "tls_hello", b"\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03" + bytes(64))
write("ws_server", "http10", "GET / HTTP/1.0\r\nUpgrade: websocket\r\nConnection: upgrade\r\n\r\n")

RESPONSE = ("HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            "Sec-WebSocket-Accept: @ACCEPT@\r\nServer: Python/3.11 websockets/10.4\r\n\r\n").encode()
write("ws_client", "openpi_session", RESPONSE + frame(2, pack({}), False) + frame(2, reply, False) +
      frame(8, close_payload(1000), False))
write("ws_client", "server_error", RESPONSE + frame(2, metadata, False) +
      frame(1, b"Traceback (most recent call last):\n  ValueError: boom", False) +
      frame(8, close_payload(1011, b"internal error"), False))
write("ws_client", "fragmented_ping", RESPONSE + frame(2, reply[:7], False, fin=False) +
      frame(9, b"", False) + frame(0, reply[7:], False))
write("ws_client", "masked_from_server", RESPONSE + frame(2, metadata, True))
write("ws_client", "declined_404", "HTTP/1.1 404 Not Found\r\nContent-Length: 9\r\n\r\nnot found")
write("ws_client", "declined_401", "HTTP/1.1 401 Unauthorized\r\nWWW-Authenticate: Bearer\r\n"
      "Content-Length: 0\r\n\r\n")
write("ws_client", "wrong_accept", RESPONSE.replace(b"@ACCEPT@", b"AAAAAAAAAAAAAAAAAAAAAAAAAAA=") +
      frame(2, metadata, False))

# ---- HTTP answers of the scoring servers --------------------------------------------------------
body = json.dumps({"data": [{"embedding": [0.1, -0.2, 0.3], "index": 0}], "model": "m"})
write("http_response", "json", f"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\n"
      f"Content-Length: {len(body)}\r\n\r\n{body}")
write("http_response", "chunked", "HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n"
      "5\r\nhello\r\n6;ext=1\r\n world\r\n0\r\nTrailer: x\r\n\r\n")
write("http_response", "eof_body", "HTTP/1.0 200 OK\r\nContent-Type: text/plain\r\n\r\nuntil eof")
write("http_response", "error_500", "HTTP/1.1 500 Internal Server Error\r\nContent-Length: 5\r\n"
      "Connection: close\r\n\r\noops!")
write("http_response", "too_large", "HTTP/1.1 200 OK\r\nContent-Length: 99999999\r\n\r\nabc")
write("http_response", "no_content", "HTTP/1.1 204 No Content\r\n\r\n")
write("http_response", "keep_alive_two", "HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\nokHTTP/1.1 200 OK"
      "\r\n\r\n")
write("http_response", "garbage", b"\x00\xffHTTP/9.9 abc\r\n\r\n")

# ---- catalog -------------------------------------------------------------------------------------
with open(os.path.join(ROOT, "tasks", "catalog.json")) as f:
    catalog = json.load(f)
write("catalog", "bundled", json.dumps(catalog, separators=(",", ":")))
# Small ones reach the per-category checks with inputs the fuzzer mutates quickly.
one = dict(catalog, categories=catalog["categories"][:1])
write("catalog", "one_category", json.dumps(one, indent=1))
for key in ["schema_version", "colours", "positional_phrases"]:
    edited = dict(one)
    del edited[key]
    write("catalog", "one_without_" + key, json.dumps(edited))
first = catalog["categories"][0]
wrong = dict(one, categories=[dict(first, train=dict(first["train"], cubes=["red", "red"]))])
write("catalog", "one_repeated_cube", json.dumps(wrong))
# One category on its own: the harness puts it into the bundled catalog in place of its namesake.
for category in catalog["categories"][:4]:
    write("catalog", "category_" + category["name"], json.dumps(category, indent=1))
country = catalog["categories"][0]
broken = dict(country, test=dict(country["test"], tasks=country["test"]["tasks"][:5]))
write("catalog", "category_too_few_tasks", json.dumps(broken))
broken = dict(country, train=dict(country["train"], pictures=country["train"]["pictures"][:2]))
write("catalog", "category_two_pictures", json.dumps(broken))
write("catalog", "not_an_object", "[1, 2, 3]")
write("catalog", "empty_object", "{}")

# ---- asset pack ----------------------------------------------------------------------------------
pairs = [["blue cube", "the picture of a cat"], ["the cube at the left end", "a pet that purrs"],
         ["blue cube", "the picture of a fox"], ["the cube right of the blue cube", "a loyal pet"],
         ["red cube", "the picture of a dog"], ["the cube second from the left", "a sly animal"],
         ["yellow cube", "the picture of a cat"], ["the third cube", "a pet that purrs"],
         ["yellow cube", "the picture of a fox"], ["the cube at the right end", "a loyal pet"],
         ["green cube", "the picture of a dog"], ["the fourth cube", "a sly animal"]]


def section(split, colours, images, flow):
    lines = [f"{split}:"]
    lines.append("  cube_colors: [" + ", ".join(colours) + "]" if flow else "  cube_colors:")
    if not flow:
        lines += [f"    - {c}" for c in colours]
    if images:
        lines.append("  table_images:")
        lines += [f'    - path: "{p}"' for p in images]
    lines.append("  task_referring_expressions:")
    lines += [f'    - ["{a}", "{b}"]' for a, b in pairs]
    return "\n".join(lines) + "\n"


train_images = ["3_animal/train_cat.png", "images/3_animal/train_dog.png", "train_fox.png"]
test_images = ["3_animal/test_owl.png", "3_animal/test_bee.png", "3_animal/test_elk.jpg"]
full = ('name: "animal"\n' + section("train", ["blue", "red", "yellow", "green"], train_images, False) +
        section("test", ["cyan", "purple", "grey", "[0.5, 0.25, 1.0]"], test_images, True))
write("asset_pack", "with_table_images", full)
write("asset_pack", "sorted_pictures", "name: animal\n" +
      section("train", ["blue", "red", "yellow", "green"], None, True) +
      section("test", ["cyan", "purple", "grey", "orange"], None, False))
ref_exp = json.dumps({"train_cat": ["the picture of a cat", "a pet that purrs"],
                      "train_dog.png": {"literal": "the picture of a dog", "knowledge": "a loyal pet"},
                      "test_owl": ["an owl", "a night bird"]})
write("asset_pack", "with_ref_exp", full + "#---ref_exp.json---\n" + ref_exp)
write("asset_pack", "bad_indent", full.replace("    - blue\n", "    - blue\n   oops: 1\n"))
write("asset_pack", "anchors", "name: &n animal\ntrain: &t {cube_colors: [red]}\ntest: *t\n")
print(f"corpus written to {out}")
