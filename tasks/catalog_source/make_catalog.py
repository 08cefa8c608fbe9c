#!/usr/bin/python3
"""Generates tasks/catalog.json from the tables beside this script.

Inputs (this folder):
  phrases.json   category order, colour table, base colours per split, colour
                 phrase templates and the positional phrases (3 per cube slot
                 per split).
  pictures.tsv   one row per picture: category, split, slot, id, source (JSON),
                 literal phrasing, knowledge phrasing.

The output is deterministic (same inputs => same bytes), so the committed
catalog.json can be checked with `make_catalog.py --check`. The C++ loader
(tasks/catalog.cc) is the authority on validity; this script only checks what
the loader cannot: that every emoji is one code point that Unicode lists as an
emoji and that the Noto Color Emoji font has a glyph for it.

Usage: make_catalog.py [--check] [--no-emoji-check]
"""

import csv
import itertools
import json
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "catalog.json")
EMOJI_TEST = "/usr/share/unicode/emoji/emoji-test.txt"  # Debian unicode-data
EMOJI_FONT = "/usr/share/fonts/truetype/noto/NotoColorEmoji.ttf"  # fonts-noto-color-emoji
SPLITS = ("train", "test")


def load_tables():
    with open(os.path.join(HERE, "phrases.json"), encoding="utf-8") as f:
        phrases = json.load(f)
    pictures = {}
    with open(os.path.join(HERE, "pictures.tsv"), encoding="utf-8", newline="") as f:
        for row in csv.DictReader(f, delimiter="\t", quoting=csv.QUOTE_NONE):
            key = (row["category"], row["split"])
            pictures.setdefault(key, {})[int(row["slot"])] = {
                "id": row["id"],
                "source": json.loads(row["source"]),
                "literal": row["literal"],
                "knowledge": row["knowledge"],
            }
    return phrases, pictures


