"""Zero-shot retrieval of wiser-mini on the task catalog (evaluation only).

    /usr/bin/python3 -m mini.probe --weights mini/weights/wiser-mini.pt --wiser build/wiser \
        [--out mini/weights/probe.json]

Renders the reset scene of every catalog scene (`wiser render --category C
--split S`), embeds each picture (a glimpse at its centre, through the
model's picture tower) and each cube (a glimpse at its centre, colour tower),
and measures:
  - pictures: for each of the 144 pictures, its literal phrase and its
    knowledge phrase against all 144 pictures (top-1 and top-5), and against
    the 3 pictures of its own scene (what a planner chooses between);
  - colours: each of the 8 colour words against the 8 colours' cubes, and
    against the 4 cubes of each scene;
  - positions: for each of the catalog's positional phrases (12 per split),
    whether the text side alone names its slot (the argmax of its slot part).
This reads the catalog; it is never training data. The model is used through
the same TorchScript file the C++ backend loads, and its scripted submodules.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from typing import Dict, List

import numpy as np
import torch

from mini import camera
from mini import model as model_lib
from mini.pooling import half_size
from mini.provenance import write_json

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

def render(wiser: str, split: str, category: str, folder: str) -> np.ndarray:
    """The main camera's reset frame of one catalog scene (`wiser render`, into folder)."""
    out = os.path.join(folder, f"{split}-{category}")
    subprocess.run([wiser, "render", "--category", category, "--split", split, "--out", out,
                    "--picture-cache", os.path.join(folder, "pictures")],
                   check=True, capture_output=True)
    import matplotlib.image
    img = matplotlib.image.imread(os.path.join(out, "main.png"))
    img = (img[..., :3] * 255).round().astype(np.uint8) if img.dtype != np.uint8 else img[..., :3]
    return img


def picture_items(catalog: dict, wiser: str, splits: List[str], folder: str):
    """The catalog's pictures of these splits with their scene frames and the scene facts of the
    renders: (items, frames (F, 224, 448, 3) uint8, facts). Each item: id
    "split/category/picture", literal, knowledge, frame, px (its centre in the half-size frame)."""
    items, frames = [], []
    facts = None
    for cat in catalog["categories"]:
        for split in splits:
            frames.append(render(wiser, split, cat["name"], folder))
            if facts is None:
                try:
                    facts = camera.load(os.path.join(folder, f"{split}-{cat['name']}"),
                                        f"{wiser} render --out DIR")
                except FileNotFoundError as e:  # a wiser older than the facts file
                    raise SystemExit(f"--wiser: {e}")
            main_camera = facts.cameras["main"]
            for j, pic in enumerate(cat[split]["pictures"]):
                items.append({"id": f"{split}/{cat['name']}/{pic['id']}", "literal": pic["literal"],
                              "knowledge": pic["knowledge"], "frame": len(frames) - 1,
                              "px": main_camera.project(facts.picture_centre(j), 2)})
    return items, np.stack(frames), facts


def picture_embeddings(m, items: List[dict], frames: np.ndarray) -> torch.Tensor:
    """The picture tower's embedding of each item's picture, a glimpse at its centre."""
    x = half_size(torch.from_numpy(frames))
    with torch.no_grad():
        pf = x[[q["frame"] for q in items]]
        pc = torch.tensor(np.array([q["px"] for q in items]), dtype=torch.float32)
        return m.picture_tower(model_lib.glimpse(pf, pc, (56.0, 104.0), (28, 52)))


def in_scene(sim: torch.Tensor, items: List[dict]) -> List[bool]:
    """For each text a (row of sim), whether its own picture is the best of its scene's."""
    out = []
    for a in range(len(items)):
        same = [b for b in range(len(items)) if items[b]["frame"] == items[a]["frame"]]
        out.append(same[int(sim[a, same].argmax())] == a)
    return out


