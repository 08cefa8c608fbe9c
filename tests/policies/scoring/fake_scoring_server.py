#!/usr/bin/python3
"""A stand-in for the scoring servers, for scoring_test (stdlib only).

Speaks the two APIs wiser's HTTP scoring backends use:
  POST /v1/embeddings   OpenAI-compatible multimodal embeddings (as vLLM serves
                        Qwen3-VL-Embedding); answers a deterministic embedding.
  GET  /health, POST /score   the GWM scoring service; answers known scores.
and records every request so the test can check what the client sent:
  GET  /_requests       the records, a JSON list (not recorded itself).

Images in requests are not decoded; each is summarised from its PNG header
(IHDR width, height, bit depth, colour type) and its top-left pixel, which
equals the first raw bytes of the first row whatever the row filter (all PNG
predictors of the top-left pixel are 0).

Embeddings: the key of a request is its user text if it has one, otherwise
"rgb:R,G,B", the top-left pixel of its last image. --table maps keys to
vectors; other keys get a vector of --dim values derived from SHA-256(key).

Listens on 127.0.0.1 on a free port and prints the port as the first line of
stdout. Runs until killed.
"""

import argparse
import base64
import binascii
import hashlib
import json
import os
import struct
import sys
import threading
import time
import zlib
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

FAULTS = [
    "none",
    "status500",  # every POST answers 500 with a 600-byte body
    "bad-json",  # a 200 answer that is not JSON
    "missing-field",  # embeddings: data[0] without "embedding"
    "inf",  # embeddings: 1e999 (parses as infinity)
    "nan",  # embeddings: Python's NaN literal (not JSON)
    "zero",  # embeddings: all zeros
    "slow",  # POSTs wait --slow-s seconds before answering
    "drop-idle",  # close every connection after its answer, without saying so
    "close",  # answer "Connection: close" and close
    "unhealthy",  # GET /health answers 503
    "gwm-wrong-length",  # scores and softmax one short
    "gwm-bad-argmax",  # argmax at the lowest score
    "gwm-argmax-range",  # argmax = number of candidates
    "gwm-nonfinite",  # scores[0] = 1e999
    "gwm-missing",  # no "softmax"
    "gwm-bad-softmax",  # softmax not summing to 1
]

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
DATA_URL_PREFIX = "data:image/png;base64,"


def png_info(data):
    """What the PNG header says, plus the top-left pixel of 8-bit RGB images."""
    if data[:8] != PNG_SIGNATURE:
        return {"error": "no PNG signature"}
    pos, ihdr, idat = 8, None, b""
    while pos + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[pos : pos + 8])
        chunk = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            ihdr = chunk
        elif kind == b"IDAT":
            idat += chunk
        elif kind == b"IEND":
            break
        pos += 12 + length
    if ihdr is None or len(ihdr) < 10:
        return {"error": "no IHDR chunk"}
    width, height, bit_depth, color_type = struct.unpack(">IIBB", ihdr[:10])
    info = {"width": width, "height": height, "bit_depth": bit_depth, "color_type": color_type}
    if bit_depth == 8 and color_type == 2 and idat:
        first = zlib.decompressobj().decompress(idat, 4)  # filter byte + one pixel
        info["top_left"] = list(first[1:4])
    return info


def image_summary(url):
    if not url.startswith(DATA_URL_PREFIX):
        return {"bad_url": url[:100]}
    try:
        return {"png": png_info(base64.b64decode(url[len(DATA_URL_PREFIX) :], validate=True))}
    except (binascii.Error, ValueError) as e:
        return {"bad_base64": str(e)}


def summarize_embeddings(body):
    """The request with each image_url replaced by its summary."""
    out = dict(body)
    messages = []
    for message in body.get("messages", []):
        content = message.get("content")
        if isinstance(content, list):
            items = []
            for item in content:
                if isinstance(item, dict) and item.get("type") == "image_url":
                    items.append(dict({"type": "image_url"}, **image_summary(item.get("image_url", {}).get("url", ""))))
                else:
                    items.append(item)
            content = items
        messages.append(dict(message, content=content))
    out["messages"] = messages
    return out


def embedding_key(summary):
    user = [m for m in summary.get("messages", []) if m.get("role") == "user"]
    if not user or not isinstance(user[0].get("content"), list):
        return None
    items = user[0]["content"]
    texts = [i.get("text", "") for i in items if i.get("type") == "text"]
    if texts and texts[0]:
        return texts[0]
    images = [i for i in items if i.get("type") == "image_url"]
    if not images or "top_left" not in images[-1].get("png", {}):
        return None
    return "rgb:%d,%d,%d" % tuple(images[-1]["png"]["top_left"])


def hashed_vector(key, dim):
    digest = hashlib.sha256(key.encode()).digest()
    while len(digest) < dim:
        digest += hashlib.sha256(digest).digest()
    return [b / 255.0 - 0.5 for b in digest[:dim]]


class State:
    def __init__(self, args):
        self.args = args
        self.table = json.loads(args.table) if args.table else {}
        self.scores = [float(s) for s in args.scores.split(",")] if args.scores else None
        self.lock = threading.Lock()  # guards records, posts and embeddings_served
        self.records = []
        self.posts = 0
        self.embeddings_served = 0


class Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    state = None  # set in main()

    def log_message(self, format, *args):  # keep stderr quiet
        pass

    def send(self, status, payload, close=False):
        body = payload if isinstance(payload, bytes) else json.dumps(payload).encode()
        fault = self.state.args.fault
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        if close or fault == "close":
            self.send_header("Connection", "close")
        self.end_headers()
        self.wfile.write(body)
        self.wfile.flush()
        if close or fault in ("close", "drop-idle"):
            self.close_connection = True

    def record(self, body):
        with self.state.lock:
            self.state.records.append(
                {
                    "index": len(self.state.records),
                    "method": self.command,
                    "path": self.path,
                    "client_port": self.client_address[1],
                    "content_type": self.headers.get("Content-Type"),
                    "body": body,
                }
            )

    def do_GET(self):
        if self.path == "/_requests":
            with self.state.lock:
                records = list(self.state.records)
            self.send(200, records)
            return
        self.record(None)
        if self.path == "/health":
            if self.state.args.fault == "unhealthy":
                self.send(503, {"status": "loading"})
            else:
                self.send(200, {"status": "ok", "model": "fake-gwm"})
            return
        self.send(404, {"error": "no such path: " + self.path})

    def do_POST(self):
        length = int(self.headers.get("Content-Length", "0"))
        raw = self.rfile.read(length)
        try:
            body = json.loads(raw)
        except ValueError:
            self.record({"unparsed": raw[:200].decode("latin-1")})
            self.send(400, {"error": "request body is not JSON"})
            return
        if self.path == "/v1/embeddings":
            summary = summarize_embeddings(body)
        elif self.path == "/score":
            summary = dict(body)
            summary["rgb_png"] = png_info(base64.b64decode(body.get("rgb_png_b64", "")))
            summary.pop("rgb_png_b64", None)
        else:
            summary = body
        self.record(summary)

        args = self.state.args
        with self.state.lock:
            self.state.posts += 1
            post_index = self.state.posts
        if post_index <= args.fail_first:
            self.send(args.fail_status, b"fake failure %d" % post_index)
            return
        if args.fault == "slow":
            time.sleep(args.slow_s)
        if args.fault == "status500":
            self.send(500, b"internal error: " + b"x" * 600 + b" END")
            return
        if args.fault == "bad-json":
            self.send(200, b"{not json")
            return
        if self.path == "/v1/embeddings":
            self.answer_embeddings(summary)
        elif self.path == "/score":
            self.answer_score(body)
        else:
            self.send(404, {"error": "no such path: " + self.path})

    def answer_embeddings(self, summary):
        args = self.state.args
        key = embedding_key(summary)
        if key is None:
            self.send(400, {"error": "no user text and no decodable image"})
            return
        vector = self.state.table.get(key) or hashed_vector(key, args.dim)
        with self.state.lock:
            served = self.state.embeddings_served
            self.state.embeddings_served += 1
        if args.grow_dims_after >= 0 and served >= args.grow_dims_after:
            vector = vector + [0.5]
        if args.fault == "missing-field":
            self.send(200, {"data": [{"index": 0}], "model": summary.get("model")})
            return
        if args.fault == "zero":
            vector = [0.0] * len(vector)
        if args.fault == "inf":
            values = ",".join(["1e999"] + [repr(v) for v in vector[1:]])
            self.send(200, ('{"data": [{"embedding": [%s], "index": 0}]}' % values).encode())
            return
        if args.fault == "nan":
            vector = [float("nan")] + vector[1:]
        answer = {
            "object": "list",
            "data": [{"object": "embedding", "embedding": vector, "index": 0}],
            "model": summary.get("model"),
            "usage": {"prompt_tokens": 1, "total_tokens": 1},
        }
        self.send(200, json.dumps(answer).encode())  # NaN stays Python's literal

    def answer_score(self, body):
        args = self.state.args
        n = len(body.get("candidates", []))
        scores = list(self.state.scores) if self.state.scores else [float(i) / max(n, 1) for i in range(n)]
        peak = max(scores) if scores else 0.0
        exps = [2.718281828459045 ** (s - peak) for s in scores]
        softmax = [e / sum(exps) for e in exps]
        argmax = scores.index(peak) if scores else 0
        if args.fault == "gwm-wrong-length":
            scores, softmax = scores[:-1], softmax[:-1]
        if args.fault == "gwm-bad-argmax":
            argmax = scores.index(min(scores))
        if args.fault == "gwm-argmax-range":
            argmax = n
        if args.fault == "gwm-bad-softmax":
            softmax = [s * 2 for s in softmax]
        answer = {"scores": scores, "softmax": softmax, "argmax": argmax}
        if args.fault == "gwm-missing":
            del answer["softmax"]
        text = json.dumps(answer)
        if args.fault == "gwm-nonfinite":
            text = json.dumps(dict(answer, scores=["INF"] + scores[1:])).replace('"INF"', "1e999")
        self.send(200, text.encode())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dim", type=int, default=8, help="length of hashed embeddings")
    parser.add_argument("--table", default="", help="JSON object: key -> embedding")
    parser.add_argument("--scores", default="", help="comma-separated /score scores")
    parser.add_argument("--fail-first", type=int, default=0, help="the first K POSTs fail")
    parser.add_argument("--fail-status", type=int, default=503, help="status of those failures")
    parser.add_argument("--fault", choices=FAULTS, default="none")
    parser.add_argument("--slow-s", type=float, default=10.0, help="delay of --fault slow")
    parser.add_argument("--grow-dims-after", type=int, default=-1,
                        help="embeddings after the first N are one value longer")
    args = parser.parse_args()

    Handler.state = State(args)
    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    server.daemon_threads = True
    print(server.server_address[1], flush=True)
    # Nothing else goes to stdout: the test stops reading it after the port.
    sys.stdout = open(os.devnull, "w")
    server.serve_forever()


if __name__ == "__main__":
    main()
