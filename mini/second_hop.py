"""The knowledge second hop: wiser-mini reads a picture phrase through the knowledge table.

    /usr/bin/python3 -m mini.second_hop --weights OUT/wiser-mini.pt --knowledge WORK/knowledge.json

A phrase that describes a picture by what is known about it ("the animal that ...") names
words that the knowledge table's texts about that picture hold (WordNet glosses, GCIDE
definitions, CLDR keywords: mini/knowledge.py). The text tower learns some of those links
from the corpus captions; the second hop adds the rest at inference, as a search: a BM25
index of every entry's texts (words lower-cased, a few function words dropped, a light
suffix stripper), and the picture part of the text becomes

    normalise(alpha * own picture part + (1 - alpha) * sum_e softmax(beta * bm25)_e * name_e)

where name_e is the text tower's picture part of entry e's name. A phrase none of whose
words is in the index keeps its own part. The index is built from the knowledge table only
(never the catalog) and lives in the TorchScript file, so the C++ backend runs it unchanged.

gamma adds gamma x the similarity of the text's own picture part to each name to the
softmax's evidence, and a text whose own part lies within cosine `recognised` of some name
keeps its own part (the tower already knows that picture). The four numbers are chosen here
on the catalog's *training* split (the 72 training pictures' literal and knowledge phrases
against the 3 pictures of their scene, hits over both kinds; ties go to the smaller
`recognised`, then the larger alpha and gamma, then the smaller beta); the test split is
never read. The weights are rewritten in place (atomically) with the hop set, and the
manifest beside them gets `second_hop` (the knowledge table's digest, the index size, the
grid, the choice) and the new weights digests. mini/pretrain.sh runs this after training.
"""

import argparse
import collections
import hashlib
import itertools
import json
import math
import os
import sys
import tempfile
from typing import Dict, List, Tuple

import numpy as np
import torch

from mini import model as model_lib
from mini import probe
from mini.provenance import ROOT, command, revision, sha256_file, state_sha256, write_json

# Function words that carry nothing about a picture (general English, not the catalog's).
STOP = sorted(set("""a an the of to in on at by for from with without as and or but nor not no
is are was were be been being it its this that these those which who whom whose what there here
one ones some any very so such than then also only just""".split()))
ALPHAS = [0.0, 0.15, 0.3, 1.0]
BETAS = [1.0, 2.0]
GAMMAS = [0.0, 10.0]
RECOGNISED = [0.95, 0.97, 0.99, 2.0]  # 2: never (cosines are at most 1)
K1, B = 1.2, 0.75  # BM25's usual constants


def index_words(text: str) -> List[str]:
    return [model_lib.hop_stem(w) for w in model_lib.tokenize(text) if w not in STOP]


def build_index(pictures: List[dict]) -> Tuple[Dict[str, List[int]], Dict[str, List[float]]]:
    """word -> entries holding it, and each entry's BM25 term weight."""
    docs = [collections.Counter(w for t in [p["name"]] + p["texts"] for w in index_words(t))
            for p in pictures]
    n = len(docs)
    lengths = [sum(d.values()) for d in docs]
    mean_length = sum(lengths) / max(1, n)
    frequency = collections.Counter(w for d in docs for w in d)
    postings: Dict[str, List[int]] = {}
    weights: Dict[str, List[float]] = {}
    for e, d in enumerate(docs):
        for w, f in sorted(d.items()):
            idf = math.log(1.0 + (n - frequency[w] + 0.5) / (frequency[w] + 0.5))
            tf = f * (K1 + 1.0) / (f + K1 * (1.0 - B + B * lengths[e] / mean_length))
            postings.setdefault(w, []).append(e)
            weights.setdefault(w, []).append(round(idf * tf, 6))
    return postings, weights


def rebuild(scripted: torch.jit.ScriptModule, manifest: dict) -> model_lib.WiserMini:
    """The trained module as a Python WiserMini (same pieces, widths and state)."""
    h = manifest["hyperparameters"]
    net = model_lib.WiserMini(dict(scripted.text.pieces), h["locator_width"], h["colour_width"],
                              h["picture_width"], h["text_width"], h["text_layers"])
    missing, unexpected = net.load_state_dict(scripted.state_dict(), strict=False)
    if unexpected or any(k != "hop_names" for k in missing):
        raise SystemExit(f"--weights: state does not match wiser-mini's (missing {missing}, "
                         f"unexpected {unexpected})")
    return net.eval()


