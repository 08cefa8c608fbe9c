"""A grounded world model (GWM) in wiser-mini's space, trained on the training demonstrations.

    /usr/bin/python3 -m mini.gwm --demos DEMOS --mini mini/weights/wiser-mini.pt \
        --out mini/weights/gwm [--half | --action-encoder]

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

--action-encoder is the paper's GWM-MPC-AC ablation: the candidate's actions
reach the world model as raw numbers, not as rendered images. A learned action
encoder (an MLP shared by the keyframes, ActionEncoder) maps each later
keyframe's 9 joint positions and gripper command to the TCP and ground point
that the robot locator finds in that keyframe's render; it takes the locator's
place in stage 1, with the same labels, steps, batch and learning rate, and
everything after it (head, towers, samples, stage 2) is unchanged. Its export
has encode_actions(now, joints, gripper) in place of encode_clips, so the
planner renders no robot-only clips for it.

Writes OUT/wiser-gwm.pt (TorchScript with encode_text and encode_clips, or
encode_actions, what `wiser eval --policy gwm-mpc --backend mini` loads),
OUT/manifest.json (the demonstration set's digest, the wiser-mini weights'
digest, seed, figures), OUT/train_log.jsonl, OUT/loss.png.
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


def load_demos(folder: str, steps: List[int], half: bool, mini: torch.jit.ScriptModule,
               action_numbers: bool = False):
    """Samples of the training split's demonstrations.

    For each trajectory and start step t: the frame at t, the candidate's actions at
    t + KEYFRAME_OFFSETS (the robot-only renders a candidate's clip shows, or with
    `action_numbers` the raw numbers a candidate carries: float32 (K, 10), the 9 joint positions
    and the gripper command at each keyframe, as ScoringCandidate's keyframe_joints and
    keyframe_gripper), their TCP and ground points projected (stage-1 labels), and the target:
    wiser-mini's parts of the real frame at t + HORIZON_LAST (computed here, so the future
    frames are not kept)."""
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
                tcp = g["tcp_pose"][:]
                idx = [t for t in steps if t + HORIZON_LAST < main.shape[0]]
                # One frame at a time: h5py's list selection is ten times slower.
                now.append(area_downsample(np.stack([main[t] for t in idx]), frame_size))
                if action_numbers:
                    # joint_positions[t] is the state shown in frame t; actions[t, 7] the gripper
                    # command from it (the planner's JointsAt and ActionAt of the same frame).
                    joints, gripper = g["joint_positions"][:], g["actions"][:, -1]
                    robots.append(np.array([[np.append(joints[t + o], gripper[t + o])
                                             for o in KEYFRAME_OFFSETS] for t in idx], np.float32))
                else:
                    robot = g["main_robot_only_rgb"]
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


class GwmCore(nn.Module):
    """What both world models share: the frozen wiser-mini and the head.

    A subclass sets its action tokenizer (the module that finds the candidate's TCP and ground
    point at every later keyframe), then calls make_head, so that parameters are created (and
    the seed's draws made) in the order of the first version: tokenizer, head."""

    def __init__(self, mini: torch.jit.ScriptModule):
        super().__init__()
        self.mini = mini
        self.keyframes = len(KEYFRAME_OFFSETS)

    def make_head(self, hidden: int) -> None:
        k = self.keyframes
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

    def embed(self, now: torch.Tensor, there: torch.Tensor, same: bool) -> torch.Tensor:
        """Half-size current frames (N, 3, 112, 224) and the keyframes' points (N, K, 2, 2) ->
        predicted future embeddings (N, 196). `same`: every row shows the same frame (the
        planner's case), located once."""
        n = now.shape[0]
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


class Gwm(GwmCore):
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
        super().__init__(mini)
        self.robot_locator = model_lib.Locator(locator_width)
        self.make_head(hidden)

    def tokens(self, robots: torch.Tensor) -> torch.Tensor:
        """Half-size robot-only renders (B, 3, 112, 224) -> their TCP and ground points (B, 2, 2)."""
        return model_lib.heat_to_points(self.robot_locator(robots))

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
        there = self.tokens(half_size(clips[:, 1:].flatten(0, 1))).reshape(n, self.keyframes, 2, 2)
        return self.embed(half_size(first), there, same)

    def forward(self, clips: torch.Tensor) -> torch.Tensor:
        return self.encode_clips(clips)


class ActionEncoder(nn.Module):
    """GWM-MPC-AC's learned action encoder: one keyframe's raw numbers (B, 10: 9 joint positions
    in rad and m, the gripper command in [-1, 1]) -> the TCP and ground point (B, 2, 2) in the
    half-size frame's pixels, what the robot locator reads off that keyframe's render. An MLP on
    standardised inputs (mean and scale of the training rows, kept as buffers)."""

    def __init__(self, mean: torch.Tensor, scale: torch.Tensor, width: int = 256, layers: int = 3):
        super().__init__()
        self.register_buffer("mean", mean.float().clone())
        self.register_buffer("scale", scale.float().clone())
        body: List[nn.Module] = []
        inputs = mean.numel()
        for _ in range(layers):
            body += [nn.Linear(inputs, width), nn.ReLU()]
            inputs = width
        body.append(nn.Linear(inputs, 4))
        self.mlp = nn.Sequential(*body)

    def forward(self, numbers: torch.Tensor) -> torch.Tensor:
        out = self.mlp((numbers - self.mean) / self.scale).reshape(-1, 2, 2)
        return (out + 0.5) * torch.tensor([224.0, 112.0])


class GwmAc(GwmCore):
    """GWM-MPC-AC: the world model with the learned action encoder in the robot locator's place.

    The same head, towers and current frame as Gwm; each later keyframe's TCP and ground point
    come from its joint positions and gripper command through ActionEncoder instead of from its
    robot-only render."""

    def __init__(self, mini: torch.jit.ScriptModule, mean: torch.Tensor, scale: torch.Tensor,
                 encoder_width: int = 256, encoder_layers: int = 3, hidden: int = 128):
        super().__init__(mini)
        self.action_encoder = ActionEncoder(mean, scale, encoder_width, encoder_layers)
        self.make_head(hidden)

    def tokens(self, numbers: torch.Tensor) -> torch.Tensor:
        """Keyframe numbers (B, 10) -> their TCP and ground points (B, 2, 2)."""
        return self.action_encoder(numbers)

    @torch.jit.export
    def encode_actions(self, now: torch.Tensor, joints: torch.Tensor, gripper: torch.Tensor) -> torch.Tensor:
        """The current frame uint8 (224, 448, 3), every candidate's keyframe joints float32
        (N, 6, 9) and gripper commands (N, 6) (ScoringCandidate's keyframe_joints and
        keyframe_gripper; keyframe 0 is the current state and is not read, as a clip shows the
        frame there) -> predicted future embeddings (N, 196)."""
        n = joints.shape[0]
        k = self.keyframes
        if now.dim() != 3 or now.shape[0] != 224 or now.shape[1] != 448 or now.shape[2] != 3:
            raise ValueError("wiser-gwm-ac: the current frame must be uint8 (224, 448, 3)")
        if joints.dim() != 3 or joints.shape[1] != k + 1 or joints.shape[2] != 9:
            raise ValueError("wiser-gwm-ac: keyframe joints of shape " + str(joints.shape) + "; this world "
                             "model was trained on (N, 6, 9) (the planner's default --keyframes)")
        if gripper.dim() != 2 or gripper.shape[0] != n or gripper.shape[1] != k + 1:
            raise ValueError("wiser-gwm-ac: keyframe gripper commands of shape " + str(gripper.shape) +
                             "; expected (N, 6) beside the joints")
        numbers = torch.cat([joints[:, 1:].float(), gripper[:, 1:].float().unsqueeze(2)], dim=2)
        there = self.tokens(numbers.reshape(n * k, 10)).reshape(n, k, 2, 2)
        frame = half_size(now.unsqueeze(0)).expand(n, 3, 112, 224)
        return self.embed(frame, there, True)

    def forward(self, now: torch.Tensor, joints: torch.Tensor, gripper: torch.Tensor) -> torch.Tensor:
        return self.encode_actions(now, joints, gripper)


def main(argv: List[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--demos", required=True)
    p.add_argument("--mini", default=os.path.join(HERE, "weights", "wiser-mini.pt"))
    p.add_argument("--out", required=True)
    p.add_argument("--half", action="store_true", help="1/2 D: half the categories, one demo per task")
    p.add_argument("--action-encoder", action="store_true",
                   help="GWM-MPC-AC: a learned encoder of the keyframes' raw joint positions and gripper "
                        "commands in place of the robot locator on rendered actions")
    p.add_argument("--encoder-width", type=int, default=256, help="--action-encoder: MLP width")
    p.add_argument("--encoder-layers", type=int, default=3, help="--action-encoder: hidden layers")
    p.add_argument("--steps", type=int, default=1500, help="steps of the head (second stage)")
    p.add_argument("--locator-steps", type=int, default=1000,
                   help="steps of the robot locator, or of the action encoder (first stage)")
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
    if args.half and args.action_encoder:
        raise SystemExit("--half and --action-encoder: one ablation at a time")
    ac = args.action_encoder
    now, robots, target, labels, names, demos_digest, n_files = load_demos(
        args.demos, list(range(0, 61, 5)), args.half, mini, action_numbers=ac)
    categories = sorted(set(n.split("_train.h5")[0] for n in names))
    val_cats = set(categories[-args.val_categories:]) if args.val_categories else set()
    is_val = np.array([n.split("_train.h5")[0] in val_cats for n in names])
    train_rows, val_rows = np.where(~is_val)[0], np.where(is_val)[0]
    print(f"gwm: {len(names)} samples from {n_files} files ({len(train_rows)} train, {len(val_rows)} "
          f"validation: {sorted(val_cats)}), loaded in {time.time() - started:.0f} s", file=sys.stderr)
    if ac:
        # robots: (samples, K, 10) numbers; standardised by the training rows' statistics.
        flat = torch.from_numpy(robots[train_rows]).reshape(-1, robots.shape[-1]).double()
        spread = flat.std(0, unbiased=False)
        gwm = GwmAc(mini, flat.mean(0), torch.where(spread > 1e-9, spread, torch.ones_like(spread)),
                    args.encoder_width, args.encoder_layers)
        tokenizer, stage1 = gwm.action_encoder, "action_encoder"
    else:
        gwm = Gwm(mini)
        tokenizer, stage1 = gwm.robot_locator, "locator"

    def keyframe_inputs(rows: np.ndarray, keys: np.ndarray) -> torch.Tensor:
        """Stage 1's inputs: the keyframes' raw numbers, or their robot-only renders."""
        chosen = robots[rows, keys]
        return torch.from_numpy(chosen) if ac else floats(chosen)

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

    # Stage 1: the robot locator, on robot-only renders at every keyframe (or the action encoder,
    # on the keyframe's numbers), against the projected TCP and ground points (training only; at
    # planning time it sees pixels, or numbers, alone).
    pairs = np.stack(np.meshgrid(train_rows, np.arange(k), indexing="ij"), -1).reshape(-1, 2)
    val_pairs = np.stack(np.meshgrid(val_rows, np.arange(k), indexing="ij"), -1).reshape(-1, 2)
    opt = torch.optim.AdamW(tokenizer.parameters(), lr=args.lr, weight_decay=1e-4)
    schedule = cosine_schedule(opt, args.locator_steps)

    def locator_px(chosen: np.ndarray) -> torch.Tensor:
        points = gwm.tokens(keyframe_inputs(chosen[:, 0], chosen[:, 1]))
        return (points - lab[chosen[:, 0], chosen[:, 1]]).norm(dim=2).mean()

    smooth = None
    tokenizer.train()
    for s in progress(args.locator_steps, "gwm " + stage1.replace("_", " ")):
        loss = locator_px(pairs[rng.choice(len(pairs), args.batch)])
        opt.zero_grad()
        loss.backward()
        opt.step()
        schedule.step()
        smooth = float(loss) if smooth is None else 0.95 * smooth + 0.05 * float(loss)
        if (s + 1) % 25 == 0:
            log.append({"stage": stage1, "step": s + 1, "locator_px": round(smooth, 4)})
        if ((s + 1) % 250 == 0 or s + 1 == args.locator_steps) and len(val_pairs):
            tokenizer.eval()
            with torch.no_grad():
                chosen = val_pairs[np.random.default_rng(1).choice(len(val_pairs), min(2048, len(val_pairs)),
                                                                   replace=False)]
                v = float(np.mean([float(locator_px(chosen[i:i + 256])) for i in range(0, len(chosen), 256)]))
            tokenizer.train()
            log.append({"stage": stage1, "step": s + 1, "val_locator_px": round(v, 4)})
            print(json.dumps(log[-1]), file=sys.stderr)
    tokenizer.eval()
    for q in tokenizer.parameters():
        q.requires_grad_(False)

    # The points of every sample, once: the locators are fixed from here on.
    with torch.no_grad():
        here = torch.cat([model_lib.heat_to_points(mini.locator(floats(now[i:i + 128])))
                          for i in range(0, len(names), 128)])
        there = torch.cat([gwm.tokens(keyframe_inputs(np.arange(i, min(i + 24, len(names)))[:, None],
                                                      np.arange(k)[None, :]).flatten(0, 1))
                           .reshape(-1, k, 2, 2) for i in range(0, len(names), 24)])
    print(f"gwm: {stage1.replace('_', ' ')} done; median error {float((there - lab).norm(dim=3).median()):.2f} px over "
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
    loc = [e for e in log if e.get("stage") == stage1]
    for key in ("locator_px", "val_locator_px"):
        rows = [e for e in loc if key in e]
        ax[0].plot([e["step"] for e in rows], [e[key] for e in rows], "o--" if key.startswith("val") else "-",
                   label=key)
    ax[0].set_yscale("log"), ax[0].set_xlabel("step"), ax[0].legend(fontsize=7)
    ax[0].set_title(f"stage 1: {stage1.replace('_', ' ')} (px)")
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
        "model": "wiser-mini GWM-AC (z-direct, learned action encoder)" if ac else "wiser-mini GWM (z-direct)",
        "weights": "wiser-gwm.pt",
        "weights_sha256": sha256_file(pt),
        "state_sha256": state_sha256(gwm),
        "mini_weights_sha256": sha256_file(args.mini),
        "demos_sha256": demos_digest,
        "demos_files": n_files,
        "samples": len(names),
        "half": args.half,
        # What reaches the world model of a candidate's actions, and the paper's row it stands for
        # (the leaderboard's group, reports/paper_reference.json); the first two exports predate
        # these keys and are rendered-action GWMs of the "GWM-MPC" group.
        "action_input": ("keyframe joint positions and gripper commands (encode_actions)" if ac
                         else "rendered-action clip (encode_clips)"),
        **({"compares_with": "GWM ablation", "paper_row": "GWM-MPC-AC"} if ac else {}),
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
