#!/usr/bin/python3
"""Train the chunk policy (model.py) on the training split of `wiser demos`.

    wiser demos --out /data/demos --split train --jobs 2
    /usr/bin/python3 policies/python/examples/chunk_policy/train.py --demos /data/demos \\
        --config policies/python/examples/chunk_policy/configs/scratch.json --out /data/policy

Writes into --out: policy.pt (weights, configuration, vocabulary, normalisation: all serve.py
needs), train_log.jsonl (losses as training goes), manifest.json (data digest, seed, git revision,
library versions, losses, wall times, the command that re-makes it). Everything is written under a
temporary name and renamed when complete.

Only the TRAIN split is read. Validation holds out demonstration starts (data.val_episodes) of every
training task and, optionally, whole train-split categories (data.val_categories): choose
hyperparameters on those, never on the test split. Deterministic for a given configuration, seed,
demonstration set, thread count and library build.
"""
import argparse
import json
import math
import os
import platform
import sys
import time

# OpenMP threads that sleep while they wait instead of spinning: on a machine whose cores are
# shared (this one often is), spinning threads made a 2-thread training step 5 times slower.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "..", ".."))  # the repository root: mini
import config as config_lib  # noqa: E402
import data as data_lib  # noqa: E402
from mini.provenance import revision as git_revision, sha256_file, write_json  # noqa: E402
from model import ARM_JOINTS, ChunkPolicyNet, describe, save_checkpoint  # noqa: E402
from text import TextInputs  # noqa: E402


def blas_library():
    """The BLAS this process multiplies matrices with (Debian's python3-torch calls libblas.so.3,
    which the alternatives system points at the reference BLAS or at OpenBLAS)."""
    try:
        with open("/proc/self/maps") as f:
            paths = {line.split()[-1] for line in f if "blas" in line}
    except OSError:
        return "unknown"
    for path in sorted(paths):
        if "openblas" in path or "blis" in path or "mkl" in path:
            return os.path.realpath(path)
    return next((os.path.realpath(p) for p in sorted(paths) if "libblas" in p), "unknown")


