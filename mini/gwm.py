"""A grounded world model (GWM) in wiser-mini's space, trained on the training demonstrations.

    /usr/bin/python3 mini/gwm.py --demos DEMOS --mini mini/weights/wiser-mini.pt \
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
  - a robot locator (same architecture as wiser-mini's, trained here on the
    robot-only renders) finds where the candidate's gripper will be;
  - wiser-mini's own locator finds where the gripper is now (current frame);
  - a small MLP on the four points says where in the *current* frame to look
    for the future's colour and picture (an offset from the future ground
    point), where the future slot is, and how much the future colour is the
    one already in the gripper (a carried cube keeps its colour);
  - wiser-mini's frozen colour and picture towers read the current frame there.
It predicts the pooled embedding directly (the paper's "z-direct" variant):
wiser-mini has no token latents beyond these parts.

Trained on the training split's demonstrations only (`wiser demos --split
train`), at every 5th step t <= 60 of every trajectory: input (frame t,
robot-only frame t + 59), target wiser-mini's parts of frame t + 59. Robot
locator labels are the recorded TCP poses, projected (training only; at
planning time the GWM sees pixels). --half keeps half the categories and one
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

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import model as model_lib  # noqa: E402
import probe  # noqa: E402  (camera projection)
from train import export, git_revision, sha256_file, state_sha256  # noqa: E402

HORIZON_LAST = 59  # the last keyframe offset of the default planner (60 steps, 6 keyframes)


def half_size(frames: np.ndarray) -> np.ndarray:
    """(T, 224, 448, 3) uint8 -> (T, 112, 224, 3), the mean of each 2 x 2 block, rounded."""
    f = frames.astype(np.uint16)
    s = f[:, 0::2, 0::2] + f[:, 1::2, 0::2] + f[:, 0::2, 1::2] + f[:, 1::2, 1::2]
    return ((s + 2) // 4).astype(np.uint8)


def load_demos(folder: str, steps: List[int], half: bool):
    """Samples of the training split's demonstrations: frames, robot-only futures, targets."""
    import h5py
    files = sorted(glob.glob(os.path.join(folder, "*_train.h5")))
    if not files:
        raise SystemExit(f"--demos: no *_train.h5 files in {folder}; make them with "
                         "`wiser demos --split train --out DIR`")
    categories = [os.path.basename(f)[:-len("_train.h5")] for f in files]
    if half:
        keep = set(categories[0::2])
        files = [f for f, c in zip(files, categories) if c in keep]
    now, future_robot, future, labels, names = [], [], [], [], []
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
                now.append(half_size(np.stack([main[t] for t in idx])))
                future.append(half_size(np.stack([main[t + HORIZON_LAST] for t in idx])))
                future_robot.append(half_size(np.stack([robot[t + HORIZON_LAST] for t in idx])))
                for t in idx:
                    p = tcp[t + HORIZON_LAST, :3]  # the TCP of that future frame (tcp_pose[t]: frame t's)
                    labels.append(np.concatenate([probe.project(p), probe.project(np.array([p[0], p[1], 0.0]))]))
                    names.append(f"{os.path.basename(path)}:{group}:{t}")
    return (np.concatenate(now), np.concatenate(future_robot), np.concatenate(future),
            np.array(labels, np.float32), names, digest.hexdigest(), len(files))


