"""The corpus language (mini/language.py): the logical forms mean what they say.

    PYTHONPATH=.:tests/python /usr/bin/python3 tests/mini/language_test.py

Checks that every form the grammar lists for a slot evaluates to that slot, that forms naming no
single cube are refused, that realisations are deterministic from the seed and never empty, that
arithmetic phrases evaluate to their number, and that counting facts are read from glosses.
"""

import random
import re

from mini import language as L
from test_support import Checks

check = Checks()


def main():
    for slot in range(4):
        forms = L.forms_for(slot)
        wrong = [f for f in forms if L.slot_of(f) != slot]
        check(forms and not wrong, f"slot {slot}: every listed form names it", str(wrong))
        kinds = {f[0] for f in forms}
        check({"index", "count", "both", "next"} <= kinds, f"slot {slot}: index, count, both, next",
              str(kinds))
    check({f[0] for f in L.forms_for(1)} >= {"middle", "between", "beside"},
          "slot 1: also middle, between, beside")
    impossible = [("index", "left", 5), ("next", "left", ("index", "left", 1)),
                  ("between", ("index", "left", 1), ("index", "left", 4))]
    check(all(L.slot_of(f) is None for f in impossible) and L.slot_of(("middle", "right"), 3) is None,
          "impossible forms name no slot")
    check(L.slot_of(("index", "right", 2)) == 2 and L.slot_of(("count", "right", 0)) == 3
          and L.slot_of(("next", "right", ("middle", "left"))) == 2
          and L.slot_of(("beside", ("index", "right", 1))) == 2, "forms evaluate to their slots")

    a = [L.position_phrase(random.Random(7), s) for s in range(4) for _ in range(3)]
    b = [L.position_phrase(random.Random(7), s) for s in range(4) for _ in range(3)]
    check(a == b, "position phrases are deterministic from the seed")
    rng = random.Random(1)
    phrases = {L.position_phrase(rng, rng.randrange(4)) for _ in range(3000)}
    check(len(phrases) > 2000 and all(p.strip() for p in phrases),
          f"{len(phrases)} distinct, non-empty phrases in 3000 draws")
    check(not any("{" in p or "  " in p for p in phrases), "no unfilled slot or double space")

    words = {"zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6,
             "seven": 7, "eight": 8, "nine": 9, "ten": 10}
    rng = random.Random(3)
    checked, wrong = 0, []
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
        if value != n:
            wrong.append((p, n))
        checked += 1
    check(checked > 300 and not wrong, f"{checked} arithmetic phrases evaluate to their number",
          str(wrong[:5]))

    facts = L.count_facts([{"id": "emoji-x", "name": "tricycle",
                            "texts": ["a vehicle that has three wheels"]}])
    check("the number of wheels on a tricycle" in facts[3], "counting facts from glosses", str(facts))
    check.finish()


if __name__ == "__main__":
    main()
