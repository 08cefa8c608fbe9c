"""Pretrain wiser-mini on the corpus and export it for the C++ `mini` backend.

    /usr/bin/python3 -m mini.train --corpus DIR --knowledge K.json --out mini/weights

writes OUT/wiser-mini.pt (TorchScript, what `wiser eval --backend mini`
loads), OUT/manifest.json (sources and their Debian versions, corpus and
knowledge digests, seed, revision, wall time, losses, the command),
OUT/train_log.jsonl and OUT/loss.png. Deterministic from --seed on a given
thread count (--threads, default 2).

Every step draws, from the training scenes (all but the last --val-scenes):
  - locator: frames with their TCP and ground-point pixels (cross-entropy over
    heatmap cells plus a small L1 on the expected points);
  - colour: glimpses of cubes (at rest, or held at the TCP) against colour
    captions, a symmetric contrastive loss (same colour name = positive);
  - picture: glimpses of pictures (at their centre, or at the ground point
    under a held cube) against knowledge captions, the same loss;
  - position: the slot of the cube a reaching gripper is over, from the
    ground point, and from position captions (cross-entropy over 4 slots);
  - gates: whether each caption speaks of a colour, a picture, a position.
Validation (the held-out scenes, same kinds of frames) is the retrieval a
planner needs: among a scene's 4 cubes / 3 pictures / 4 slots, which caption
matches the frame, through the full model (located glimpses).
"""

import argparse
import json
import math
import os
import random
import sys
import time
from typing import Dict, List

import numpy as np
import torch
import torch.nn.functional as F

from mini import corpus as corpus_lib
from mini import language
from mini import model as model_lib
from mini.provenance import command, revision, sha256_file, state_sha256, write_json


def vocabulary_texts(pictures: Dict[str, dict], colours: Dict[str, list], seed: int) -> List[str]:
    """The texts the piece vocabulary is counted on: the knowledge table and a large sample of
    the corpus language (mini/language.py), never the catalog."""
    texts: List[str] = []
    for p in pictures.values():
        texts += p["texts"] + [p["name"]]
    texts += list(colours)
    sample = language.sample_phrases(list(pictures.values()), list(colours), 20000, seed)
    rng = random.Random(seed)
    texts += [language.pick_prompt(rng, t) for t in sample["position"] + sample["colour"]]
    texts += [language.place_prompt(rng, t) for t in sample["picture"]]
    texts += [t.replace("{c}", "").replace("{t}", "") for t in corpus_lib.BOTH_TEMPLATES]
    return texts


def build_pieces(texts: List[str], max_pieces: int, min_count: int) -> Dict[str, int]:
    """Piece -> id (from 1): every whole word, and the character n-grams seen at least
    `min_count` times, the most frequent first, at most `max_pieces` in all."""
    counts: Dict[str, int] = {}
    words = set()
    for t in texts:
        for w in model_lib.tokenize(t):
            words.add("<" + w + ">")
            for p in model_lib.word_pieces(w):
                counts[p] = counts.get(p, 0) + 1
    keep = [p for p in counts if p in words or counts[p] >= min_count]
    keep = sorted(keep, key=lambda p: (-counts[p], p))[:max_pieces]
    return {p: i + 1 for i, p in enumerate(sorted(keep))}


def contrastive(a: torch.Tensor, b: torch.Tensor, labels: List[str], scale: torch.Tensor) -> torch.Tensor:
    """Symmetric InfoNCE; rows with the same label are all positives."""
    logits = scale * a @ b.t()
    same = torch.tensor([[x == y for y in labels] for x in labels], dtype=torch.float32)
    target = same / same.sum(dim=1, keepdim=True)
    return 0.5 * (-(target * F.log_softmax(logits, 1)).sum(1).mean()
                  - (target * F.log_softmax(logits.t(), 1)).sum(1).mean())


