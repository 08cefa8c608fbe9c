"""A grounded world model (GWM) in wiser-mini's space, trained on the training demonstrations.

    /usr/bin/python3 -m mini.gwm --demos DEMOS --mini mini/weights/wiser-mini.pt \
        --out mini/weights/gwm [--half]

GWM-MPC shows a candidate to its scorer as a rendered-action clip: the current
main-camera frame, then the robot alone (on black) at the candidate's later
keyframes. The GWM imagines the future: from that clip it predicts wiser-mini's
embedding of the real frame at the last keyframe, which the planner scores
against the sub-task prompt like GT-MPC scores a real future.

wiser-mini embeds a frame by three parts read at two points (model.py): the
colour of what is at the gripper, the picture under it, and the slot of the
row it is over. The GWM predicts them the way a future is grounded in the
present:
  - a robot locator (wiser-mini's architecture at half width, trained here on
    the robot-only renders) finds the candidate's TCP and ground point at each
    of the 5 later keyframes; wiser-mini's own locator finds them now;
  - a small MLP on those 12 points chooses (attention weights) where the
    future's colour comes from: the cube already in the gripper, or the
    current frame under the gripper at one of the keyframes (a candidate that
    has not grasped yet will grasp where its gripper stops and descends, which
    can be any keyframe), and says where in the current frame the picture under
    the last keyframe is and which slot of the row it is over;
  - wiser-mini's frozen colour and picture towers read the current frame there.
It predicts the pooled embedding directly (the paper's "z-direct" variant):
wiser-mini has no token latents beyond these parts. Reading only the last
keyframe (the first version) leaves a candidate that grasps mid-clip with a
colour read from wherever its gripper is going next (colour cosine to the
real future 0.67; the best of the 6 sources, known in hindsight, gives 0.97).

Trained on the training split's demonstrations only (`wiser demos --split
train`), at every 5th step t <= 60 of every trajectory: input frame t and the
robot-only frames at t + 11, 23, 35, 47, 59; target wiser-mini's parts of the
real frame t + 59. Two stages: the robot locator against the recorded TCP
poses, projected (training only; at planning time the GWM sees pixels), then
the MLP with both locators fixed. --half keeps half the categories and one
demonstration per task (the paper's 1/2 D ablation).

Writes OUT/wiser-gwm.pt (TorchScript with encode_text and encode_clips, what
`wiser eval --policy gwm-mpc --backend mini` loads), OUT/manifest.json (the
demonstration set's digest, the wiser-mini weights' digest, seed, figures),
OUT/train_log.jsonl, OUT/loss.png.
"""

import argparse
import glob
import hashlib
import json
import math
import os
import sys
import time
from typing import Dict, List, Tuple

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from mini import camera
from mini import model as model_lib
from mini.pooling import area_downsample, half_size
from mini.provenance import command, revision, sha256_file, state_sha256, write_json
from mini.train import export

HERE = os.path.dirname(os.path.abspath(__file__))

# The default planner's keyframe offsets (60 steps, 6 keyframes: policies/builtin/gwm_mpc_policy.cc
# KeyframeOffsets): the clip is [current frame, robot alone at each later offset].
KEYFRAME_OFFSETS = [11, 23, 35, 47, 59]
HORIZON_LAST = KEYFRAME_OFFSETS[-1]


def floats(a: np.ndarray) -> torch.Tensor:
    """uint8 (..., H, W, 3) -> float (..., 3, H, W) in [0, 1]."""
    t = torch.from_numpy(np.ascontiguousarray(a)).float() / 255.0
    return t.movedim(-1, -3)