def main(argv: List[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--weights", default=os.path.join(HERE, "weights", "wiser-mini.pt"))
    p.add_argument("--wiser", default=os.path.join(ROOT, "build", "wiser"))
    p.add_argument("--catalog", default=os.path.join(ROOT, "tasks", "catalog.json"))
    p.add_argument("--out", default="")
    p.add_argument("--manifest", default="",
                   help="also write the headline figures into this manifest's zero_shot")
    args = p.parse_args(argv)
    torch.set_num_threads(2)
    m = torch.jit.load(args.weights).eval()
    with open(args.catalog) as f:
        catalog = json.load(f)
    with tempfile.TemporaryDirectory() as tmp:
        pictures, frames, facts = picture_items(catalog, args.wiser, ["train", "test"], tmp)
    cube_items = []
    for ci, cat in enumerate(catalog["categories"]):
        for s, split in enumerate(("train", "test")):  # frames in picture_items' order
            for i, colour in enumerate(cat[split]["cubes"]):
                cube_items.append({"colour": colour, "frame": 2 * ci + s,
                                   "px": facts.cameras["main"].project(facts.cube_rest(i), 2)})
    x = half_size(torch.from_numpy(frames))
    pic_emb = picture_embeddings(m, pictures, frames)
    with torch.no_grad():
        cf = x[[q["frame"] for q in cube_items]]
        cc = torch.tensor(np.array([q["px"] for q in cube_items]), dtype=torch.float32)
        cube_emb = m.colour_tower(model_lib.glimpse(cf, cc, (20.0, 20.0), (16, 16)))
        results: Dict[str, object] = {"pictures": len(pictures)}
        for kind in ("literal", "knowledge"):
            texts = [q[kind] for q in pictures]
            _, tp, _, gates = m.text_parts(texts)  # the picture part through the second hop, if set
            sim = tp @ pic_emb.t()
            rank = (sim > sim.diag().unsqueeze(1)).sum(1)
            hits = in_scene(sim, pictures)
            results[kind] = {"top1_of_144": float((rank == 0).float().mean()),
                             "top5_of_144": float((rank < 5).float().mean()),
                             "in_scene_of_3": float(np.mean(hits)),
                             "picture_gate_mean": float(gates[:, 1].mean())}
            for split in ("train", "test"):
                idx = [a for a, q in enumerate(pictures) if q["id"].startswith(split)]
                results[kind][f"in_scene_of_3_{split}"] = float(np.mean([hits[a] for a in idx]))
            per_category = {}
            for a, q in enumerate(pictures):
                per_category.setdefault(q["id"].split("/")[1], []).append(hits[a])
            results[kind]["in_scene_of_3_per_category"] = {
                c: round(float(np.mean(v)), 3) for c, v in per_category.items()}
        names = sorted(catalog["colours"])
        tc = m.text.parts(m.text.ids([f"the {c} cube" for c in names]))[0]
        sim = cube_emb @ tc.t()
        truth = torch.tensor([names.index(q["colour"]) for q in cube_items])
        results["colours"] = {"top1_of_8": float((sim.argmax(1) == truth).float().mean())}
        cube_hits = []
        for f_ in sorted(set(q["frame"] for q in cube_items)):
            idx = [a for a, q in enumerate(cube_items) if q["frame"] == f_]
            cols = [names.index(cube_items[a]["colour"]) for a in idx]
            for k, a in enumerate(idx):  # the word of cube a against the scene's 4 cubes
                cube_hits.append(int(sim[idx, cols[k]].argmax()) == k)
        results["colours"]["in_scene_of_4"] = float(np.mean(cube_hits))
        results["colours"]["per_colour_top1"] = {
            n: float((sim.argmax(1)[truth == i] == i).float().mean()) for i, n in enumerate(names)}
        # Positional phrases, text side alone: the slot the phrase's pick prompt names.
        results["positions"] = {}
        for split in ("train", "test"):
            phrases = [(slot, p) for slot, group in enumerate(catalog["positional_phrases"][split])
                       for p in group]
            prompts = [f"Pick up the {p[4:] if p.startswith('the ') else p} from the table"
                       for _, p in phrases]
            slots = m.text.parts(m.text.ids(prompts))[2].argmax(1)
            results["positions"][f"slot_accuracy_{split}"] = float(np.mean(
                [int(slots[k]) == slot for k, (slot, _) in enumerate(phrases)]))
    text = json.dumps(results, indent=2)
    print(text)
    if args.out:
        write_json(args.out, results)
    if args.manifest:
        with open(args.manifest) as f:
            manifest = json.load(f)
        manifest["zero_shot"] = {
            "colours_in_scene_of_4": round(results["colours"]["in_scene_of_4"], 4),
            "colours_top1_of_8": round(results["colours"]["top1_of_8"], 4),
            "pictures_literal_in_scene_of_3": round(results["literal"]["in_scene_of_3"], 4),
            "pictures_knowledge_in_scene_of_3": round(results["knowledge"]["in_scene_of_3"], 4),
            "pictures_literal_top1_of_144": round(results["literal"]["top1_of_144"], 4),
            "pictures_knowledge_top1_of_144": round(results["knowledge"]["top1_of_144"], 4),
            "positions_slot_accuracy_train": round(results["positions"]["slot_accuracy_train"], 4),
            "positions_slot_accuracy_test": round(results["positions"]["slot_accuracy_test"], 4),
        }
        write_json(args.manifest, manifest)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
