"""The wiser-mini corpus: frames rendered by `wiser corpus`, captions made here.

`wiser corpus` (benchmark/cli/corpus_command.cc) renders the frames and
writes one label record per frame: where the TCP, the point below it, the
cubes and the pictures are in the image, which cube is held, which picture is
under the gripper. This module loads them and makes the captions: template
sentences about what is where, what is held, what is placed on what, what
the picture shows and what is known about it (the knowledge table,
mini/knowledge.py), and about where a cube is in the row; the phrases come
from mini/language.py.

Nothing here reads the task catalog. The language is general English about
table-top scenes, written from grammar and the knowledge table.

    /usr/bin/python3 -m mini.corpus captions --corpus DIR --knowledge K.json
        writes DIR/captions.jsonl: one caption per frame (for reading the corpus)
"""

import argparse
import json
import os
import random
import sys
from typing import Dict, List, Tuple

import numpy as np

from mini import language

BOTH_TEMPLATES = [
    "the {c} cube is held over {t}", "the robot holds the {c} block above a picture of {t}",
    "the {c} cube sits on the image of {t}", "a {c} cube placed on {t}",
    "pick up the {c} cube and put it on {t}", "move the {c} block onto the card showing {t}",
]


def load_knowledge(path: str) -> Tuple[Dict[str, dict], Dict[str, List[int]]]:
    with open(path) as f:
        k = json.load(f)
    pictures = {p["id"]: p for p in k["pictures"]}
    colours = {c["name"]: c["rgb"] for c in k["colours"]}
    return pictures, colours


class Corpus:
    """All frames of a corpus folder in memory, with their labels (frame pixels: 224 x 112)."""

    def __init__(self, folder: str, max_scenes: int = 0):
        with open(os.path.join(folder, "corpus.json")) as f:
            self.header = json.load(f)
        n = self.header["scenes"] if max_scenes <= 0 else min(max_scenes, self.header["scenes"])
        fpp = self.header["frames_per_scene"]
        w, h, s = self.header["frame_width"], self.header["frame_height"], self.header["pixel_scale"]
        self.frames = np.zeros((n * fpp, h, w, 3), dtype=np.uint8)
        self.scene_of = np.repeat(np.arange(n), fpp)
        self.tcp = np.zeros((n * fpp, 2), np.float32)
        self.ground = np.zeros((n * fpp, 2), np.float32)
        self.cubes_px = np.zeros((n * fpp, 4, 2), np.float32)
        self.held = np.zeros(n * fpp, np.int64)
        self.under = np.zeros(n * fpp, np.int64)
        self.mode: List[str] = []
        self.scenes: List[dict] = []
        for i in range(n):
            base = os.path.join(folder, "scenes", f"{i:06d}")
            with open(base + ".json") as f:
                scene = json.load(f)
            raw = np.fromfile(base + ".rgb", dtype=np.uint8)
            self.frames[i * fpp:(i + 1) * fpp] = raw.reshape(fpp, h, w, 3)
            for j, lab in enumerate(scene["frames"]):
                r = i * fpp + j
                self.tcp[r] = np.array(lab["tcp_px"]) / s
                self.ground[r] = np.array(lab["ground_px"]) / s
                self.cubes_px[r] = np.array(lab["cubes_px"]) / s
                self.held[r] = lab["held"]
                self.under[r] = lab["under"]
                self.mode.append(lab["mode"])
            for c in scene["cubes"]:
                c["rest_px"] = [v / s for v in c["rest_px"]]
            for p in scene["pictures"]:
                p["centre_px"] = [v / s for v in p["centre_px"]]
            del scene["frames"]
            self.scenes.append(scene)

    def __len__(self) -> int:
        return len(self.frames)

    def slot_order(self, scene: int) -> List[int]:
        """Cube indices of a scene from image-left to image-right (by rest position)."""
        cubes = self.scenes[scene]["cubes"]
        return sorted(range(len(cubes)), key=lambda i: cubes[i]["rest_px"][0])


def colour_caption(rng: random.Random, colour: str) -> str:
    return language.pick_prompt(rng, language.colour_phrase(rng, colour))


def picture_caption(rng: random.Random, picture: dict, facts: Dict[int, List[str]]) -> str:
    return language.place_prompt(rng, language.picture_phrase(
        rng, language.picture_text(rng, picture, facts)))


def position_caption(rng: random.Random, slot: int) -> str:
    return language.pick_prompt(rng, language.position_phrase(rng, slot))


def frame_caption(rng: random.Random, corpus: Corpus, pictures: Dict[str, dict], r: int) -> str:
    """One sentence about frame r: what is held, where, over what."""
    scene = corpus.scenes[corpus.scene_of[r]]
    held, under = int(corpus.held[r]), int(corpus.under[r])
    parts = []
    if held >= 0:
        colour = scene["cubes"][held]["colour"]
        if under >= 0:
            pic = pictures[scene["pictures"][under]["id"]]
            parts.append(rng.choice(BOTH_TEMPLATES).format(c=colour, t=rng.choice(pic["texts"])))
        else:
            parts.append(f"the robot holds the {colour} cube in the air")
    elif corpus.mode[r] == "reach":
        cubes_px = corpus.cubes_px[r]
        nearest = int(np.argmin(np.abs(cubes_px[:, 0] - corpus.ground[r, 0])))
        slot = corpus.slot_order(int(corpus.scene_of[r])).index(nearest)
        colour = scene["cubes"][nearest]["colour"]
        parts.append(f"the gripper reaches for the {colour} cube, "
                     f"{language.position_phrase(rng, slot)}")
    else:
        parts.append("the robot arm is raised and holds nothing")
    names = [pictures[p["id"]]["name"] for p in scene["pictures"]]
    parts.append("the pictures show " + ", ".join(names[:-1]) + " and " + names[-1])
    return "; ".join(parts)


def main(argv: List[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    cap = sub.add_parser("captions", help="write DIR/captions.jsonl")
    cap.add_argument("--corpus", required=True)
    cap.add_argument("--knowledge", required=True)
    cap.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    pictures, _ = load_knowledge(args.knowledge)
    corpus = Corpus(args.corpus)
    rng = random.Random(args.seed)
    path = os.path.join(args.corpus, "captions.jsonl")
    with open(path + ".tmp", "w") as f:
        for r in range(len(corpus)):
            f.write(json.dumps({"scene": int(corpus.scene_of[r]), "frame": r,
                                "caption": frame_caption(rng, corpus, pictures, r)}) + "\n")
    os.replace(path + ".tmp", path)
    print(f"captions: {len(corpus)} frames -> {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
