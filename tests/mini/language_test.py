"""The corpus language (mini/language.py): the logical forms mean what they say.

    /usr/bin/python3 tests/mini/language_test.py

Checks that every form the grammar lists for a slot evaluates to that slot, that forms naming no
single cube are refused, that realisations are deterministic from the seed and never empty, that
arithmetic phrases evaluate to their number, and that counting facts are read from glosses.
"""

import os
import random
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(HERE)), "mini"))
import language as L  # noqa: E402


def main():
    for slot in range(4):
        forms = L.forms_for(slot)
        assert forms, slot
        for f in forms:
            assert L.slot_of(f) == slot, (f, slot)
        kinds = {f[0] for f in forms}
        assert {"index", "count", "both", "next"} <= kinds, (slot, kinds)
    assert {f[0] for f in L.forms_for(1)} >= {"middle", "between", "beside"}
    assert L.slot_of(("index", "left", 5)) is None
    assert L.slot_of(("next", "left", ("index", "left", 1))) is None
    assert L.slot_of(("between", ("index", "left", 1), ("index", "left", 4))) is None
    assert L.slot_of(("middle", "right"), 3) is None
    assert L.slot_of(("index", "right", 2)) == 2 and L.slot_of(("count", "right", 0)) == 3
    assert L.slot_of(("next", "right", ("middle", "left"))) == 2
    assert L.slot_of(("beside", ("index", "right", 1))) == 2
    print("ok: every listed form names its slot; impossible forms name none")

    a = [L.position_phrase(random.Random(7), s) for s in range(4) for _ in range(3)]
    b = [L.position_phrase(random.Random(7), s) for s in range(4) for _ in range(3)]
    assert a == b
    rng = random.Random(1)
    phrases = {L.position_phrase(rng, rng.randrange(4)) for _ in range(3000)}
    assert len(phrases) > 2000 and all(p.strip() for p in phrases), len(phrases)
    assert not any("{" in p or "  " in p for p in phrases)
    print(f"ok: deterministic; {len(phrases)} distinct phrases in 3000 draws")

    words = {"zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6,
             "seven": 7, "eight": 8, "nine": 9, "ten": 10}
    rng = random.Random(3)
    checked = 0
    for _ in range(2000):
        n = rng.randint(0, 10)
        p = L.arithmetic_phrase(rng, n)
        m = re.fullmatch(r"(\w+) ?(\+|-|plus|minus|x|×|\*|times) ?(\w+)", p)
        if not m or m.group(1) not in words and not m.group(1).isdigit():
            continue
        x = int(m.group(1)) if m.group(1).isdigit() else words.get(m.group(1))
        y = int(m.group(3)) if m.group(3).isdigit() else words.get(m.group(3))
        if x is None or y is None:
            continue
        op = m.group(2)
        value = x + y if op in ("+", "plus") else x - y if op in ("-", "minus") else x * y
        assert value == n, (p, n)
        checked += 1
    assert checked > 300, checked
    print(f"ok: {checked} arithmetic phrases evaluate to their number")

    facts = L.count_facts([{"id": "emoji-x", "name": "tricycle",
                            "texts": ["a vehicle that has three wheels"]}])
    assert "the number of wheels on a tricycle" in facts[3], facts
    print("ok: counting facts from glosses")
    print("PASS")


if __name__ == "__main__":
    main()
