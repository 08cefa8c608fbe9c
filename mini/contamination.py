"""Contamination report: how close the corpus language comes to the catalog's phrases.

    /usr/bin/python3 -m mini.contamination --knowledge K.json [--catalog tasks/catalog.json] \
        [--samples 60000] [--split test] [--out report.json] [--runs RUN...]

For every cube phrase and picture phrase of the catalog's split, the nearest phrase that the
corpus generators (mini/language.py) produce, by word edit distance (insertions, deletions
and substitutions of whole lower-case words), and the words of the phrase that the training
vocabulary lacks (the whole words wiser-mini's piece table was counted on). The generators'
phrases are sampled (--samples distinct phrases of each kind, with a fixed seed) and, for
pictures, every knowledge text bare and in the two commonest frames, so a distance is an
upper bound on the true nearest distance over everything the grammar can say.

With --runs, each run's episodes of the split are divided by whether their cube phrase
(positional phrases) or picture phrase (knowledge phrases) lies within --near edits of the
corpus language, and success is printed for each part: how much of a result near-template
phrases carry.

One of three mini/ scripts that read the catalog (with probe.py, which reports, and
second_hop.py, which reads the training split's picture phrases to choose its numbers); it
only reports: nothing it computes goes back into the corpus. Prints a summary table; --out writes JSON.
"""

import argparse
import json
import re
import os
import sys
from collections import Counter, defaultdict
from typing import Dict, List, Sequence, Tuple

from mini import language
from mini import model as model_lib
from mini import train  # the vocabulary the piece table was counted on
from mini.provenance import ROOT

# Words too common to find candidates by (they still count in the distance).
COMMON = {"the", "a", "an", "of", "to", "on", "in", "it", "its", "and", "is", "that", "with"}


def words(text: str) -> List[str]:
    return model_lib.tokenize(text)


def edit_distance(a: Sequence[str], b: Sequence[str], bound: int) -> int:
    """Word Levenshtein distance, or a value > bound once it must exceed bound."""
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, 1):
        cur = [i] + [0] * len(b)
        low = cur[0]
        for j, y in enumerate(b, 1):
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y))
            low = min(low, cur[j])
        if low > bound:
            return bound + 1
        prev = cur
    return prev[-1]


class Nearest:
    """Nearest phrase by word edit distance among a fixed set, with an inverted index."""

    def __init__(self, phrases: Sequence[str]):
        self.phrases = list(phrases)
        self.tokens = [words(p) for p in self.phrases]
        self.bags = [Counter(t) for t in self.tokens]
        self.index: Dict[str, List[int]] = defaultdict(list)
        for i, t in enumerate(self.tokens):
            for w in set(t):
                if w not in COMMON:
                    self.index[w].append(i)

    def find(self, phrase: str) -> Tuple[int, str]:
        q = words(phrase)
        bag = Counter(q)
        candidates = set()
        for w in set(q):
            candidates.update(self.index.get(w, ()))
        if not candidates:
            candidates = set(range(min(len(self.phrases), 2000)))
        # Lower bound: max(|a|, |b|) - |common multiset| <= edit distance.
        bounded = sorted((max(len(q), len(self.tokens[i])) - sum((bag & self.bags[i]).values()), i)
                         for i in candidates)
        best, best_i = len(q) + 100, -1
        for low, i in bounded:
            if low >= best:
                break
            d = edit_distance(q, self.tokens[i], best - 1)
            if d < best:
                best, best_i = d, i
        return best, self.phrases[best_i] if best_i >= 0 else ""


def catalog_phrases(catalog: dict, split: str) -> Dict[str, List[str]]:
    positional = {p for group in catalog["positional_phrases"][split] for p in group}
    out: Dict[str, List[str]] = {"cube_colour": [], "cube_position": [], "picture_literal": [],
                                 "picture_knowledge": []}
    for cat in catalog["categories"]:
        scene = cat[split]
        for t in scene["tasks"]:
            kind = "cube_position" if t["cube"] in positional else "cube_colour"
            if t["cube"] not in out[kind]:
                out[kind].append(t["cube"])
        for p in scene["pictures"]:
            out["picture_literal"].append(p["literal"])
            out["picture_knowledge"].append(p["knowledge"])
    return out


# The instruction template, as policies/builtin/gwm_mpc_policy.cc's DecomposeInstruction reads it.
INSTRUCTION = re.compile(r"^Pick up (?:the )?(.+) and place it onto (?:the )?(.+?)\.?$")


def bare(phrase: str) -> str:
    return phrase[4:] if phrase.startswith("the ") else phrase