class Gwm(nn.Module):
    """The world model on top of a frozen wiser-mini (its towers and locator)."""

    def __init__(self, mini: torch.jit.ScriptModule, locator_width: int = 16):
        super().__init__()
        self.mini = mini
        self.robot_locator = model_lib.Locator(locator_width)
        self.head = nn.Sequential(nn.Linear(8, 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU(),
                                  nn.Linear(64, 7))
        nn.init.zeros_(self.head[-1].weight)
        nn.init.zeros_(self.head[-1].bias)

    def parts(self, now: torch.Tensor, future_robot: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor,
                                                                             torch.Tensor, torch.Tensor,
                                                                             torch.Tensor]:
        """Frames (B, 3, 112, 224) in [0, 1] -> predicted colour, picture, slot logits; robot heat; points."""
        here = model_lib.heat_to_points(self.mini.locator(now))            # (B, 2, 2) now
        heat = self.robot_locator(future_robot)
        there = model_lib.heat_to_points(heat)                              # (B, 2, 2) future
        scale = torch.tensor([224.0, 112.0])
        x = torch.cat([(here / scale - 0.5).flatten(1), (there / scale - 0.5).flatten(1)], dim=1)
        h = self.head(4.0 * x)
        look_colour = there[:, 1] + 20.0 * h[:, 0:2]
        look_picture = there[:, 1] + 20.0 * h[:, 2:4]
        slot_point = there[:, 1] + 20.0 * h[:, 4:6]
        keep = torch.sigmoid(h[:, 6:7])
        held = self.mini.colour_tower(model_lib.glimpse(now, here[:, 0], (20.0, 20.0), (16, 16)))
        seen = self.mini.colour_tower(model_lib.glimpse(now, look_colour, (20.0, 20.0), (16, 16)))
        colour = F.normalize(keep * held + (1.0 - keep) * seen, dim=1)
        picture = self.mini.picture_tower(model_lib.glimpse(now, look_picture, (56.0, 104.0), (28, 52)))
        slots = self.mini.position_head(slot_point)
        return colour, picture, slots, heat, there

    @torch.jit.export
    def encode_clips(self, clips: torch.Tensor) -> torch.Tensor:
        """Rendered-action clips uint8 (N, K, 224, 448, 3) -> predicted future embeddings (N, 196)."""
        now = F.avg_pool2d(clips[:, 0].permute(0, 3, 1, 2).to(torch.float32) / 255.0, 2)
        robot = F.avg_pool2d(clips[:, -1].permute(0, 3, 1, 2).to(torch.float32) / 255.0, 2)
        colour, picture, slots, _, _ = self.parts(now, robot)
        ones = torch.ones(now.shape[0], 3)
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
    p.add_argument("--steps", type=int, default=1500)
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
    now, robot, future, labels, names, demos_digest, n_files = load_demos(
        args.demos, list(range(0, 61, 5)), args.half)
    categories = sorted(set(n.split("_train.h5")[0] for n in names))
    val_cats = set(categories[-args.val_categories:]) if args.val_categories else set()
    is_val = np.array([n.split("_train.h5")[0] in val_cats for n in names])
    train_rows, val_rows = np.where(~is_val)[0], np.where(is_val)[0]
    print(f"gwm: {len(names)} samples from {n_files} files ({len(train_rows)} train, {len(val_rows)} "
          f"validation: {sorted(val_cats)})", file=sys.stderr)

    def floats(a: np.ndarray, rows: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(a[rows]).permute(0, 3, 1, 2).float() / 255.0

    # Targets: wiser-mini's parts of the real future frames.
    with torch.no_grad():
        target = [[], [], []]
        for i in range(0, len(names), 128):
            c, pic, s, _ = mini.frame_parts(floats(future, np.arange(i, min(i + 128, len(names)))))
            target[0].append(c), target[1].append(pic), target[2].append(s)
        target = [torch.cat(t) for t in target]
    gwm = Gwm(mini)
    opt = torch.optim.AdamW([q for q in gwm.parameters() if q.requires_grad], lr=args.lr, weight_decay=1e-4)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        opt, lambda s: min(1.0, (s + 1) / 100) * 0.5 * (1 + math.cos(math.pi * min(s, args.steps) / args.steps)))
    lab = torch.from_numpy(labels).reshape(-1, 2, 2)

    def losses_of(rows: np.ndarray) -> Dict[str, torch.Tensor]:
        colour, picture, slots, heat, there = gwm.parts(floats(now, rows), floats(robot, rows))
        r = torch.from_numpy(rows)
        out = {"colour": (1 - (colour * target[0][r]).sum(1)).mean(),
               "picture": (1 - (picture * target[1][r]).sum(1)).mean(),
               "slots": F.kl_div(F.log_softmax(slots, 1), F.softmax(target[2][r], 1), reduction="batchmean"),
               "locator_px": 0.02 * (there - lab[r]).abs().sum(2).mean()}
        return out

    @torch.no_grad()
    def validate() -> Dict[str, float]:
        gwm.eval()
        sums: Dict[str, float] = {}
        for i in range(0, len(val_rows), 128):
            rows = val_rows[i:i + 128]
            for k, v in losses_of(rows).items():
                sums[k] = sums.get(k, 0.0) + float(v) * len(rows)
        gwm.train()
        return {"val_" + k: v / max(1, len(val_rows)) for k, v in sums.items()}

    log: List[dict] = []
    smooth: Dict[str, float] = {}
    gwm.train()
    mini.eval()
    train_started = time.time()
    try:
        from tqdm import tqdm
        bar = tqdm(range(args.steps), desc="gwm", file=sys.stderr, mininterval=5.0)
    except ImportError:
        bar = range(args.steps)
    for s in bar:
        rows = rng.choice(train_rows, args.batch)
        losses = losses_of(rows)
        total = sum(losses.values())
        opt.zero_grad()
        total.backward()
        opt.step()
        schedule.step()
        for k, v in list(losses.items()) + [("total", total)]:
            smooth[k] = float(v) if k not in smooth else 0.95 * smooth[k] + 0.05 * float(v)
        if (s + 1) % 25 == 0:
            log.append({"step": s + 1, **{k: round(v, 5) for k, v in smooth.items()}})
        if (s + 1) % 250 == 0 or s + 1 == args.steps:
            v = validate() if len(val_rows) else {}
            v.update({"step": s + 1, "elapsed_s": round(time.time() - train_started, 1)})
            log.append(v)
            print(json.dumps(v), file=sys.stderr)
    train_s = time.time() - train_started
    gwm.eval()
    os.makedirs(args.out, exist_ok=True)
    pt = export(gwm, args.out, "wiser-gwm.pt", log)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    tr = [e for e in log if "total" in e]
    for k in ("colour", "picture", "slots", "locator_px"):
        ax.plot([e["step"] for e in tr], [e[k] for e in tr], label=k)
    va = [e for e in log if "val_colour" in e]
    for k in ("val_colour", "val_picture", "val_slots"):
        ax.plot([e["step"] for e in va], [e[k] for e in va], "o--", label=k)
    ax.set_yscale("log"), ax.set_xlabel("step"), ax.legend(fontsize=7)
    ax.set_title("GWM losses (train smoothed; validation: held-out training categories)")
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
        "revision": git_revision(),
        "command": "/usr/bin/python3 mini/gwm.py " + " ".join(argv),
        "torch": torch.__version__,
        "hyperparameters": {k: v for k, v in vars(args).items() if k not in ("demos", "mini", "out")},
        "validation_categories": sorted(val_cats),
        "wall_time_s": round(time.time() - started, 1),
        "train_time_s": round(train_s, 1),
        "final_losses": [e for e in log if "total" in e][-1],
        "final_validation": [e for e in log if "val_colour" in e][-1] if val_rows.size else {},
    }
    with open(os.path.join(args.out, "manifest.json.tmp"), "w") as f:
        json.dump(manifest, f, indent=2)
        f.write("\n")
    os.replace(os.path.join(args.out, "manifest.json.tmp"), os.path.join(args.out, "manifest.json"))
    print(f"wrote {pt}, manifest.json, train_log.jsonl, loss.png in {time.time() - started:.0f} s",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