class LineWriter:
    """tqdm's output for a log file: every redraw becomes one whole line (no carriage returns)."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text):
        text = text.replace("\r", "").replace("\x1b[A", "").strip()
        if text:
            self.stream.write(text + "\n")

    def flush(self):
        self.stream.flush()


def progress_bar(total, desc):
    """tqdm on a terminal; in a log, one whole line a minute."""
    import tqdm
    if sys.stderr.isatty():
        return tqdm.tqdm(total=total, desc=desc, file=sys.stderr, dynamic_ncols=True)
    tqdm.tqdm.monitor_interval = 0  # its monitor thread would add lines between the minutes
    return tqdm.tqdm(total=total, desc=desc, file=LineWriter(sys.stderr), mininterval=60,
                     ncols=100)


class Batches:
    """Training samples: (trajectory, frame) pairs -> tensors. Frame t pairs the images and state
    observed before action t with actions t .. t+H-1 (the last action repeated past the end)."""

    def __init__(self, demos, text_rows, horizon, shift_px):
        self.d, self.text_rows, self.horizon, self.shift = demos, text_rows, horizon, shift_px

    def make(self, traj, frame, rng=None):
        d, h = self.d, self.horizon
        main, wrist = d.main[traj, frame], d.wrist[traj, frame]
        if rng is not None and self.shift > 0:
            main, wrist = shift(main, self.shift, rng), shift(wrist, self.shift, rng)
        future = np.minimum(frame[:, None] + np.arange(h)[None, :], d.frames - 1)
        actions = d.actions[traj[:, None], future]                 # (B, H, 8)
        state = d.state[traj, frame]                               # (B, 9)
        return {
            "main": torch.from_numpy(np.ascontiguousarray(main)),
            "wrist": torch.from_numpy(np.ascontiguousarray(wrist)),
            "state": torch.from_numpy(state),
            "text": self.text_rows[torch.from_numpy(traj)],
            "delta": torch.from_numpy(actions[..., :ARM_JOINTS] - state[:, None, :ARM_JOINTS]),
            "open": torch.from_numpy((actions[..., ARM_JOINTS] > 0).astype(np.float32)),
        }


def shift(images, px, rng):
    """Random translation by up to `px` pixels (edge pixels repeated), one offset per image."""
    b, h, w, _ = images.shape
    padded = np.pad(images, ((0, 0), (px, px), (px, px), (0, 0)), mode="edge")
    dy = rng.integers(0, 2 * px + 1, b)
    dx = rng.integers(0, 2 * px + 1, b)
    return np.stack([padded[i, dy[i]:dy[i] + h, dx[i]:dx[i] + w] for i in range(b)])


def statistics(demos, trajs, horizon):
    """Mean and std of the state and of the arm offsets a[t+k] - q[t] per (k, joint), over every
    frame of the training trajectories."""
    states = demos.state[trajs]                                     # (N, T, 9)
    t = np.arange(demos.frames)
    future = np.minimum(t[:, None] + np.arange(horizon)[None, :], demos.frames - 1)  # (T, H)
    arm = demos.actions[trajs][:, :, :ARM_JOINTS]                   # (N, T, 7)
    delta = arm[:, future] - states[:, :, None, :ARM_JOINTS]        # (N, T, H, 7)
    flat_state = states.reshape(-1, states.shape[-1]).astype(np.float64)
    flat_delta = delta.reshape(-1, horizon, ARM_JOINTS).astype(np.float64)
    floor = 1e-3
    return (torch.tensor(flat_state.mean(0), dtype=torch.float32),
            torch.tensor(np.maximum(flat_state.std(0), floor), dtype=torch.float32),
            torch.tensor(flat_delta.mean(0), dtype=torch.float32),
            torch.tensor(np.maximum(flat_delta.std(0), floor), dtype=torch.float32))


def losses(net, batch, gripper_weight):
    arm, logit = net(batch["main"], batch["wrist"], batch["state"], batch["text"])
    target = (batch["delta"] - net.delta_mean) / net.delta_std
    l1 = (arm - target).abs().mean()
    bce = F.binary_cross_entropy_with_logits(logit, batch["open"])
    return l1 + gripper_weight * bce, l1, bce, arm, logit


@torch.no_grad()
def validate(net, batches, samples, replan_steps, gripper_weight, batch_size=256):
    """Losses on fixed held-out frames, and two figures in physical units: the mean absolute arm
    error (rad) over the rows wiser executes, and the gripper rows predicted right."""
    net.eval()
    total = {"loss": 0.0, "l1": 0.0, "bce": 0.0, "arm_err_rad": 0.0, "gripper_acc": 0.0}
    n = 0
    traj, frame = samples
    for s in range(0, len(traj), batch_size):
        b = batches.make(traj[s:s + batch_size], frame[s:s + batch_size])
        loss, l1, bce, arm, logit = losses(net, b, gripper_weight)
        k = len(b["state"])
        pred = net.delta_mean + net.delta_std * arm
        total["loss"] += float(loss) * k
        total["l1"] += float(l1) * k
        total["bce"] += float(bce) * k
        total["arm_err_rad"] += float((pred - b["delta"])[:, :replan_steps].abs().mean()) * k
        total["gripper_acc"] += float(((logit > 0).float() == b["open"])[:, :replan_steps]
                                      .float().mean()) * k
        n += k
    net.train()
    return {key: round(v / n, 6) for key, v in total.items()}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", required=True, help="folder written by `wiser demos` (its train "
                        "split is read)")
    parser.add_argument("--out", required=True, help="output folder (policy.pt, manifest.json, "
                        "train_log.jsonl)")
    parser.add_argument("--config", help="configuration JSON (keys: config.py); default: the "
                        "defaults")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one configuration value, e.g. --set train.steps=100")
    parser.add_argument("--cache", help="folder of the reduced demonstrations (default: "
                        "DEMOS/cache-chunk-policy-MAINHxMAINW-WRISTHxWRISTW)")
    parser.add_argument("--jobs", type=int, default=2, help="processes reducing the "
                        "demonstrations (default 2)")
    args = parser.parse_args(argv)
    try:
        config = config_lib.load(args.config, args.set)
    except (ValueError, OSError) as error:
        parser.error(str(error))
    try:
        return train(config, args)
    except ValueError as error:  # bad data or settings, with a message that says which
        print(f"train: {error}", file=sys.stderr)
        return 1


def warmup_steps(t):
    """The warm-up the schedule uses: train.warmup_steps, or a tenth of train.steps when the
    configured warm-up is more than half the run (a short run, e.g. --set train.steps=100, would
    otherwise never reach its learning rate); says so on stderr."""
    if t["warmup_steps"] <= t["steps"] // 2:
        return t["warmup_steps"]
    used = t["steps"] // 10
    print(f"train: train.warmup_steps {t['warmup_steps']} is more than half of train.steps "
          f"{t['steps']}; warming up for {used} steps instead (set train.warmup_steps to choose)",
          file=sys.stderr, flush=True)
    return used


def split_trajectories(demos, d, demos_dir):
    """The training trajectories and the held-out sets data.val_episodes / data.val_categories
    name: (training categories, training ids, {set name: ids}). Raises ValueError naming a bad
    category or an empty training set."""
    categories = d["categories"] or demos.categories()
    unknown = sorted(set(categories) - set(demos.categories()))
    if unknown:
        raise ValueError(f"data.categories {unknown} are not in {demos_dir}; present: "
                         f"{', '.join(demos.categories())}")
    train_cats = [c for c in categories if c not in d["val_categories"]]
    train_ids = demos.trajectories(categories=train_cats, exclude_episodes=d["val_episodes"])
    if d["trajectories"] is not None:
        train_ids = train_ids[:int(d["trajectories"])]
    val_sets = {}
    if d["val_episodes"]:
        val_sets["val_starts"] = demos.trajectories(categories=train_cats,
                                                    episodes=d["val_episodes"])
    if d["val_categories"]:
        val_sets["val_categories"] = demos.trajectories(categories=d["val_categories"])
    val_sets = {k: v for k, v in val_sets.items() if len(v)}
    if len(train_ids) == 0:
        raise ValueError("no training trajectories left after the hold-outs")
    return train_cats, train_ids, val_sets


def make_net(config, demos, train_ids):
    """The network, its text inputs and the rows of every demonstration's instruction, with the
    normalisation statistics of the training trajectories."""
    m = config["model"]
    instructions = [demos.meta[i]["instruction"] for i in train_ids]
    text = TextInputs.for_training(config, instructions)
    text_rows = text([mm["instruction"] for mm in demos.meta])
    vocab_size = None if text.vocab is None else len(text.vocab.words)
    net = ChunkPolicyNet(m, vocab_size=vocab_size, text_feature_dim=text.feature_dim())
    stats = statistics(demos, train_ids, m["horizon"])
    net.state_mean.copy_(stats[0])
    net.state_std.copy_(stats[1])
    net.delta_mean.copy_(stats[2])
    net.delta_std.copy_(stats[3])
    print(f"train: parameters {describe(net)}", file=sys.stderr, flush=True)
    return net, text, text_rows, vocab_size


def lr_schedule(t, warmup):
    """Linear warm-up over `warmup` steps, then cosine from train.lr to train.min_lr."""
    def lr_at(step):
        if step < warmup:
            return t["lr"] * (step + 1) / warmup
        span = max(1, t["steps"] - warmup)
        cos = 0.5 * (1 + math.cos(math.pi * min(1.0, (step - warmup) / span)))
        return t["min_lr"] + (t["lr"] - t["min_lr"]) * cos
    return lr_at


def optimise(net, config, demos, batches, train_ids, val_samples, lr_at, log_path):
    """The training loop; writes log_path (atomically, at the end). Returns (validation history,
    final loss EMA, final loss, seconds). Raises ValueError on a loss that is not finite."""
    t = config["train"]
    rng = np.random.default_rng(config["seed"])
    optimizer = torch.optim.AdamW(net.parameters(), lr=t["lr"], weight_decay=t["weight_decay"],
                                  foreach=True)
    log = open(log_path + ".partial", "w")
    replan = config["serve"]["replan_steps"]
    history = []
    ema = value = None
    train_start = time.monotonic()
    bar = progress_bar(t["steps"], "train")
    for step in range(t["steps"]):
        for group in optimizer.param_groups:
            group["lr"] = lr_at(step)
        traj = rng.choice(train_ids, t["batch_size"])
        frame = rng.integers(0, demos.frames, t["batch_size"])
        loss, l1, bce, _, _ = losses(net, batches.make(traj, frame, rng), t["gripper_weight"])
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), t["grad_clip"])
        optimizer.step()
        value = float(loss)
        if not math.isfinite(value):
            raise ValueError(f"the loss is {value} at step {step}; lower train.lr")
        ema = value if ema is None else 0.98 * ema + 0.02 * value
        done = step + 1
        if done % 50 == 0 or done == t["steps"]:
            row = {"step": done, "loss": round(value, 6), "loss_ema": round(ema, 6),
                   "l1": round(float(l1), 6), "bce": round(float(bce), 6),
                   "lr": round(lr_at(step), 8),
                   "elapsed_s": round(time.monotonic() - train_start, 1)}
            if done % t["eval_every"] == 0 or done == t["steps"]:
                for name, samples in val_samples.items():
                    row[name] = validate(net, batches, samples, replan, t["gripper_weight"])
                bar.set_postfix_str(" ".join(f"{k} {row[k]['loss']:.3f}" for k in val_samples))
                history.append(row)
            log.write(json.dumps(row, sort_keys=True) + "\n")
            log.flush()
        bar.set_description(f"train loss {ema:.4f}", refresh=False)
        bar.update(1)
    bar.close()
    log.close()
    os.replace(log_path + ".partial", log_path)
    return history, ema, value, time.monotonic() - train_start


def train(config, args):
    t_start = time.monotonic()
    load_start = os.getloadavg()
    revision = git_revision()  # the code that trains, not whatever is checked out at the end
    blas = blas_library()
    if "/blas/" in blas:
        print(f"train: matrix products go through the reference BLAS ({blas}); with OpenBLAS "
              "(Debian: libopenblas0-openmp, which scripts/install-deps.sh installs) training is "
              "about 4.5 times faster", file=sys.stderr)
    d, m, t = config["data"], config["model"], config["train"]
    torch.set_num_threads(t["threads"])
    torch.manual_seed(config["seed"])
    torch.use_deterministic_algorithms(True)
    os.makedirs(args.out, exist_ok=True)
    cache = args.cache or os.path.join(
        args.demos, "cache-chunk-policy-{}x{}-{}x{}".format(*d["main_size"], *d["wrist_size"]))
    cache_info = data_lib.prepare(args.demos, cache, d["main_size"], d["wrist_size"], args.jobs)
    prepare_s = time.monotonic() - t_start
    demos = data_lib.Demonstrations(cache)
    train_cats, train_ids, val_sets = split_trajectories(demos, d, args.demos)
    print(f"train: {len(train_ids)} training trajectories ({len(train_cats)} categories), "
          + ", ".join(f"{k} {len(v)}" for k, v in val_sets.items()), file=sys.stderr, flush=True)
    net, text, text_rows, vocab_size = make_net(config, demos, train_ids)

    batches = Batches(demos, text_rows, m["horizon"], t["shift_px"])
    val_rng = np.random.default_rng(config["seed"] + 1)
    val_samples = {k: (val_rng.choice(v, t["val_samples"]),
                       val_rng.integers(0, demos.frames, t["val_samples"]))
                   for k, v in val_sets.items()}
    warmup = warmup_steps(t)
    history, ema, value, train_s = optimise(net, config, demos, batches, train_ids, val_samples,
                                            lr_schedule(t, warmup),
                                            os.path.join(args.out, "train_log.jsonl"))

    checkpoint = os.path.join(args.out, "policy.pt")
    extra = {"text_feature_dim": text.feature_dim(),
             "text_model_sha256": None if text.mini is None else text.mini.sha256}
    save_checkpoint(checkpoint + ".partial", net, config, text.vocab, extra)
    os.replace(checkpoint + ".partial", checkpoint)
    final = history[-1] if history else {}
    manifest = {
        "schema_version": 1,
        "name": config["name"],
        "config": config,
        "seed": config["seed"],
        "warmup_steps_used": warmup,
        "git_revision": revision,
        "command": [sys.executable, os.path.abspath(__file__), "--demos", args.demos, "--out",
                    args.out] + (["--config", os.path.abspath(args.config)] if args.config else [])
                   + [x for s in args.set for x in ("--set", s)],
        "data": {"demos": os.path.abspath(args.demos), "source_digest": cache_info["source_digest"],
                 "cache": os.path.abspath(cache), "main_size": d["main_size"],
                 "wrist_size": d["wrist_size"], "train_trajectories": int(len(train_ids)),
                 "train_categories": train_cats,
                 "held_out": {k: int(len(v)) for k, v in val_sets.items()},
                 "train_frames": int(len(train_ids) * demos.frames),
                 "vocabulary": vocab_size},
        "text_encoder": {"kind": m["text_encoder"],
                         "model": config["mini"]["model"] or None,
                         "model_sha256": extra["text_model_sha256"]},
        "parameters": json.loads(describe(net)),
        "losses": {"final_train_loss_ema": round(ema, 6), "final_train_loss": round(value, 6),
                   **{k: final[k] for k in val_samples if k in final}},
        "timing": {"prepare_s": round(prepare_s, 1), "train_s": round(train_s, 1),
                   "total_s": round(time.monotonic() - t_start, 1),
                   "steps_per_s": round(t["steps"] / train_s, 3),
                   "loadavg_start": [round(x, 2) for x in load_start],
                   "loadavg_end": [round(x, 2) for x in os.getloadavg()]},
        "environment": {"python": platform.python_version(), "torch": torch.__version__,
                        "numpy": np.__version__, "threads": torch.get_num_threads(), "blas": blas,
                        "host": platform.node(), "cpus": os.cpu_count()},
        "checkpoint": {"file": "policy.pt", "sha256": sha256_file(checkpoint)},
    }
    write_json(os.path.join(args.out, "manifest.json"), manifest, sort_keys=True)
    print(f"train: {t['steps']} steps in {train_s:.0f} s ({t['steps'] / train_s:.2f} steps/s); "
          f"final loss {ema:.4f}"
          + "".join(f", {k} {final[k]['loss']:.4f} (arm {final[k]['arm_err_rad']:.4f} rad, "
                    f"gripper {final[k]['gripper_acc']:.3f})" for k in val_samples if k in final)
          + f"; wrote {checkpoint}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
