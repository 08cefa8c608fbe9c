"""How the positional text side generalises to phrasings it never saw (corpus data only).

    /usr/bin/python3 -m mini.holdout --knowledge K.json [--steps 1500] [--layers 0 2]

A proxy for rewordings written by someone else: the realisation templates of mini/language.py
are split in two, by their place in each list the grammar picks from (every fourth one, at a
seeded offset per list length, is held out). A text encoder with the position part alone is
trained on phrases from the kept templates and tested on phrases made only from held-out ones
(the same logical forms, other wordings). Run once per --layers value (0: the word vectors
pooled as a bag; 2: the transformer wiser-mini uses), same seed and steps. Reads no catalog.
"""

import argparse
import json
import random
import sys
from typing import List

import torch
import torch.nn.functional as F

from mini import corpus as corpus_lib
from mini import language
from mini import model as model_lib
from mini import train

_ORIGINAL_PICK = language._pick


def held_out(length: int, index: int) -> bool:
    """Whether option `index` of a list of `length` options is a held-out template."""
    return length >= 4 and (index + random.Random(length).randrange(4)) % 4 == 0


def picker(keep_held_out: bool):
    def pick(rng: random.Random, options):
        n = len(options)
        allowed = [i for i in range(n) if held_out(n, i) == keep_held_out] or list(range(n))
        return options[allowed[rng.randrange(len(allowed))]]
    return pick


def phrases(rng: random.Random, count: int, held: bool) -> List[tuple]:
    language._pick = picker(held)
    try:
        out = []
        for _ in range(count):
            slot = rng.randrange(4)
            out.append((slot, language.pick_prompt(rng, language.position_phrase(rng, slot))))
        return out
    finally:
        language._pick = _ORIGINAL_PICK


def run(args, pieces, layers: int) -> dict:
    torch.manual_seed(args.seed)
    rng = random.Random(args.seed)
    enc = model_lib.TextEncoder(pieces, args.width, layers)
    dense = [q for n, q in enc.named_parameters() if not n.startswith("table")]
    opt = torch.optim.AdamW(dense, lr=2e-3, weight_decay=1e-4)
    opt_table = torch.optim.SparseAdam([enc.table.weight], lr=2e-2)
    for step in range(args.steps):
        batch = phrases(rng, args.batch, held=False)
        slots = torch.tensor([s for s, _ in batch])
        logits = enc.parts(enc.ids([t for _, t in batch]))[2]
        loss = F.cross_entropy(logits, slots)
        opt.zero_grad()
        opt_table.zero_grad()
        loss.backward()
        opt.step()
        opt_table.step()
    enc.eval()
    out = {"layers": layers, "final_loss": round(float(loss), 4)}
    with torch.no_grad():
        for name, held in (("kept_templates", False), ("held_out_templates", True)):
            test = phrases(random.Random(args.seed + 1), args.test, held)
            pred = enc.parts(enc.ids([t for _, t in test]))[2].argmax(1)
            out[name] = round(float((pred == torch.tensor([s for s, _ in test])).float().mean()), 4)
        sample = phrases(random.Random(7), 5, True)
    out["held_out_examples"] = [t for _, t in sample]
    return out


def main(argv: List[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--knowledge", required=True)
    p.add_argument("--steps", type=int, default=1500)
    p.add_argument("--batch", type=int, default=128)
    p.add_argument("--test", type=int, default=2000)
    p.add_argument("--width", type=int, default=128)
    p.add_argument("--layers", type=int, nargs="+", default=[0, 2])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    pictures, colours = corpus_lib.load_knowledge(args.knowledge)
    # The piece vocabulary is counted on the kept templates only, as wiser-mini's is counted on
    # the corpus language only: a held-out wording's words are read from their known n-grams.
    language._pick = picker(False)
    try:
        pieces = train.build_pieces(train.vocabulary_texts(pictures, colours, args.seed), 40000, 3)
    finally:
        language._pick = _ORIGINAL_PICK
    results = [run(args, pieces, layers) for layers in args.layers]
    print(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
