#!/usr/bin/python3
"""Serve a trained chunk policy (train.py's policy.pt) to `wiser eval` over the WebSocket.

    /usr/bin/python3 policies/python/examples/chunk_policy/serve.py --checkpoint /data/policy.pt
    wiser eval --policy ws://127.0.0.1:8000 --split both --run-dir runs/chunk-policy

Each query's images are reduced exactly as in training (mini.pooling.area_downsample), the instruction is
encoded with the checkpoint's text encoder, and the reply is the next H actions as absolute joint
targets plus the gripper command (+1 open, -1 closed). The metadata declares the configuration's
replan_steps and names the checkpoint (its SHA-256), so the run records which weights it measured.
"""
import argparse
import copy
import logging
import os
import sys
import time

# OpenMP threads that sleep while they wait instead of spinning: on a machine whose cores are
# shared (this one often is), spinning threads made a 2-thread training step 5 times slower.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402
import torch  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", ".."))  # wiser_policy
sys.path.insert(0, os.path.join(HERE, "..", "..", "..", ".."))  # the repository root: mini
import wiser_policy  # noqa: E402
from mini.pooling import area_downsample  # noqa: E402
from mini.provenance import sha256_file  # noqa: E402
from model import load_checkpoint  # noqa: E402
from text import MiniTextEncoder, TextInputs  # noqa: E402


class ChunkPolicy(wiser_policy.BasePolicy):
    """A trained ChunkPolicyNet behind wiser_policy's interface. Keeps no state between queries."""

    def __init__(self, checkpoint, replan_steps=None, threads=1):
        torch.set_num_threads(threads)
        self.net, self.config, vocab, extra = load_checkpoint(checkpoint)
        m = self.config["model"]
        if m["text_encoder"] == "scratch":
            self.text = TextInputs("scratch", m["max_tokens"], vocab=vocab)
        else:
            mini = MiniTextEncoder(self.config["mini"]["model"])
            if extra.get("text_model_sha256") and mini.sha256 != extra["text_model_sha256"]:
                raise ValueError(f"{self.config['mini']['model']}: SHA-256 {mini.sha256[:12]} is "
                                 f"not the text encoder the policy was trained with "
                                 f"({extra['text_model_sha256'][:12]})")
            self.text = TextInputs("mini", m["max_tokens"], mini=mini)
        self.main_size = tuple(self.config["data"]["main_size"])
        self.wrist_size = tuple(self.config["data"]["wrist_size"])
        self.replan_steps = int(replan_steps or self.config["serve"]["replan_steps"])
        # policy, variant and checkpoint are shown as the run's provenance in wiser's reports;
        # compares_with puts the run beside the seed paper's VLA rows on the leaderboard.
        super().__init__({
            "replan_steps": self.replan_steps,
            "needs_wrist_camera": True,
            "policy": self.config["name"],
            "variant": f"text encoder {m['text_encoder']}",
            "checkpoint": "sha256:" + sha256_file(checkpoint),
            "horizon": int(m["horizon"]),
            "compares_with": "VLA",
        })

    @torch.no_grad()
    def infer(self, obs):
        start = time.monotonic()
        main = area_downsample(obs["observation/image"], self.main_size)
        wrist = area_downsample(obs["observation/wrist_image"], self.wrist_size)
        state = np.asarray(obs["observation/state"], np.float32)
        actions = self.net.actions(torch.from_numpy(main)[None], torch.from_numpy(wrist)[None],
                                   torch.from_numpy(state)[None], self.text([obs["prompt"]]))[0]
        return {"actions": actions.numpy().astype(np.float32),
                "policy_timing": {"infer_ms": (time.monotonic() - start) * 1000.0}}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", required=True, help="policy.pt written by train.py")
    parser.add_argument("--host", default="0.0.0.0", help="address to listen on (default 0.0.0.0)")
    parser.add_argument("--port", type=int, default=8000, help="port (default 8000; 0 picks one)")
    parser.add_argument("--replan-steps", type=int, default=None,
                        help="chunk rows wiser executes per query (default: the configuration's "
                             "serve.replan_steps)")
    parser.add_argument("--threads", type=int, default=1,
                        help="torch threads for inference (default 1: wiser simulates beside it)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    logging.getLogger("websockets").setLevel(logging.WARNING)
    try:
        policy = ChunkPolicy(args.checkpoint, args.replan_steps, args.threads)
    except (OSError, ValueError) as error:
        print(f"serve: {error}", file=sys.stderr)
        return 1
    if not 1 <= policy.replan_steps <= policy.net.horizon:
        parser.error(f"--replan-steps must be in [1, {policy.net.horizon}] (the chunk length), got "
                     f"{policy.replan_steps}")
    # Warm up before serving, so the first query of an evaluation is not slower than the rest.
    policy.infer(wiser_policy.example_observation(policy.metadata))
    # One instance per connection, as wiser_policy.serve requires; they share the loaded network
    # (the policy keeps no state between queries, so a shallow copy is a whole instance).
    wiser_policy.serve(lambda: copy.copy(policy), args.host, args.port)
    return 0


if __name__ == "__main__":
    sys.exit(main())