def load_demos(folder: str, steps: List[int], half: bool, mini: torch.jit.ScriptModule):
    """Samples of the training split's demonstrations.

    For each trajectory and start step t: the frame at t, the robot-only renders at
    t + KEYFRAME_OFFSETS (what a candidate's clip shows), their TCP and ground points
    projected (robot-locator labels), and the target: wiser-mini's parts of the real frame at
    t + HORIZON_LAST (computed here, so the future frames are not kept)."""
    import h5py
    files = sorted(glob.glob(os.path.join(folder, "*_train.h5")))
    if not files:
        raise SystemExit(f"--demos: no *_train.h5 files in {folder}; make them with "
                         "`wiser demos --split train --out DIR`")
    categories = [os.path.basename(f)[:-len("_train.h5")] for f in files]
    try:
        main_camera = camera.load(folder, f"wiser demos --split train --out {folder}").cameras["main"]
    except FileNotFoundError as e:
        raise SystemExit(f"--demos: {e}")
    frame_size = (main_camera.height // 2, main_camera.width // 2)  # the frames wiser-mini reads
    if half:
        keep = set(categories[0::2])
        files = [f for f, c in zip(files, categories) if c in keep]
    now, robots, labels, names = [], [], [], []
    target: List[List[torch.Tensor]] = [[], [], []]
    digest = hashlib.sha256()
    for path in files:
        digest.update(os.path.basename(path).encode())
        digest.update(bytes.fromhex(sha256_file(path)))
        with h5py.File(path, "r") as h:
            split = h.attrs["split"]
            split = split.decode() if isinstance(split, bytes) else str(split)
            if split != "train":
                raise SystemExit(f"{path}: split '{split}', not a training-split file")
            for group in sorted(h.keys()):
                if half and not group.endswith("_start_0"):
                    continue
                g = h[group]
                main = g["main_rgb"]
                robot = g["main_robot_only_rgb"]
                tcp = g["tcp_pose"][:]
                idx = [t for t in steps if t + HORIZON_LAST < main.shape[0]]
                # One frame at a time: h5py's list selection is ten times slower.
                now.append(area_downsample(np.stack([main[t] for t in idx]), frame_size))
                robots.append(area_downsample(
                    np.stack([np.stack([robot[t + o] for o in KEYFRAME_OFFSETS]) for t in idx]),
                    frame_size))
                future = area_downsample(np.stack([main[t + HORIZON_LAST] for t in idx]), frame_size)
                with torch.no_grad():
                    c, pic, s, _ = mini.frame_parts(floats(future))
                target[0].append(c), target[1].append(pic), target[2].append(s)
                for t in idx:
                    # tcp_pose[t] is frame t's TCP (tasks/demo_file.h).
                    labels.append([np.concatenate([main_camera.project(p, 2),
                                                   main_camera.project(np.array([p[0], p[1], 0.0]), 2)])
                                   for p in (tcp[t + o, :3] for o in KEYFRAME_OFFSETS)])
                    names.append(f"{os.path.basename(path)}:{group}:{t}")
    return (np.concatenate(now), np.concatenate(robots), [torch.cat(t) for t in target],
            np.array(labels, np.float32), names, digest.hexdigest(), len(files))


class Gwm(nn.Module):
    """The world model on top of a frozen wiser-mini (its towers and locator).

    From the clip [frame now, robot alone at the 5 later keyframes]:
      - a robot locator (trained here on the robot-only renders) finds the candidate's TCP and
        ground point at every keyframe; wiser-mini's own locator finds them in the frame now;
      - a small MLP on those 12 points says which of 6 colour sources the future's colour is
        (attention weights: the cube already in the gripper, or the current frame read under
        the gripper at one of the keyframes, shifted by a learned offset: the cube a
        candidate grasps is where its gripper stops and descends), where in the current frame
        the picture under the last keyframe is, and which slot of the row it is over;
      - wiser-mini's frozen colour and picture towers read the current frame there.
    """

    def __init__(self, mini: torch.jit.ScriptModule, locator_width: int = 8, hidden: int = 128):
        super().__init__()
        self.mini = mini
        self.robot_locator = model_lib.Locator(locator_width)
        k = len(KEYFRAME_OFFSETS)
        self.keyframes = k
        self.head = nn.Sequential(nn.Linear(4 + 4 * k, hidden), nn.ReLU(), nn.Linear(hidden, hidden),
                                  nn.ReLU(), nn.Linear(hidden, (k + 1) + 2 + 2 + 2))
        nn.init.zeros_(self.head[-1].weight)
        nn.init.zeros_(self.head[-1].bias)

    def parts(self, now: torch.Tensor, here: torch.Tensor, there: torch.Tensor) -> Tuple[
            torch.Tensor, torch.Tensor, torch.Tensor]:
        """The frame now and the points -> predicted colour (B, 64), picture (B, 128), slot logits."""
        b = now.shape[0]
        k = self.keyframes
        scale = torch.tensor([224.0, 112.0])
        x = torch.cat([(here / scale - 0.5).flatten(1), (there / scale - 0.5).flatten(1)], dim=1)
        h = self.head(4.0 * x)
        weights = torch.softmax(h[:, 0:k + 1], dim=1)
        offset = 20.0 * h[:, k + 1:k + 3]
        look = torch.cat([here[:, 0:1], there[:, :, 1] + offset.unsqueeze(1)], dim=1)  # (B, K+1, 2)
        frames = now.unsqueeze(1).expand(b, k + 1, 3, now.shape[2], now.shape[3]).flatten(0, 1)
        sources = self.mini.colour_tower(model_lib.glimpse(frames, look.flatten(0, 1), (20.0, 20.0),
                                                           (16, 16))).reshape(b, k + 1, -1)
        colour = F.normalize((weights.unsqueeze(2) * sources).sum(1), dim=1)
        last = there[:, k - 1, 1]
        picture = self.mini.picture_tower(model_lib.glimpse(now, last + 20.0 * h[:, k + 3:k + 5],
                                                            (56.0, 104.0), (28, 52)))
        slots = self.mini.position_head(last + 20.0 * h[:, k + 5:k + 7])
        return colour, picture, slots

    @torch.jit.export
    def encode_clips(self, clips: torch.Tensor) -> torch.Tensor:
        """Rendered-action clips uint8 (N, 6, 224, 448, 3) -> predicted future embeddings (N, 196)."""
        n = clips.shape[0]
        if clips.shape[1] != self.keyframes + 1:
            raise ValueError("wiser-gwm: clips of " + str(clips.shape[1]) + " images; this world model "
                             "was trained on 6 (the planner's default --keyframes)")
        first = clips[:, 0]
        # The planner shows every candidate the same current frame: locate it once.
        same = bool((first == first[0:1]).all())
        now = half_size(first)
        robots = half_size(clips[:, 1:].flatten(0, 1))
        there = model_lib.heat_to_points(self.robot_locator(robots)).reshape(n, self.keyframes, 2, 2)
        if same:
            here = model_lib.heat_to_points(self.mini.locator(now[0:1])).expand(n, 2, 2)
        else:
            here = model_lib.heat_to_points(self.mini.locator(now))
        colour, picture, slots = self.parts(now, here, there)
        ones = torch.ones(n, 3)
        return model_lib.combine(colour, picture, slots, ones)

    @torch.jit.export
    def encode_text(self, texts: List[str]) -> torch.Tensor:
        return self.mini.encode_text(texts)

    def forward(self, clips: torch.Tensor) -> torch.Tensor:
        return self.encode_clips(clips)


def main(argv: List[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--demos", required=True)
    p.add_argument("--mini", default=os.path.join(HERE, "weights", "wiser-mini.pt"))
    p.add_argument("--out", required=True)
    p.add_argument("--half", action="store_true", help="1/2 D: half the categories, one demo per task")
    p.add_argument("--steps", type=int, default=1500, help="steps of the head (second stage)")
    p.add_argument("--locator-steps", type=int, default=1000,
                   help="steps of the robot locator (first stage)")
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--val-categories", type=int, default=3,
                   help="training categories held out for validation (the last ones by name)")
    args = p.parse_args(argv)
    started = time.time()
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    mini = torch.jit.load(args.mini).eval()
    for q in mini.parameters():
        q.requires_grad_(False)
    now, robots, target, labels, names, demos_digest, n_files = load_demos(
        args.demos, list(range(0, 61, 5)), args.half, mini)
    categories = sorted(set(n.split("_train.h5")[0] for n in names))
    val_cats = set(categories[-args.val_categories:]) if args.val_categories else set()
    is_val = np.array([n.split("_train.h5")[0] in val_cats for n in names])
    train_rows, val_rows = np.where(~is_val)[0], np.where(is_val)[0]
    print(f"gwm: {len(names)} samples from {n_files} files ({len(train_rows)} train, {len(val_rows)} "
          f"validation: {sorted(val_cats)}), loaded in {time.time() - started:.0f} s", file=sys.stderr)
    gwm = Gwm(mini)
    k = gwm.keyframes
    lab = torch.from_numpy(labels).reshape(-1, k, 2, 2)
    log: List[dict] = []
    train_started = time.time()

    def cosine_schedule(opt: torch.optim.Optimizer, steps: int):
        return torch.optim.lr_scheduler.LambdaLR(
            opt, lambda s: min(1.0, (s + 1) / 100) * 0.5 * (1 + math.cos(math.pi * min(s, steps) / steps)))

    def progress(steps: int, desc: str):
        try:
            from tqdm import tqdm
            return tqdm(range(steps), desc=desc, file=sys.stderr, mininterval=5.0)
        except ImportError:
            return range(steps)

    # Stage 1: the robot locator, on robot-only renders at every keyframe, against the projected
    # TCP and ground points (training only; at planning time it sees pixels alone).
    pairs = np.stack(np.meshgrid(train_rows, np.arange(k), indexing="ij"), -1).reshape(-1, 2)
    val_pairs = np.stack(np.meshgrid(val_rows, np.arange(k), indexing="ij"), -1).reshape(-1, 2)
    opt = torch.optim.AdamW(gwm.robot_locator.parameters(), lr=args.lr, weight_decay=1e-4)
    schedule = cosine_schedule(opt, args.locator_steps)

    def locator_px(chosen: np.ndarray) -> torch.Tensor:
        heat = gwm.robot_locator(floats(robots[chosen[:, 0], chosen[:, 1]]))
        points = model_lib.heat_to_points(heat)
        return (points - lab[chosen[:, 0], chosen[:, 1]]).norm(dim=2).mean()

    smooth = None
    gwm.robot_locator.train()
    for s in progress(args.locator_steps, "gwm robot locator"):
        loss = locator_px(pairs[rng.choice(len(pairs), args.batch)])
        opt.zero_grad()
        loss.backward()
        opt.step()
        schedule.step()
        smooth = float(loss) if smooth is None else 0.95 * smooth + 0.05 * float(loss)
        if (s + 1) % 25 == 0:
            log.append({"stage": "locator", "step": s + 1, "locator_px": round(smooth, 4)})
        if ((s + 1) % 250 == 0 or s + 1 == args.locator_steps) and len(val_pairs):
            gwm.robot_locator.eval()
            with torch.no_grad():
                chosen = val_pairs[np.random.default_rng(1).choice(len(val_pairs), min(2048, len(val_pairs)),
                                                                   replace=False)]
                v = float(np.mean([float(locator_px(chosen[i:i + 256])) for i in range(0, len(chosen), 256)]))
            gwm.robot_locator.train()
            log.append({"stage": "locator", "step": s + 1, "val_locator_px": round(v, 4)})
            print(json.dumps(log[-1]), file=sys.stderr)
    gwm.robot_locator.eval()
    for q in gwm.robot_locator.parameters():
        q.requires_grad_(False)

    # The points of every sample, once: the locators are fixed from here on.
    with torch.no_grad():
        here = torch.cat([model_lib.heat_to_points(mini.locator(floats(now[i:i + 128])))
                          for i in range(0, len(names), 128)])
        there = torch.cat([model_lib.heat_to_points(gwm.robot_locator(floats(robots[i:i + 24]).flatten(0, 1)))
                           .reshape(-1, k, 2, 2) for i in range(0, len(names), 24)])
    print(f"gwm: robot locator done; median error {float((there - lab).norm(dim=3).median()):.2f} px over "
          f"all samples, at {time.time() - train_started:.0f} s", file=sys.stderr)
    robots = None  # 8 GB for the full set: not needed past this point

    # Stage 2: the head, against wiser-mini's parts of the real future frames.
    opt = torch.optim.AdamW(gwm.head.parameters(), lr=args.lr, weight_decay=1e-4)
    schedule = cosine_schedule(opt, args.steps)

    def losses_of(rows: np.ndarray) -> Dict[str, torch.Tensor]:
        r = torch.from_numpy(rows)
        colour, picture, slots = gwm.parts(floats(now[rows]), here[r], there[r])
        return {"colour": (1 - (colour * target[0][r]).sum(1)).mean(),
                "picture": (1 - (picture * target[1][r]).sum(1)).mean(),
                "slots": F.kl_div(F.log_softmax(slots, 1), F.softmax(target[2][r], 1), reduction="batchmean")}

    @torch.no_grad()
    def validate() -> Dict[str, float]:
        sums: Dict[str, float] = {}
        for i in range(0, len(val_rows), 128):
            rows = val_rows[i:i + 128]
            for key, v in losses_of(rows).items():
                sums[key] = sums.get(key, 0.0) + float(v) * len(rows)
        return {"val_" + key: v / max(1, len(val_rows)) for key, v in sums.items()}

    smooth_parts: Dict[str, float] = {}
    for s in progress(args.steps, "gwm head"):
        losses = losses_of(rng.choice(train_rows, args.batch))
        total = sum(losses.values())
        opt.zero_grad()
        total.backward()
        opt.step()
        schedule.step()
        for key, v in list(losses.items()) + [("total", total)]:
            smooth_parts[key] = float(v) if key not in smooth_parts else 0.95 * smooth_parts[key] + 0.05 * float(v)
        if (s + 1) % 25 == 0:
            log.append({"stage": "head", "step": s + 1, **{key: round(v, 5) for key, v in smooth_parts.items()}})
        if (s + 1) % 250 == 0 or s + 1 == args.steps:
            v = validate() if len(val_rows) else {}
            v.update({"stage": "head", "step": s + 1, "elapsed_s": round(time.time() - train_started, 1)})
            log.append(v)
            print(json.dumps(v), file=sys.stderr)
    train_s = time.time() - train_started
    gwm.eval()
    os.makedirs(args.out, exist_ok=True)
    pt = export(gwm, args.out, "wiser-gwm.pt", log)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    loc = [e for e in log if e.get("stage") == "locator"]
    for key in ("locator_px", "val_locator_px"):
        rows = [e for e in loc if key in e]
        ax[0].plot([e["step"] for e in rows], [e[key] for e in rows], "o--" if key.startswith("val") else "-",
                   label=key)
    ax[0].set_yscale("log"), ax[0].set_xlabel("step"), ax[0].legend(fontsize=7)
    ax[0].set_title("stage 1: robot locator (px)")
    tr = [e for e in log if "total" in e]
    for key in ("colour", "picture", "slots"):
        ax[1].plot([e["step"] for e in tr], [e[key] for e in tr], label=key)
    va = [e for e in log if "val_colour" in e]
    for key in ("val_colour", "val_picture", "val_slots"):
        ax[1].plot([e["step"] for e in va], [e[key] for e in va], "o--", label=key)
    ax[1].set_yscale("log"), ax[1].set_xlabel("step"), ax[1].legend(fontsize=7)
    ax[1].set_title("stage 2: head (train smoothed; validation: held-out categories)")
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "loss.tmp.png"), dpi=90)
    os.replace(os.path.join(args.out, "loss.tmp.png"), os.path.join(args.out, "loss.png"))
    manifest = {
        "model": "wiser-mini GWM (z-direct)",
        "weights": "wiser-gwm.pt",
        "weights_sha256": sha256_file(pt),
        "state_sha256": state_sha256(gwm),
        "mini_weights_sha256": sha256_file(args.mini),
        "demos_sha256": demos_digest,
        "demos_files": n_files,
        "samples": len(names),
        "half": args.half,
        "seed": args.seed,
        "revision": revision(),
        "command": command("mini.gwm", argv),
        "torch": torch.__version__,
        "hyperparameters": {k: v for k, v in vars(args).items() if k not in ("demos", "mini", "out")},
        "validation_categories": sorted(val_cats),
        "wall_time_s": round(time.time() - started, 1),
        "train_time_s": round(train_s, 1),
        "final_losses": [e for e in log if "total" in e][-1],
        "final_locator_px": [e for e in log if "locator_px" in e][-1]["locator_px"],
        "final_validation": ({**[e for e in log if "val_colour" in e][-1],
                              "val_locator_px": [e for e in log if "val_locator_px" in e][-1]["val_locator_px"]}
                             if val_rows.size else {}),
    }
    write_json(os.path.join(args.out, "manifest.json"), manifest)
    print(f"wrote {pt}, manifest.json, train_log.jsonl, loss.png in {time.time() - started:.0f} s",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