class Trainer:
    def __init__(self, args, corpus: corpus_lib.Corpus, pictures, colours, pieces):
        self.args = args
        self.c = corpus
        self.pictures = pictures
        self.colours = colours
        self.rng = np.random.default_rng(args.seed)
        self.text_rng = random.Random(args.seed)
        n_scenes = len(corpus.scenes)
        self.val_from = n_scenes - args.val_scenes
        rows = np.arange(len(corpus))
        self.train_rows = rows[corpus.scene_of < self.val_from]
        self.val_rows = rows[corpus.scene_of >= self.val_from]
        self.frames = torch.from_numpy(corpus.frames)  # uint8 (N, 112, 224, 3)
        self.model = model_lib.WiserMini(pieces, args.locator_width, args.colour_width,
                                         args.picture_width, args.text_width, args.text_layers)
        self.facts = language.count_facts(pictures.values())
        self.id_cache: Dict[str, torch.Tensor] = {}
        self.word_cache: Dict[str, List[int]] = {}
        # The piece table: a piece's row only learns on the steps its word is drawn, so
        # it gets a larger step (and no weight decay).
        tables = [self.model.text.table.weight]
        others = [q for q in self.model.parameters() if all(q is not t for t in tables)]
        self.opt = torch.optim.AdamW(others, lr=args.lr, weight_decay=1e-4)
        self.opt_table = torch.optim.SparseAdam(tables, lr=args.lr * args.table_lr_scale)
        self.reach_rows = self.train_rows[[corpus.mode[r] == "reach" for r in self.train_rows]]
        self.under_rows = self.train_rows[corpus.under[self.train_rows] >= 0]
        self.held_rows = self.train_rows[corpus.held[self.train_rows] >= 0]

    def text_ids(self, texts: List[str]) -> torch.Tensor:
        """model.text.ids with a cache per text (captions repeat), padded to one tensor."""
        rows = []
        for t in texts:
            ids = self.id_cache.get(t)
            if ids is None:
                # model.text.ids([t])[0], with the pieces of each word looked up once.
                words = []
                for w in model_lib.tokenize(t)[:self.model.text.max_words]:
                    if w not in self.word_cache:
                        self.word_cache[w] = self.model.text.word_ids(w) or [-1]
                    words.append(self.word_cache[w])
                ids = torch.zeros(max(1, len(words)), max([1] + [len(w) for w in words]),
                                  dtype=torch.long)
                for j, w in enumerate(words):
                    ids[j, :len(w)] = torch.tensor(w)
                if len(self.id_cache) < 400000:
                    self.id_cache[t] = ids
            rows.append(ids)
        length = max(r.shape[0] for r in rows)
        most = max(r.shape[1] for r in rows)
        out = torch.zeros(len(rows), length, most, dtype=torch.long)
        for i, r in enumerate(rows):
            out[i, :r.shape[0], :r.shape[1]] = r
        return out

    def float_frames(self, rows: np.ndarray) -> torch.Tensor:
        return self.frames[torch.from_numpy(rows)].permute(0, 3, 1, 2).float() / 255.0

    def local_glimpse(self, rows: np.ndarray, centres: torch.Tensor, size, samples) -> torch.Tensor:
        """model.glimpse on the frames `rows`, reading only a window around each centre."""
        wh, ww = int(size[0]) + 8, int(size[1]) + 8
        windows = torch.zeros(len(rows), wh, ww, 3, dtype=torch.uint8)
        local = torch.zeros_like(centres)
        fh, fw = self.frames.shape[1], self.frames.shape[2]
        for k, r in enumerate(rows):
            x0 = int(round(float(centres[k, 0]))) - ww // 2
            y0 = int(round(float(centres[k, 1]))) - wh // 2
            xa, xb, ya, yb = max(x0, 0), min(x0 + ww, fw), max(y0, 0), min(y0 + wh, fh)
            if xa < xb and ya < yb:
                windows[k, ya - y0:yb - y0, xa - x0:xb - x0] = self.frames[r, ya:yb, xa:xb]
            local[k, 0] = centres[k, 0] - x0
            local[k, 1] = centres[k, 1] - y0
        x = windows.permute(0, 3, 1, 2).float() / 255.0
        return model_lib.glimpse(x, local, size, samples)

    def slot_of_nearest(self, r: int) -> int:
        px = self.c.cubes_px[r]
        nearest = int(np.argmin(np.abs(px[:, 0] - self.c.ground[r, 0]) + np.abs(px[:, 1] - self.c.ground[r, 1])))
        return self.c.slot_order(int(self.c.scene_of[r])).index(nearest)

    def colour_batch(self, n: int):
        rows, centres, names = [], [], []
        for _ in range(n):
            if self.rng.random() < 0.5 and len(self.held_rows):
                r = int(self.rng.choice(self.held_rows))
                i, px = int(self.c.held[r]), self.c.tcp[r]
            else:
                r = int(self.rng.choice(self.train_rows))
                i = int(self.rng.integers(4))
                if self.c.held[r] == i:
                    px = self.c.tcp[r]
                else:
                    px = self.c.cubes_px[r, i]
            rows.append(r)
            centres.append(px + self.rng.normal(0, 1.5, 2))
            names.append(self.c.scenes[self.c.scene_of[r]]["cubes"][i]["colour"])
        return np.array(rows), torch.tensor(np.array(centres), dtype=torch.float32), names

    def picture_batch(self, n: int):
        rows, centres, ids = [], [], []
        for _ in range(n):
            if self.rng.random() < 0.5 and len(self.under_rows):
                r = int(self.rng.choice(self.under_rows))
                j, px = int(self.c.under[r]), self.c.ground[r] + self.rng.normal(0, 2.0, 2)
            else:
                r = int(self.rng.choice(self.train_rows))
                j = int(self.rng.integers(3))
                px = np.array(self.c.scenes[self.c.scene_of[r]]["pictures"][j]["centre_px"])
                px = px + self.rng.normal(0, 4.0, 2)
            rows.append(r)
            centres.append(px)
            ids.append(self.c.scenes[self.c.scene_of[r]]["pictures"][j]["id"])
        return np.array(rows), torch.tensor(np.array(centres), dtype=torch.float32), ids

    def step(self) -> Dict[str, float]:
        a, m, t = self.args, self.model, self.text_rng
        m.train()
        losses = {}
        # Locator.
        rows = self.rng.choice(self.train_rows, a.locator_batch)
        heat = m.locator(self.float_frames(rows))
        targets = torch.tensor(np.stack([self.c.tcp[rows], self.c.ground[rows]], 1))  # (B, 2, 2)
        cu = (targets[..., 0] / (model_lib.FRAME_W / model_lib.HEAT_W)).long().clamp(0, model_lib.HEAT_W - 1)
        cv = (targets[..., 1] / (model_lib.FRAME_H / model_lib.HEAT_H)).long().clamp(0, model_lib.HEAT_H - 1)
        # Soft targets: a Gaussian of one cell around each true point.
        gu = torch.arange(model_lib.HEAT_W, dtype=torch.float32) + 0.5
        gv = torch.arange(model_lib.HEAT_H, dtype=torch.float32) + 0.5
        tu = (targets[..., 0] / (model_lib.FRAME_W / model_lib.HEAT_W)).unsqueeze(-1)
        tv = (targets[..., 1] / (model_lib.FRAME_H / model_lib.HEAT_H)).unsqueeze(-1)
        g = torch.exp(-0.5 * ((gv - tv) ** 2).unsqueeze(-1) - 0.5 * ((gu - tu) ** 2).unsqueeze(-2))
        g = g / g.sum(dim=(2, 3), keepdim=True).clamp(min=1e-12)
        inside = ((cu == cu.clamp(1, model_lib.HEAT_W - 2)) & (cv == cv.clamp(1, model_lib.HEAT_H - 2))).float()
        logp = F.log_softmax(heat.flatten(2), dim=2).reshape_as(heat)
        losses["locator"] = -((g * logp).sum(dim=(2, 3)) * inside).sum() / inside.sum().clamp(min=1.0)
        points = model_lib.heat_to_points(heat)
        losses["locator_px"] = 0.05 * ((points - targets).abs().sum(2) * inside).sum() / inside.sum().clamp(min=1.0)
        # Colour.
        rows, centres, names = self.colour_batch(a.batch)
        crops = self.local_glimpse(rows, centres, model_lib.COLOUR_GLIMPSE, model_lib.COLOUR_SAMPLES)
        img = m.colour_tower(crops)
        texts = [corpus_lib.colour_caption(t, n) for n in names]
        tc, _, _, tg_c = m.text.parts(self.text_ids(texts), False)
        scale = m.logit_scale.exp().clamp(max=100.0)
        losses["colour"] = contrastive(img, tc, names, scale)
        # Picture.
        rows, centres, ids = self.picture_batch(a.batch)
        crops = self.local_glimpse(rows, centres, model_lib.PICTURE_GLIMPSE,
                                   model_lib.PICTURE_SAMPLES)
        img = m.picture_tower(crops)
        texts = [corpus_lib.picture_caption(t, self.pictures[i], self.facts) for i in ids]
        _, tp, _, tg_p = m.text.parts(self.text_ids(texts), False)
        losses["picture"] = contrastive(img, tp, ids, scale)
        # Position.
        rows = self.rng.choice(self.reach_rows, a.batch // 2)
        slots = torch.tensor([self.slot_of_nearest(int(r)) for r in rows])
        ground = torch.tensor(self.c.ground[rows]) + torch.randn(len(rows), 2) * 1.5
        losses["position_image"] = F.cross_entropy(m.position_head(ground), slots)
        # The position language is the richest part of the corpus: its own, larger batch.
        text_slots = torch.from_numpy(self.rng.integers(0, model_lib.SLOTS, a.position_text_batch))
        texts = [corpus_lib.position_caption(t, int(s)) for s in text_slots]
        _, _, ts, tg_s = m.text.parts(self.text_ids(texts))
        losses["position_text"] = F.cross_entropy(ts, text_slots)
        # Gates: colour, picture and position captions, and captions of both.
        both = []
        for _ in range(a.batch // 4):
            scene = self.c.scenes[int(self.rng.integers(self.val_from))]
            pic = self.pictures[scene["pictures"][int(self.rng.integers(3))]["id"]]
            both.append(t.choice(corpus_lib.BOTH_TEMPLATES).format(
                c=scene["cubes"][int(self.rng.integers(4))]["colour"],
                t=language.picture_text(t, pic, self.facts)))
        tg_b = m.text.parts(self.text_ids(both), False)[3]
        gates = torch.cat([tg_c, tg_p, tg_s, tg_b]).clamp(1e-6, 1 - 1e-6)
        want = torch.cat([torch.tensor([[1.0, 0, 0]]).expand(len(tg_c), 3),
                          torch.tensor([[0, 1.0, 0]]).expand(len(tg_p), 3),
                          torch.tensor([[0, 0, 1.0]]).expand(len(tg_s), 3),
                          torch.tensor([[1.0, 1.0, 0]]).expand(len(tg_b), 3)])
        losses["gates"] = F.binary_cross_entropy(gates, want)
        total = sum(losses.values())
        self.opt.zero_grad()
        self.opt_table.zero_grad()
        total.backward()
        self.opt.step()
        self.opt_table.step()
        out = {k: float(v) for k, v in losses.items()}
        out["total"] = float(total)
        return out

    @torch.no_grad()
    def validate(self) -> Dict[str, float]:
        """Retrieval through the full model on the held-out scenes' frames; and the text side
        alone on phrases drawn with a seed of their own (the slot a position phrase names, the
        colour and picture a phrase names among four and three)."""
        m = self.model
        m.eval()
        vrng = random.Random(12345)
        self.val_position_slots = m.text.parts(m.text.ids(
            ["the cube " + ["at the left end", "second from the left", "second from the right",
                            "at the right end"][s] for s in range(4)]))[2]
        text_hits = []
        for _ in range(200):
            slot = vrng.randrange(4)
            phrase = corpus_lib.position_caption(vrng, slot)
            text_hits.append(int(m.text.parts(m.text.ids([phrase]))[2].argmax()) == slot)
        rows = self.val_rows
        colour, picture, slots, points = [], [], [], []
        for i in range(0, len(rows), 64):
            c, p, s, pt = m.frame_parts(self.float_frames(rows[i:i + 64]))
            colour.append(c), picture.append(p), slots.append(s), points.append(pt)
        colour, picture, slots, points = (torch.cat(x) for x in (colour, picture, slots, points))
        truth = torch.tensor(np.stack([self.c.tcp[rows], self.c.ground[rows]], 1))
        err = (points - truth).norm(dim=2)
        out = {"tcp_px_error": float(err[:, 0].median()), "ground_px_error": float(err[:, 1].median())}
        hits = {"colour": [], "picture": [], "position": []}
        for k, r in enumerate(rows):
            scene = self.c.scenes[self.c.scene_of[r]]
            held, under = int(self.c.held[r]), int(self.c.under[r])
            if held >= 0:
                names = [f"the {c['colour']} cube" for c in scene["cubes"]]
                tc = m.text.parts(m.text.ids(names))[0]
                hits["colour"].append(int((tc @ colour[k]).argmax()) == held)
            if under >= 0 and self.c.mode[r] == "over":
                names = [f"the image of {self.pictures[p['id']]['name']}" for p in scene["pictures"]]
                tp = m.text.parts(m.text.ids(names))[1]
                hits["picture"].append(int((tp @ picture[k]).argmax()) == under)
            if self.c.mode[r] == "reach":
                p_img = torch.softmax(slots[k], 0)
                p_txt = torch.softmax(self.val_position_slots, 1)
                hits["position"].append(int((p_txt.sqrt() @ p_img.sqrt()).argmax()) == self.slot_of_nearest(int(r)))
        out["val_position_text_accuracy"] = float(np.mean(text_hits))
        for k, v in hits.items():
            out[f"val_{k}_accuracy"] = float(np.mean(v)) if v else float("nan")
            out[f"val_{k}_n"] = len(v)
        return out


def export(module: torch.nn.Module, out: str, name: str, log: List[dict]) -> str:
    """Scripts `module` into OUT/NAME and writes OUT/train_log.jsonl, each atomically; the path."""
    pt = os.path.join(out, name)
    torch.jit.script(module).save(pt + ".tmp")
    os.replace(pt + ".tmp", pt)
    path = os.path.join(out, "train_log.jsonl")
    with open(path + ".tmp", "w") as f:
        for e in log:
            f.write(json.dumps(e) + "\n")
    os.replace(path + ".tmp", path)
    return pt


def plot(log: List[dict], path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    steps = [e["step"] for e in log if "total" in e]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for key in ("total", "locator", "colour", "picture", "position_image", "position_text", "gates"):
        ax[0].plot(steps, [e[key] for e in log if "total" in e], label=key)
    ax[0].set_yscale("log"), ax[0].set_xlabel("step"), ax[0].set_title("training losses (smoothed)")
    ax[0].legend(fontsize=7)
    vals = [e for e in log if "val_colour_accuracy" in e]
    for key in ("val_colour_accuracy", "val_picture_accuracy", "val_position_accuracy"):
        ax[1].plot([e["step"] for e in vals], [e[key] for e in vals], marker="o", label=key)
    ax[1].set_ylim(0, 1), ax[1].set_xlabel("step"), ax[1].set_title("held-out corpus scenes")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=90)
    os.replace(path + ".tmp.png", path)


def main(argv: List[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--corpus", required=True)
    p.add_argument("--knowledge", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--steps", type=int, default=4000)
    p.add_argument("--batch", type=int, default=128)
    p.add_argument("--locator-batch", type=int, default=16)
    p.add_argument("--position-text-batch", type=int, default=128)
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--table-lr-scale", type=float, default=10.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--max-scenes", type=int, default=0)
    p.add_argument("--val-scenes", type=int, default=100)
    p.add_argument("--eval-every", type=int, default=500)
    p.add_argument("--max-pieces", type=int, default=40000)
    p.add_argument("--min-piece-count", type=int, default=3)
    p.add_argument("--text-layers", type=int, default=2)
    p.add_argument("--locator-width", type=int, default=16)
    p.add_argument("--colour-width", type=int, default=16)
    p.add_argument("--picture-width", type=int, default=16)
    p.add_argument("--text-width", type=int, default=128)
    args = p.parse_args(argv)
    started = time.time()
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    os.makedirs(args.out, exist_ok=True)
    pictures, colours = corpus_lib.load_knowledge(args.knowledge)
    corpus = corpus_lib.Corpus(args.corpus, args.max_scenes)
    if len(corpus.scenes) <= args.val_scenes:
        raise SystemExit(f"--val-scenes {args.val_scenes}: the corpus has only {len(corpus.scenes)} scenes")
    pieces = build_pieces(vocabulary_texts(pictures, colours, args.seed), args.max_pieces,
                          args.min_piece_count)
    trainer = Trainer(args, corpus, pictures, colours, pieces)
    print(f"train: {len(trainer.train_rows)} frames of {trainer.val_from} scenes, "
          f"validation {len(trainer.val_rows)} frames; {len(pieces)} word pieces; "
          f"{sum(x.numel() for x in trainer.model.parameters())} parameters", file=sys.stderr)
    def warm_cosine(s: int) -> float:
        return min(1.0, (s + 1) / 200) * 0.5 * (1 + math.cos(math.pi * min(s, args.steps) / args.steps))
    schedules = [torch.optim.lr_scheduler.LambdaLR(o, warm_cosine)
                 for o in (trainer.opt, trainer.opt_table)]
    log: List[dict] = []
    smooth: Dict[str, float] = {}
    try:
        from tqdm import tqdm
        bar = tqdm(range(args.steps), desc="wiser-mini", file=sys.stderr, mininterval=5.0)
    except ImportError:
        bar = range(args.steps)
    train_started = time.time()
    for s in bar:
        losses = trainer.step()
        for schedule in schedules:
            schedule.step()
        for k, v in losses.items():
            smooth[k] = v if k not in smooth else 0.95 * smooth[k] + 0.05 * v
        if (s + 1) % 50 == 0:
            log.append({"step": s + 1, **{k: round(v, 5) for k, v in smooth.items()}})
        if (s + 1) % args.eval_every == 0 or s + 1 == args.steps:
            v = trainer.validate()
            v["step"] = s + 1
            v["elapsed_s"] = round(time.time() - train_started, 1)
            log.append(v)
            print(json.dumps(v), file=sys.stderr)
    train_s = time.time() - train_started
    model = trainer.model.eval()
    pt = export(model, args.out, "wiser-mini.pt", log)
    plot(log, os.path.join(args.out, "loss.png"))
    with open(args.knowledge) as f:
        knowledge = json.load(f)
    final = [e for e in log if "val_colour_accuracy" in e][-1]
    manifest = {
        "model": "wiser-mini",
        "weights": "wiser-mini.pt",
        "weights_sha256": sha256_file(pt),
        "state_sha256": state_sha256(model),
        "embedding_dim": model_lib.EMBED_DIM,
        "parameters": sum(x.numel() for x in model.parameters()),
        "word_pieces": len(pieces),
        "seed": args.seed,
        "revision": revision(),
        "command": command("mini.train", argv),
        "threads": args.threads,
        "torch": torch.__version__,
        "knowledge_sha256": sha256_file(args.knowledge),
        "knowledge_sources": knowledge.get("sources", []),
        "corpus": {**corpus.header, "scenes_used": len(corpus.scenes),
                   "validation_scenes": args.val_scenes},
        "hyperparameters": {k: v for k, v in vars(args).items() if k not in ("corpus", "knowledge", "out")},
        "wall_time_s": round(time.time() - started, 1),
        "train_time_s": round(train_s, 1),
        "steps_per_s": round(args.steps / train_s, 2),
        "final_losses": {k: v for k, v in log[-2].items() if k != "step"} if len(log) > 1 else {},
        "final_validation": final,
    }
    write_json(os.path.join(args.out, "manifest.json"), manifest)
    print(f"wrote {pt} ({os.path.getsize(pt) / 1e6:.1f} MB), manifest.json, train_log.jsonl, loss.png "
          f"in {time.time() - started:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