def main(argv: List[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--weights", required=True, help="wiser-mini.pt from mini/train.py (rewritten in place)")
    p.add_argument("--knowledge", required=True, help="knowledge.json from mini/knowledge.py")
    p.add_argument("--wiser", default=os.path.join(ROOT, "build", "wiser"))
    p.add_argument("--catalog", default=os.path.join(ROOT, "tasks", "catalog.json"))
    args = p.parse_args(argv)
    torch.set_num_threads(2)
    manifest_path = os.path.join(os.path.dirname(os.path.abspath(args.weights)), "manifest.json")
    with open(manifest_path) as f:
        manifest = json.load(f)
    if manifest.get("second_hop"):
        raise SystemExit(f"{args.weights}: the second hop is already set ({manifest_path}); "
                         "run it on the weights mini/train.py wrote")
    with open(args.knowledge) as f:
        pictures = json.load(f)["pictures"]
    net = rebuild(torch.jit.load(args.weights).eval(), manifest)
    postings, weights = build_index(pictures)
    with torch.no_grad():
        names = [q["name"] for q in pictures]
        name_parts = torch.cat([net.text.parts(net.text.ids(names[i:i + 256]), False)[1]
                                for i in range(0, len(names), 256)])

    # The choice, on the training split only.
    with open(args.catalog) as f:
        catalog = json.load(f)
    with tempfile.TemporaryDirectory() as tmp:
        items, frames, _ = probe.picture_items(catalog, args.wiser, ["train"], tmp)
    pic_emb = probe.picture_embeddings(net, items, frames)
    grid = []
    for alpha, beta, gamma, recognised in itertools.product(ALPHAS, BETAS, GAMMAS, RECOGNISED):
        if alpha == 1.0 and (beta, gamma, recognised) != (BETAS[0], GAMMAS[0], RECOGNISED[-1]):
            continue  # alpha 1 is the text tower alone, whatever the rest
        net.set_second_hop(postings, weights, STOP, name_parts, alpha, beta, gamma, recognised)
        row = {"alpha": alpha, "beta": beta, "gamma": gamma, "recognised": recognised}
        hits = 0
        with torch.no_grad():
            for kind in ("literal", "knowledge"):
                sim = net.text_parts([q[kind] for q in items])[1] @ pic_emb.t()
                found = probe.in_scene(sim, items)
                hits += sum(found)
                row[kind] = round(float(np.mean(found)), 4)
        row["hits"] = hits  # of 2 x len(items): the criterion, exact
        row["mean"] = round(hits / (2 * len(items)), 4)
        grid.append(row)
        print(json.dumps(row), file=sys.stderr)
    best = max(grid, key=lambda r: (r["hits"], -r["recognised"], r["alpha"], r["gamma"], -r["beta"]))
    net.set_second_hop(postings, weights, STOP, name_parts, best["alpha"], best["beta"], best["gamma"],
                       best["recognised"])

    tmp_pt = args.weights + ".tmp"
    torch.jit.script(net).save(tmp_pt)
    os.replace(tmp_pt, args.weights)
    index_digest = hashlib.sha256(json.dumps([postings, weights], sort_keys=True).encode()).hexdigest()
    manifest["second_hop"] = {
        "knowledge_sha256": sha256_file(args.knowledge),
        "index_sha256": index_digest,
        "entries": len(pictures),
        "words": len(postings),
        "stop_words": len(STOP),
        "bm25": {"k1": K1, "b": B},
        "chosen_on": "catalog training split: literal and knowledge phrases of its 72 pictures, "
                     "in-scene accuracy of 3 (mean of the two); test never read",
        "grid": grid,
        "alpha": best["alpha"],
        "beta": best["beta"],
        "gamma": best["gamma"],
        "recognised": best["recognised"],
        "revision": revision(),
        "command": command("mini.second_hop", argv),
    }
    manifest["weights_sha256"] = sha256_file(args.weights)
    manifest["state_sha256"] = state_sha256(net)
    write_json(manifest_path, manifest)
    print(f"second hop: alpha {best['alpha']}, beta {best['beta']}, gamma {best['gamma']}, recognised {best['recognised']} (train split literal {best['literal']}, "
          f"knowledge {best['knowledge']}); {len(postings)} words over {len(pictures)} entries; "
          f"wrote {args.weights}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