def assignment(category_index, split_index, cube_slot, picture_slot):
    """(by_colour, literal) for one task; balanced 6/6 and 6/6 per scene.

    The variant v shifts with the category (and the split), so over the
    catalogue every (cube slot, picture slot) cell meets all four
    combinations of colour/position and literal/knowledge.
    """
    v = (category_index + split_index) % 4
    by_colour = (cube_slot + picture_slot + v) % 2 == 0
    literal = (cube_slot // 2 + picture_slot + v // 2) % 2 == 0
    return by_colour, literal


def build(phrases, pictures):
    perms = list(itertools.permutations(range(4)))
    categories = []
    for k, name in enumerate(phrases["categories"]):
        entry = {"name": name}
        for s, split in enumerate(SPLITS):
            base = phrases["base_colours"][split]
            cubes = [base[i] for i in perms[k]]
            pics = pictures.get((name, split))
            if pics is None or sorted(pics) != [0, 1, 2]:
                sys.exit(f"make_catalog: {name}/{split}: need picture slots 0, 1, 2 in pictures.tsv")
            pics = [pics[i] for i in range(3)]
            positional = phrases["positional_phrases"][split]
            templates = phrases["colour_templates"]
            tasks = []
            colour_count = 0
            slot_count = [0, 0, 0, 0]
            for index in range(12):
                cs, ps = divmod(index, 3)
                by_colour, literal = assignment(k, s, cs, ps)
                if by_colour:
                    template = templates[(k + s + colour_count) % len(templates)]
                    cube = template.format(c=cubes[cs])
                    colour_count += 1
                else:
                    cube = positional[cs][(k + cs + slot_count[cs]) % 3]
                    slot_count[cs] += 1
                picture = pics[ps]["literal" if literal else "knowledge"]
                tasks.append({"index": index, "cube": cube, "picture": picture})
            entry[split] = {"cubes": cubes, "pictures": pics, "tasks": tasks}
        categories.append(entry)
    return {
        "schema_version": 1,
        "catalog_version": "wiser-catalog-1",
        "colours": phrases["colours"],
        "positional_phrases": phrases["positional_phrases"],
        "categories": categories,
    }


def check_unique(catalog):
    """Cheap duplicate checks so a table typo fails here, not in C++ later."""
    seen_ids, seen_sources, train_phrasings = {}, {}, set()
    for cat in catalog["categories"]:
        for split in SPLITS:
            for slot, pic in enumerate(cat[split]["pictures"]):
                where = f"{cat['name']}/{split}/picture {slot}"
                src = json.dumps(pic["source"], sort_keys=True)
                for table, key in ((seen_ids, pic["id"]), (seen_sources, src)):
                    if key in table:
                        sys.exit(f"make_catalog: {where}: '{key}' repeats {table[key]}")
                    table[key] = where
                for field in ("literal", "knowledge"):
                    if split == "train":
                        train_phrasings.add(pic[field])
                    elif pic[field] in train_phrasings:
                        sys.exit(f"make_catalog: {where}: {field} '{pic[field]}' also used in training")


def check_emoji(catalog):
    status = {}
    with open(EMOJI_TEST, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"^([0-9A-F ]+?)\s*;\s*([a-z-]+)\s*#", line)
            if m:
                status[m.group(1).strip()] = m.group(2)
    charset = subprocess.run(["fc-query", "--format=%{charset}", EMOJI_FONT],
                             capture_output=True, text=True, check=True).stdout.split()
    in_font = set()
    for r in charset:
        a, _, b = r.partition("-")
        in_font.update(range(int(a, 16), int(b or a, 16) + 1))
    bare = []
    for cat in catalog["categories"]:
        for split in SPLITS:
            for pic in cat[split]["pictures"]:
                cp = pic["source"].get("emoji")
                if cp is None:
                    continue
                where = f"{cat['name']}/{split}/{pic['id']}"
                if not re.fullmatch(r"[0-9A-F]{4,5}", cp):
                    sys.exit(f"make_catalog: {where}: emoji '{cp}' is not one upper-case hex code point")
                if int(cp, 16) not in in_font:
                    sys.exit(f"make_catalog: {where}: U+{cp} has no glyph in {EMOJI_FONT}")
                if status.get(cp) == "fully-qualified":
                    continue
                if status.get(cp + " FE0F") == "fully-qualified":
                    bare.append(f"{where} (U+{cp})")
                    continue
                sys.exit(f"make_catalog: {where}: U+{cp} is not an emoji on its own in {EMOJI_TEST}")
    if bare:
        print("make_catalog: note: emoji whose fully-qualified form adds U+FE0F (stored bare, "
              "the colour font has the glyph): " + ", ".join(bare), file=sys.stderr)


def dump(catalog):
    """JSON with one picture and one task per line, so the file reads as a table."""
    j = lambda v: json.dumps(v, ensure_ascii=False)
    out = ["{", f'  "schema_version": {catalog["schema_version"]},',
           f'  "catalog_version": {j(catalog["catalog_version"])},', '  "colours": {']
    colours = list(catalog["colours"].items())
    out += [f"    {j(n)}: {j(v)}" + ("," if i + 1 < len(colours) else "")
            for i, (n, v) in enumerate(colours)]
    out += ["  },", '  "positional_phrases": {']
    for s, split in enumerate(SPLITS):
        rows = catalog["positional_phrases"][split]
        out.append(f"    {j(split)}: [")
        out += [f"      {j(r)}" + ("," if i + 1 < len(rows) else "") for i, r in enumerate(rows)]
        out.append("    ]" + ("," if s == 0 else ""))
    out += ["  },", '  "categories": [']
    cats = catalog["categories"]
    for c, cat in enumerate(cats):
        out += ["    {", f'      "name": {j(cat["name"])},']
        for s, split in enumerate(SPLITS):
            scene = cat[split]
            out += [f"      {j(split)}: {{", f'        "cubes": {j(scene["cubes"])},', '        "pictures": [']
            out += [f"          {j(p)}" + ("," if i < 2 else "") for i, p in enumerate(scene["pictures"])]
            out += ["        ],", '        "tasks": [']
            out += [f"          {j(t)}" + ("," if i < 11 else "") for i, t in enumerate(scene["tasks"])]
            out += ["        ]", "      }" + ("," if s == 0 else "")]
        out.append("    }" + ("," if c + 1 < len(cats) else ""))
    out += ["  ]", "}"]
    return "\n".join(out) + "\n"


def main(argv):
    phrases, pictures = load_tables()
    catalog = build(phrases, pictures)
    check_unique(catalog)
    if "--no-emoji-check" not in argv:
        check_emoji(catalog)
    text = dump(catalog)
    assert json.loads(text) == catalog
    if "--check" in argv:
        with open(OUT, encoding="utf-8") as f:
            if f.read() != text:
                sys.exit(f"make_catalog: {OUT} is out of date; run make_catalog.py")
        return
    tmp = OUT + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, OUT)


if __name__ == "__main__":
    main(sys.argv[1:])
