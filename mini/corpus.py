"""The wiser-mini corpus: frames rendered by `wiser corpus`, captions made here.

`wiser corpus` (benchmark/cli/corpus_command.cc) renders the frames and
writes one label record per frame: where the TCP, the point below it, the
cubes and the pictures are in the image, which cube is held, which picture is
under the gripper. This module loads them and makes the captions: template
sentences about what is where, what is held, what is placed on what, what
the picture shows and what is known about it (the knowledge table,
mini/knowledge.py), and about where a cube is in the row.

Nothing here reads the task catalog. The templates are general language about
table-top scenes.

    /usr/bin/python3 mini/corpus.py captions --corpus DIR --knowledge K.json
        writes DIR/captions.jsonl: one caption per frame (for reading the corpus)
"""

import argparse
import json
import os
import random
import sys
from typing import Dict, List, Tuple

import numpy as np

ORDINALS = ["first", "second", "third", "fourth"]
NUMBER_WORDS = ["no", "one", "two", "three"]

COLOUR_TEMPLATES = [
    "the {c} cube", "a {c} cube", "the {c} block", "a {c} block", "the {c} one", "{c}",
    "the cube that is {c}", "the {c} box", "pick up the {c} cube", "grab the {c} block",
    "the robot picks up the {c} cube from the table", "lift the {c} cube off the table",
    "take the {c} cube", "the gripper holds the {c} cube", "the {c} cube in the gripper",
    "a small {c} cube on the table",
]
PICTURE_TEMPLATES = [
    "{t}", "a picture of {t}", "the picture of {t}", "an image of {t}", "the image of {t}",
    "a card showing {t}", "the card with {t} on it", "put the cube on {t}",
    "place the block onto the picture of {t}", "the cube is placed on {t}",
    "set the object down on the image of {t}", "move the held cube to {t}",
    "the robot puts the block on the card that shows {t}", "drop it onto {t} on the table",
]
POSITION_TEMPLATES = [
    "{p}", "pick up {p}", "grab {p} from the table", "the robot lifts {p}", "take {p}",
]
BOTH_TEMPLATES = [
    "the {c} cube is held over {t}", "the robot holds the {c} block above a picture of {t}",
    "the {c} cube sits on the image of {t}", "a {c} cube placed on {t}",
]


def position_phrases(slot: int, count: int = 4) -> List[str]:
    """General ways to name the cube at `slot` (0 = leftmost) in a row of `count`."""
    left, right = slot, count - 1 - slot
    out = [
        f"the {ORDINALS[left]} cube from the left", f"the {ORDINALS[right]} cube from the right",
        f"the {ORDINALS[left]} one counting from the left",
        f"the {ORDINALS[right]} one counting from the right",
        f"cube number {left + 1} from the left", f"cube number {right + 1} from the right",
        f"the cube in position {left + 1} from the left",
        f"the cube in position {right + 1} from the right",
        f"the {left + 1}st cube from the left".replace("2st", "2nd").replace("3st", "3rd")
        .replace("4st", "4th"),
    ]
    for n, side in ((left, "left"), (right, "right")):
        noun = "cube" if n == 1 else "cubes"
        out += [f"the cube with {NUMBER_WORDS[n]} {noun} to its {side}",
                f"the cube that has {NUMBER_WORDS[n]} {noun} on its {side}",
                f"the cube with {n} {noun} to the {side} of it"]
    if left == 0:
        out += ["the leftmost cube", "the cube on the far left", "the cube at the left end",
                "the last cube from the right", "the left end of the row"]
    if right == 0:
        out += ["the rightmost cube", "the cube on the far right", "the cube at the right end",
                "the last cube from the left", "the right end of the row"]
    return out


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
    return rng.choice(COLOUR_TEMPLATES).format(c=colour)


def picture_caption(rng: random.Random, picture: dict) -> str:
    return rng.choice(PICTURE_TEMPLATES).format(t=rng.choice(picture["texts"]))


def position_caption(rng: random.Random, slot: int) -> str:
    return rng.choice(POSITION_TEMPLATES).format(p=rng.choice(position_phrases(slot)))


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
                     f"{rng.choice(position_phrases(slot))}")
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
