"""Writes tiny stand-ins for wiser-mini, scripted and saved as TorchScript by
Debian's python3-torch (the version the C++ side loads with libtorch-dev), for
mini_backend_test.cc. Usage: /usr/bin/python3 make_mini_stand_in.py OUT_DIR

The stand-in has the real module's two methods (docs/scoring.md, "The mini
backend") with semantics a test can predict, D = 8:
  encode_text: each lowercase word adds 1 to a dimension: "red", "green",
    "blue" to 0, 1, 2; any other word to 3 + (a polynomial hash of it) % 5;
    rows L2-normalised.
  encode_clips: the mean colour (RGB / 255) of each candidate's last keyframe
    in dimensions 0..2, zeros in 3..7, rows L2-normalised; it raises unless
    the clips are uint8 [N, K, 224, 448, 3].
So a candidate whose last keyframe is red scores 1 / |text vector| for a
prompt with one "red", and exactly 0 for a prompt without a colour word.

The action-conditioned stand-in (actions.pt, a GWM-MPC-AC export's contract)
has encode_text and, in place of encode_clips,
  encode_actions(now, joints, gripper): the first three joints of each
    candidate's last keyframe in dimensions 0..2, 1 - its last gripper command
    in dimension 7, zeros elsewhere, rows L2-normalised; it raises unless now
    is uint8 [224, 448, 3], joints float32 [N, K, 9] and gripper [N, K].

Files: stand_in.pt with stand_in.manifest.json (revision, seed);
plain/stand_in.pt with plain/manifest.json; faulty modules nan.pt (encode_clips
returns NaN), wrong_dim.pt (encode_clips returns [N, 4]), raises.pt
(encode_clips raises); not_torchscript.pt (bytes that are no module);
no_clips.pt (only encode_text); actions.pt with actions.manifest.json
(compares_with "GWM ablation").
"""

import json
import os
import sys
from typing import List

import torch
import torch.nn.functional as F

# TorchScript reads no globals: the functions below write D = 8 as a literal.
DIM = 8


def word_dim(word: str) -> int:
    if word == "red":
        return 0
    if word == "green":
        return 1
    if word == "blue":
        return 2
    h = 0
    for c in word:
        h = (h * 31 + ord(c)) % 1000003
    return 3 + h % 5


def embed_texts(texts: List[str]) -> torch.Tensor:
    out = torch.zeros(len(texts), 8)
    for i, text in enumerate(texts):
        for word in text.lower().split():
            out[i, word_dim(word)] += 1.0
    return F.normalize(out, dim=1)


def embed_clips(clips: torch.Tensor) -> torch.Tensor:
    if clips.dtype != torch.uint8 or clips.dim() != 5:
        raise RuntimeError("stand-in: clips must be uint8 [N, K, 224, 448, 3]")
    if clips.size(2) != 224 or clips.size(3) != 448 or clips.size(4) != 3:
        raise RuntimeError("stand-in: clips must be uint8 [N, K, 224, 448, 3]")
    rgb = (clips[:, -1].to(torch.float32) / 255.0).mean(dim=(1, 2))
    out = torch.cat([rgb, torch.zeros(rgb.size(0), 5)], dim=1)
    return F.normalize(out, dim=1)


class StandIn(torch.nn.Module):
    @torch.jit.export
    def encode_text(self, texts: List[str]) -> torch.Tensor:
        return embed_texts(texts)

    @torch.jit.export
    def encode_clips(self, clips: torch.Tensor) -> torch.Tensor:
        return embed_clips(clips)


class NanClips(StandIn):
    @torch.jit.export
    def encode_clips(self, clips: torch.Tensor) -> torch.Tensor:
        return torch.full((clips.size(0), 8), float("nan"))


class WrongDim(StandIn):
    @torch.jit.export
    def encode_clips(self, clips: torch.Tensor) -> torch.Tensor:
        return embed_clips(clips)[:, :4]


class Raises(StandIn):
    @torch.jit.export
    def encode_clips(self, clips: torch.Tensor) -> torch.Tensor:
        raise RuntimeError("stand-in: deliberate failure")


class Actions(torch.nn.Module):
    @torch.jit.export
    def encode_text(self, texts: List[str]) -> torch.Tensor:
        return embed_texts(texts)

    @torch.jit.export
    def encode_actions(self, now: torch.Tensor, joints: torch.Tensor, gripper: torch.Tensor) -> torch.Tensor:
        if now.dtype != torch.uint8 or now.dim() != 3 or now.size(0) != 224 or now.size(1) != 448:
            raise RuntimeError("stand-in: now must be uint8 [224, 448, 3]")
        if joints.dtype != torch.float32 or joints.dim() != 3 or joints.size(2) != 9:
            raise RuntimeError("stand-in: joints must be float32 [N, K, 9]")
        if gripper.dtype != torch.float32 or gripper.dim() != 2 or gripper.size(1) != joints.size(1):
            raise RuntimeError("stand-in: gripper must be float32 [N, K]")
        out = torch.zeros(joints.size(0), 8)
        out[:, 0:3] = joints[:, -1, 0:3]
        out[:, 7] = 1.0 - gripper[:, -1]
        return F.normalize(out, dim=1)


class NoClips(torch.nn.Module):
    @torch.jit.export
    def encode_text(self, texts: List[str]) -> torch.Tensor:
        return embed_texts(texts)


def save(module: torch.nn.Module, path: str) -> None:
    torch.jit.script(module).save(path)


def main() -> None:
    out = sys.argv[1]
    os.makedirs(os.path.join(out, "plain"), exist_ok=True)
    save(StandIn(), os.path.join(out, "stand_in.pt"))
    with open(os.path.join(out, "stand_in.manifest.json"), "w") as f:
        json.dump({"revision": "test-revision", "seed": 7, "note": "not copied"}, f)
    save(StandIn(), os.path.join(out, "plain", "stand_in.pt"))
    with open(os.path.join(out, "plain", "manifest.json"), "w") as f:
        json.dump({"revision": "plain-revision"}, f)
    save(NanClips(), os.path.join(out, "nan.pt"))
    save(WrongDim(), os.path.join(out, "wrong_dim.pt"))
    save(Raises(), os.path.join(out, "raises.pt"))
    save(NoClips(), os.path.join(out, "no_clips.pt"))
    save(Actions(), os.path.join(out, "actions.pt"))
    with open(os.path.join(out, "actions.manifest.json"), "w") as f:
        json.dump({"revision": "ac-revision", "model": "stand-in GWM-AC",
                   "compares_with": "GWM ablation"}, f)
    with open(os.path.join(out, "not_torchscript.pt"), "wb") as f:
        f.write(b"not a zip archive")


if __name__ == "__main__":
    main()