def split_runs(runs: List[str], rows: List[dict], split: str, near: int) -> Dict[str, dict]:
    """Success of each run's episodes, by whether their phrases are near the corpus language."""
    distance = {(r["kind"], bare(r["phrase"])): r["distance"] for r in rows}
    out: Dict[str, dict] = {}
    for run in runs:
        parts: Dict[str, List[int]] = defaultdict(list)
        with open(os.path.join(run, "episodes.jsonl")) as f:
            for line in f:
                e = json.loads(line)
                if e.get("split") != split:
                    continue
                m = INSTRUCTION.match(e["instruction"])
                if not m:
                    raise SystemExit(f"{run}: instruction {e['instruction']!r} does not follow "
                                     "the template")
                ok = int(e["outcome"] == "success")
                if not e["cube_by_colour"]:
                    d = distance[("cube_position", bare(m.group(1)))]
                    parts["position near" if d <= near else "position far"].append(ok)
                else:
                    parts["colour"].append(ok)
                if not e["picture_literal"]:
                    d = distance[("picture_knowledge", bare(m.group(2)))]
                    parts["knowledge near" if d <= near else "knowledge far"].append(ok)
                else:
                    parts["literal"].append(ok)
                parts["all"].append(ok)
        out[run] = {k: {"n": len(v), "success": round(sum(v) / len(v), 4)}
                    for k, v in sorted(parts.items())}
    return out


def main(argv: List[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--knowledge", required=True)
    p.add_argument("--catalog", default=os.path.join(ROOT, "tasks", "catalog.json"))
    p.add_argument("--split", default="test", choices=["train", "test"])
    p.add_argument("--samples", type=int, default=60000, help="distinct phrases drawn per kind")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--near", type=int, default=2, help="'near' means within this many edits")
    p.add_argument("--out", default="")
    p.add_argument("--runs", nargs="*", default=[], help="run folders to split by nearness")
    args = p.parse_args(argv)
    with open(args.knowledge) as f:
        k = json.load(f)
    with open(args.catalog) as f:
        catalog = json.load(f)
    pictures = k["pictures"]
    colours = [c["name"] for c in k["colours"]]
    sample = language.sample_phrases(pictures, colours, args.samples, args.seed)
    bare = [t for pic in pictures for t in pic["texts"]]
    picture_set = sample["picture"] + bare + [f"the picture of {t}" for t in bare] + \
        [f"the image of {t}" for t in bare]
    finders = {"cube_position": Nearest(sample["position"]), "cube_colour": Nearest(sample["colour"]),
               "picture": Nearest(picture_set)}
    vocab = {w for t in train.vocabulary_texts({q["id"]: q for q in pictures},
                                               {c: None for c in colours}, args.seed)
             for w in words(t)}
    rows = []
    for kind, phrases in catalog_phrases(catalog, args.split).items():
        finder = finders["picture" if kind.startswith("picture") else kind]
        for phrase in phrases:
            d, nearest = finder.find(phrase)
            unknown = [w for w in words(phrase) if w not in vocab]
            rows.append({"kind": kind, "phrase": phrase, "distance": d, "nearest": nearest,
                         "words": len(words(phrase)), "unknown_words": unknown})
    summary = {}
    print(f"{'kind':18} {'n':>4} {'<=' + str(args.near) + ' edits':>10} {'median':>7} "
          f"{'with unknown words':>19}")
    for kind in ("cube_colour", "cube_position", "picture_literal", "picture_knowledge"):
        rs = [r for r in rows if r["kind"] == kind]
        if not rs:
            continue
        near = sum(r["distance"] <= args.near for r in rs)
        ds = sorted(r["distance"] for r in rs)
        unk = sum(bool(r["unknown_words"]) for r in rs)
        summary[kind] = {"n": len(rs), "near": near, "median_distance": ds[len(ds) // 2],
                         "with_unknown_words": unk}
        print(f"{kind:18} {len(rs):4d} {near:10d} {ds[len(ds) // 2]:7d} {unk:19d}")
    report = {"schema_version": 1, "split": args.split, "near_edits": args.near,
              "samples_per_kind": args.samples, "seed": args.seed, "summary": summary,
              "phrases": rows}
    if args.runs:
        report["runs"] = split_runs(args.runs, rows, args.split, args.near)
        for run, parts in report["runs"].items():
            print(f"\n{run} ({args.split} success):")
            for k, v in parts.items():
                print(f"  {k:15} n={v['n']:4d}  {v['success']:.3f}")
    if args.out:
        with open(args.out + ".tmp", "w") as f:
            json.dump(report, f, indent=1, sort_keys=True)
            f.write("\n")
        os.replace(args.out + ".tmp", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
