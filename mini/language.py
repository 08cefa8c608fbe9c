"""The language of the wiser-mini corpus: phrases for cubes, pictures and numbers.

Written from general English grammar and the knowledge table (mini/knowledge.py), never from
the task catalog. Cube phrases by position come from a small logical form of a row of cubes,
seen from the camera, left to right:

    ("index", side, k)      the k-th cube counting from `side` (k = 1 .. count)
    ("count", side, n)      the cube with exactly n cubes on its `side`
    ("both", n_left, n_right)
    ("middle", side)        of the two middle cubes of an even row, the one on `side`
    ("next", side, ref)     the cube immediately on `side` of the cube `ref` names
    ("beside", ref)         the only neighbour of an end cube `ref`
    ("between", a, b)       the one cube between the cubes `a` and `b` name

`slot_of(form, count)` evaluates a form (None when it names no single cube), `forms_for(slot)`
lists the forms that name a slot, and `realise(rng, form)` writes one of many English sentences
for it from the lexicon below (ordinal and number words and digits, synonyms of the nouns,
sides, ends and neighbours, both spellings where British and American differ).

Picture phrases are general frames about pictures, cards and images filled from a picture's
knowledge texts; number pictures also get arithmetic over digits and number words, made by rule
for any number, and counting facts read from the knowledge table's own glosses ("a vehicle that
has two wheels" makes "the number of wheels of a bicycle" a text of the picture 2).

`sample_phrases` draws many phrases of each kind; the contamination report
(mini/contamination.py) compares the catalog's test phrases with them.
"""

import random
import re
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

Form = tuple

SIDES = ("left", "right")
OTHER = {"left": "right", "right": "left"}
ORDINAL_WORDS = ["first", "second", "third", "fourth", "fifth", "sixth"]
ORDINAL_DIGITS = ["1st", "2nd", "3rd", "4th", "5th", "6th"]
NUMBER_WORDS = ["zero", "one", "two", "three", "four", "five", "six"]

# Nouns for one cube, weighted towards "cube" (the first entries repeat on purpose).
CUBE_NOUNS = ["cube", "cube", "cube", "block", "block", "box", "brick", "piece", "object",
              "item", "one"]
PLURAL = {"cube": "cubes", "block": "blocks", "box": "boxes", "brick": "bricks",
          "piece": "pieces", "object": "objects", "item": "items", "one": "ones"}
ROW_NOUNS = ["row", "line", "line-up", "lineup", "set", "group", "series", "sequence"]
ROW_SUFFIXES = ["", "", "", " in the row", " of the row", " in the line", " on the table",
                " in the lineup", " of the four", " among the cubes", " of the set"]


def slot_of(form: Form, count: int = 4) -> Optional[int]:
    """The 0-based slot (0 = leftmost) a form names in a row of `count`, or None."""
    kind = form[0]
    if kind == "index":
        _, side, k = form
        if not 1 <= k <= count:
            return None
        return k - 1 if side == "left" else count - k
    if kind == "count":
        _, side, n = form
        if not 0 <= n < count:
            return None
        return n if side == "left" else count - 1 - n
    if kind == "both":
        _, nl, nr = form
        return nl if nl >= 0 and nr >= 0 and nl + nr == count - 1 else None
    if kind == "middle":
        if count % 2 != 0:
            return None
        return count // 2 - 1 if form[1] == "left" else count // 2
    if kind == "next":
        _, side, ref = form
        r = slot_of(ref, count)
        if r is None:
            return None
        s = r - 1 if side == "left" else r + 1
        return s if 0 <= s < count else None
    if kind == "beside":
        r = slot_of(form[1], count)
        if r == 0 and count > 1:
            return 1
        if r == count - 1 and count > 1:
            return count - 2
        return None
    if kind == "between":
        a, b = slot_of(form[1], count), slot_of(form[2], count)
        if a is None or b is None or abs(a - b) != 2:
            return None
        return (a + b) // 2
    raise ValueError(f"language: unknown form kind '{kind}'")


def simple_forms(count: int = 4) -> List[Form]:
    """Forms that name a cube without referring to another: what a reference is made of."""
    out: List[Form] = []
    for side in SIDES:
        out += [("index", side, k) for k in range(1, count + 1)]
        out += [("count", side, n) for n in range(count)]
        if count % 2 == 0:
            out.append(("middle", side))
    return out


def forms_for(slot: int, count: int = 4) -> List[Form]:
    """Every form of the grammar (references one level deep) that names `slot`."""
    simple = simple_forms(count)
    refs = [f for f in simple if f[0] in ("index", "middle")]
    candidates = list(simple)
    candidates += [("both", n, count - 1 - n) for n in range(count)]
    for side in SIDES:
        candidates += [("next", side, r) for r in refs]
    candidates += [("beside", r) for r in refs]
    for i, a in enumerate(refs):
        for b in refs[i + 1:]:
            candidates.append(("between", a, b))
    return [f for f in candidates if slot_of(f, count) == slot]


# ------------------------------------------------------------------ realisation --

def _pick(rng: random.Random, options: Sequence[str]) -> str:
    return options[rng.randrange(len(options))]


def _ordinal(rng: random.Random, k: int) -> str:
    return _pick(rng, [ORDINAL_WORDS[k - 1], ORDINAL_WORDS[k - 1], ORDINAL_DIGITS[k - 1]])


def _number(rng: random.Random, n: int) -> str:
    return _pick(rng, [NUMBER_WORDS[n], NUMBER_WORDS[n], str(n)])


def _side_word(rng: random.Random, side: str) -> str:
    return _pick(rng, [side, side, side, f"{side}-hand", f"{side} hand"])


def _counting_from(rng: random.Random, side: str) -> str:
    s = side
    return _pick(rng, [
        f"from the {s}", f"from the {s}", f"from the {s}", f"from the {s} end",
        f"from the {s} side", f"from the {s}-hand side", f"from the {s} edge", f"from {s}",
        f"counting from the {s}", f"counting from the {s}", f"counting from the {s} end",
        f"counting from the {s} side", f"starting from the {s}", f"starting at the {s}",
        f"starting on the {s}", f"when counting from the {s}", f"as counted from the {s}",
        f"if you count from the {s}", f"when you count from the {s}", f"in from the {s}",
        f"from the {s}-hand end", f"counted from the {s}", f"going from {s} to {OTHER[s]}",
        f"from {s} to {OTHER[s]}", f"reading from the {s}", f"numbering from the {s}",
        f"on the {s}", f"from your {s}", f"seen from the {s}",
    ])


def _counting_strictly(rng: random.Random, side: str) -> str:
    return _pick(rng, [f"counting from the {side}", f"when counting from the {side}",
                       f"if you count from the {side}", f"going from {side} to {OTHER[side]}",
                       f"counted from the {side}", f"when you count from the {side}"])


def _noun(rng: random.Random) -> str:
    return _pick(rng, CUBE_NOUNS)


def _end(rng: random.Random, side: str, noun: str) -> str:
    s = side
    return _pick(rng, [
        f"the {s}most {noun}", f"the {s}most {noun}", f"the {s}-most {noun}",
        f"the {noun} on the far {s}", f"the {noun} at the far {s}",
        f"the {noun} at the {s} end", f"the {noun} at the {s} end of the row",
        f"the {noun} at the {s} end of the line", f"the {noun} at the very {s}",
        f"the {noun} furthest to the {s}", f"the {noun} farthest to the {s}",
        f"the {noun} furthest {s}", f"the {noun} farthest {s}", f"the {noun} most to the {s}",
        f"the {noun} on the {s} edge", f"the {s} end {noun}", f"the end {noun} on the {s}",
        f"the outermost {noun} on the {s}", f"the {s} outer {noun}", f"the outer {s} {noun}",
        f"the {noun} on the extreme {s}", f"the {noun} at the extreme {s}",
        f"the {noun} at the {s}-hand end", f"the last {noun} on the {s}",
        f"the {noun} that is furthest {s}", f"the {noun} that is farthest to the {s}",
        f"the {noun} on the {s} end", f"the {noun} at the {s} edge of the row",
        f"the {noun} nearest the {s} end", f"the {noun} closest to the {s} edge",
        f"the {noun} with nothing to its {s}", f"the {s} end of the row",
        f"the {noun} that comes first {_counting_from(rng, s)}",
    ])


def _index(rng: random.Random, side: str, k: int, count: int, noun: str) -> str:
    """The k-th from `side`; with the ends and "last" phrasings where they apply."""
    other = OTHER[side]
    if k == 1 and rng.random() < 0.4:
        return _end(rng, side, noun)
    if k == count and rng.random() < 0.3:
        return _end(rng, other, noun)
    choices = []
    o = _ordinal(rng, k)
    num = _number(rng, k)
    frm = _counting_from(rng, side)
    sw = _side_word(rng, side)
    choices += [
        f"the {o} {noun} {frm}", f"the {o} {noun} {frm}", f"the {o} {noun} {frm}",
        f"the {o} {noun} in the row {frm}", f"the {o} {noun} in the {_pick(rng, ROW_NOUNS)}, {frm}",
        f"{frm}, the {o} {noun}", f"the {o} {noun}, {frm}", f"the {o} one {frm}",
        f"the {noun} in position {num} {frm}", f"the {noun} in position {num} {frm}",
        f"the {noun} at position {num} {frm}", f"the {noun} in place {num} {frm}",
        f"the {noun} in spot {num} {frm}", f"the {noun} in slot {num} {frm}",
        f"the {noun} in the {o} position {frm}", f"the {noun} in the {o} place {frm}",
        f"the {noun} in the {o} spot {frm}", f"the {noun} that is {o} {frm}",
        f"the {noun} that comes {o} {frm}", f"{noun} number {num} {frm}",
        f"the {noun} numbered {num} {frm}", f"{noun} {num} {frm}", f"{noun} #{k} {frm}",
        f"{noun} no. {k} {frm}", f"the {o}-from-{side} {noun}", f"the {o} from the {side}",
        f"the {o} from {side}", f"{o} from the {side}", f"the {o} {sw} {noun}",
        f"position {num} {frm}", f"the {o} {noun} as you go from {side} to {other}",
        f"the {o} of the {PLURAL.get(noun, 'cubes')} {frm}",
    ]
    if k >= 2:
        choices += [f"the {o} {side}most {noun}", f"the {o}-{side}most {noun}"]
    if k == 1:
        # Counting from the other end, this cube comes last ("last from the right" alone is
        # ambiguous in English, so only the explicit counting forms are used).
        last = _pick(rng, ["last", "final", "very last"])
        choices += [f"the {last} {noun} {_counting_strictly(rng, other)}",
                    f"the {last} one {_counting_strictly(rng, other)}"]
    if k == 2 and count > 2:
        pen = _pick(rng, ["second-to-last", "second to last", "next-to-last", "next to last",
                          "penultimate", "second-last", "last but one"])
        choices += [f"the {pen} {noun} {_counting_strictly(rng, other)}",
                    f"the {noun} that is {pen} {_counting_strictly(rng, other)}"]
    return _pick(rng, choices)


def _count(rng: random.Random, side: str, n: int, noun: str) -> str:
    s = side
    plural = PLURAL.get(noun, "cubes") if noun != "one" else "cubes"
    if n == 0:
        q = _pick(rng, ["no", "zero", "no other", "0"])
        return _pick(rng, [
            f"the {noun} with {q} {plural} to its {s}", f"the {noun} with nothing to its {s}",
            f"the {noun} with nothing on its {s}", f"the {noun} that has {q} {plural} on its {s}",
            f"the {noun} with no neighbour on its {s}", f"the {noun} with no neighbor on its {s}",
            f"the {noun} that has nothing {s} of it", f"the {noun} with {q} {plural} {s} of it",
            f"the {noun} having no {plural} to the {s}",
        ])
    if n == 1:
        q = _pick(rng, ["one", "1", "a single", "exactly one", "just one", "only one"])
        what = _pick(rng, ["cube", "block", "other cube", "cube", "neighbour", "neighbor"])
    else:
        q = _pick(rng, [_number(rng, n), _number(rng, n), f"exactly {_number(rng, n)}",
                        "a pair of" if n == 2 else _number(rng, n)])
        what = _pick(rng, [plural, plural, "other cubes", "blocks", "neighbours", "neighbors"])
    return _pick(rng, [
        f"the {noun} with {q} {what} to its {s}", f"the {noun} with {q} {what} to its {s}",
        f"the {noun} that has {q} {what} on its {s}", f"the {noun} with {q} {what} on the {s}",
        f"the {noun} with {q} {what} to the {s} of it", f"the {noun} having {q} {what} to its {s}",
        f"the {noun} that has {q} {what} {s} of it", f"the {noun} with {q} {what} further {s}",
        f"the {noun} with {q} {what} on its {s} side",
        f"the {noun} that has {q} {what} to its {s}-hand side",
    ])


def _both(rng: random.Random, nl: int, nr: int, noun: str) -> str:
    def amount(n: int) -> str:
        if n == 0:
            return _pick(rng, ["no cubes", "nothing", "none"])
        return f"{_number(rng, n)} {'cube' if n == 1 else 'cubes'}"
    a, b = amount(nl), amount(nr)
    if rng.random() < 0.5:
        return f"the {noun} with {a} to its left and {b} to its right"
    return f"the {noun} with {b} on its right and {a} on its left"


def _middle(rng: random.Random, side: str, count: int, noun: str) -> str:
    s = side
    centre = _pick(rng, ["centre", "center"])
    mid = _pick(rng, ["middle", "middle", "central", "inner", "centre", "center"])
    two = _pick(rng, ["two", "2"])
    plural = PLURAL.get(noun, "cubes") if noun != "one" else "cubes"
    return _pick(rng, [
        f"the {s} one of the {two} {mid} {plural}", f"the {s} one of the {two} {mid} {plural}",
        f"of the {two} {mid} {plural}, the one on the {s}",
        f"the {s} {noun} of the {mid} pair", f"the {s}-hand one of the {two} {plural} in the middle",
        f"the {s} {mid} {noun}", f"the {mid} {noun} on the {s}", f"the {s} inner {noun}",
        f"the inner {noun} on the {s}", f"the {noun} just {s} of {centre}",
        f"the {noun} {s} of {centre}", f"the {noun} just {s} of the middle",
        f"the {noun} immediately {s} of the {centre}", f"of the inner pair, the {s} one",
        f"the {s} {noun} in the middle", f"the {s} {noun} of the {two} in the middle",
        f"the {mid} {noun} nearer the {s}", f"the {mid} {noun} closer to the {s}",
        f"the {s} half of the middle pair", f"the {noun} in the middle on the {s} side",
        f"the {s} one of the middle {two}", f"the {s}most of the {mid} {plural}",
    ])


def _reference(rng: random.Random, form: Form, count: int) -> str:
    """A noun phrase for a simple form, to be referred to ("the leftmost one")."""
    noun = _pick(rng, ["cube", "cube", "one", "block"])
    return realise(rng, form, count, noun)


def _next(rng: random.Random, side: str, ref: Form, count: int, noun: str) -> str:
    s = side
    r = _reference(rng, ref, count)
    adv = _pick(rng, ["", "just ", "immediately ", "directly "])
    nb = _pick(rng, ["neighbour", "neighbor"])
    return _pick(rng, [
        f"the {noun} {adv}to the {s} of {r}", f"the {noun} {adv}to the {s} of {r}",
        f"the {noun} {adv}{s} of {r}", f"the {noun} on the {s} of {r}",
        f"the {s} {nb} of {r}", f"the {nb} on the {s} of {r}",
        f"the {noun} next to {r} on its {s}", f"the {noun} beside {r} on the {s}",
        f"the {noun} that sits {adv}{s} of {r}", f"the {noun} that lies {adv}to the {s} of {r}",
        f"the {noun} {s}-adjacent to {r}", f"the {noun} adjacent to {r} on the {s}",
        f"the {noun} one place to the {s} of {r}", f"the {noun} one step {s} of {r}",
    ])


def _beside(rng: random.Random, ref: Form, count: int, noun: str) -> str:
    r = _reference(rng, ref, count)
    nb = _pick(rng, ["neighbour", "neighbor"])
    return _pick(rng, [
        f"the {noun} next to {r}", f"the {noun} beside {r}", f"the {noun} adjacent to {r}",
        f"the {nb} of {r}", f"the {noun} neighbouring {r}", f"the {noun} neighboring {r}",
        f"the only {nb} of {r}", f"the {noun} that touches {r}", f"the {noun} by {r}",
    ])


def _between(rng: random.Random, a: Form, b: Form, count: int, noun: str) -> str:
    ra, rb = _reference(rng, a, count), _reference(rng, b, count)
    return _pick(rng, [
        f"the {noun} between {ra} and {rb}", f"the {noun} between {ra} and {rb}",
        f"the {noun} that lies between {ra} and {rb}", f"the {noun} in between {ra} and {rb}",
        f"the {noun} sitting between {ra} and {rb}", f"the {noun} that is between {ra} and {rb}",
    ])


def realise(rng: random.Random, form: Form, count: int = 4, noun: Optional[str] = None) -> str:
    """One English noun phrase for `form` ("the second cube from the left")."""
    noun = noun or _noun(rng)
    kind = form[0]
    if kind == "index":
        return _index(rng, form[1], form[2], count, noun)
    if kind == "count":
        return _count(rng, form[1], form[2], noun)
    if kind == "both":
        return _both(rng, form[1], form[2], noun)
    if kind == "middle":
        return _middle(rng, form[1], count, noun)
    if kind == "next":
        return _next(rng, form[1], form[2], count, noun)
    if kind == "beside":
        return _beside(rng, form[1], count, noun)
    if kind == "between":
        return _between(rng, form[1], form[2], count, noun)
    raise ValueError(f"language: unknown form kind '{kind}'")


def position_phrase(rng: random.Random, slot: int, count: int = 4) -> str:
    """A random English phrase naming the cube at `slot` (0 = leftmost) in a row of `count`.

    Simple forms are drawn more often than references, references to an end more often than to
    the middle; a phrase sometimes names the row ("... in the row")."""
    forms = forms_for(slot, count)
    weights = [{"index": 6.0, "count": 3.0, "both": 1.0, "middle": 3.0, "next": 2.0,
                "beside": 1.0, "between": 1.0}[f[0]] / max(1, sum(g[0] == f[0] for g in forms))
               for f in forms]
    form = rng.choices(forms, weights)[0]
    text = realise(rng, form, count)
    if form[0] in ("index", "middle") and rng.random() < 0.3:
        text += _pick(rng, ROW_SUFFIXES)
    return text


# --------------------------------------------------------------------- colours --

def colour_phrase(rng: random.Random, colour: str) -> str:
    """A noun phrase naming a cube by its colour."""
    c = colour
    noun = _pick(rng, CUBE_NOUNS[:-1])
    col = _pick(rng, ["colour", "color"])
    coloured = _pick(rng, ["coloured", "colored"])
    return _pick(rng, [
        f"the {c} {noun}", f"the {c} {noun}", f"the {c} {noun}", f"a {c} {noun}", f"the {c} one",
        c, f"the {noun} that is {c}", f"the {noun} coloured {c}".replace("coloured", coloured),
        f"the {c}-{coloured} {noun}", f"the {c} {coloured} {noun}", f"the {noun} whose {col} is {c}",
        f"the {noun} painted {c}", f"the {noun} in {c}", f"the {c} object", f"the {noun} of {col} {c}",
        f"the one that is {c}", f"the {c} {noun} on the table", f"the {noun} with the {c} {col}",
    ])


# -------------------------------------------------------------------- pictures --

PICTURE_NOUNS = ["picture", "picture", "image", "image", "card", "photo", "drawing", "icon",
                 "illustration", "symbol", "sign", "tile", "print", "sticker", "poster",
                 "graphic", "pictogram", "mat"]


def picture_phrase(rng: random.Random, text: str) -> str:
    """A noun phrase for a picture that shows `text` (a knowledge text: a name or a fact)."""
    t = text
    n = _pick(rng, PICTURE_NOUNS)
    return _pick(rng, [
        t, t, t, f"the {n} of {t}", f"the {n} of {t}", f"a {n} of {t}", f"the {n} showing {t}",
        f"the {n} with {t} on it", f"the {n} that shows {t}", f"the {n} depicting {t}",
        f"the {n} that depicts {t}", f"the {n} with {t}", f"the one showing {t}",
        f"the {n} that has {t} on it", f"the {n} representing {t}", f"the {n} of something: {t}",
        f"the {n} for {t}", f"the {n} featuring {t}", f"the {n} that represents {t}",
        f"the {n} which shows {t}", f"the {n} picturing {t}",
    ])


WORD_NUMBERS = {w: i for i, w in enumerate(
    ["zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
     "eleven", "twelve", "thirteen", "fourteen", "fifteen", "sixteen", "seventeen", "eighteen",
     "nineteen", "twenty"])}


def number_word(n: int) -> str:
    ones = list(WORD_NUMBERS)
    tens = ["", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety"]
    if n < 20:
        return ones[n]
    if n < 100:
        return tens[n // 10] + ("" if n % 10 == 0 else "-" + ones[n % 10])
    return "one hundred" if n == 100 else str(n)


def arithmetic_phrase(rng: random.Random, n: int, limit: int = 100) -> str:
    """A random expression whose value is n, in digits, words and symbols (a general rule)."""
    def num(x: int) -> str:
        return str(x) if rng.random() < 0.6 else number_word(x)
    ops = ["sum", "difference", "next", "previous"]
    if n >= 1:
        ops += ["product"] if any(n % d == 0 for d in range(2, min(n, 12) + 1)) else []
    if 2 * n <= limit:
        ops += ["half", "quotient"]
    if n % 2 == 0 and n >= 2:
        ops += ["double"]
    op = _pick(rng, ops)
    if op == "sum":
        a = rng.randint(0, n)
        b = n - a
        return _pick(rng, [f"{num(a)} + {num(b)}", f"{num(a)}+{num(b)}", f"{num(a)} plus {num(b)}",
                           f"the sum of {num(a)} and {num(b)}", f"{num(a)} added to {num(b)}",
                           f"{num(a)} and {num(b)} together", f"what {num(a)} + {num(b)} makes",
                           f"the result of {num(a)} + {num(b)}", f"{num(a)} + {num(b)} ="])
    if op == "difference":
        b = rng.randint(0, max(0, min(limit - n, 20)))
        a = n + b
        return _pick(rng, [f"{num(a)} - {num(b)}", f"{num(a)}-{num(b)}", f"{num(a)} minus {num(b)}",
                           f"{num(b)} less than {num(a)}", f"{num(a)} take away {num(b)}",
                           f"the difference of {num(a)} and {num(b)}",
                           f"{num(a)} with {num(b)} subtracted"])
    if op == "product":
        divisors = [d for d in range(1, min(n, 12) + 1) if n % d == 0]
        a = _pick(rng, [str(d) for d in divisors])
        a = int(a)
        b = n // a
        times = _pick(rng, [" x ", " × ", " * ", " times ", " multiplied by "])
        return _pick(rng, [f"{num(a)}{times}{num(b)}", f"the product of {num(a)} and {num(b)}",
                           f"{num(a)}{times}{num(b)}"])
    if op == "quotient":
        d = _pick(rng, ["2", "2", "3", "4"])
        d = int(d)
        if n * d > limit:
            d = 2
        return _pick(rng, [f"{num(n * d)} / {num(d)}", f"{num(n * d)} divided by {num(d)}",
                           f"{num(n * d)} ÷ {num(d)}"])
    if op == "half":
        return _pick(rng, [f"half of {num(2 * n)}", f"half {num(2 * n)}", f"{num(2 * n)} halved"])
    if op == "double":
        return _pick(rng, [f"double {num(n // 2)}", f"twice {num(n // 2)}",
                           f"two times {num(n // 2)}", f"{num(n // 2)} doubled"])
    if op == "next" and n >= 1:
        return _pick(rng, [f"one more than {num(n - 1)}", f"the number after {num(n - 1)}",
                           f"{num(n - 1)} plus one", f"the next number after {num(n - 1)}",
                           f"the successor of {num(n - 1)}", f"{num(n - 1)} + 1"])
    if op == "previous" and n < limit:
        return _pick(rng, [f"one less than {num(n + 1)}", f"the number before {num(n + 1)}",
                           f"{num(n + 1)} minus one", f"{num(n + 1)} - 1",
                           f"the number that comes just before {num(n + 1)}"])
    return num(n)


_COUNT_FACT = re.compile(r"\b(?:has|have|having|with)\s+(?:only\s+|usually\s+|typically\s+)?"
                         r"(two|three|four|five|six|seven|eight|nine|ten|eleven|twelve|\d{1,2})"
                         r"\s+([a-z]+)")


def count_facts(pictures: Iterable[dict]) -> Dict[int, List[str]]:
    """Counting facts in the knowledge texts: "X ... has two wheels" -> {2: [...]}.

    A general rule over every text of every non-number picture; the thing counted is the word
    after the number, the owner the picture's name."""
    out: Dict[int, List[str]] = {}
    for p in pictures:
        if p["id"].startswith("number-"):
            continue
        name = p["name"]
        for t in p["texts"]:
            for m in _COUNT_FACT.finditer(t.lower()):
                word, thing = m.group(1), m.group(2)
                n = int(word) if word.isdigit() else WORD_NUMBERS.get(word)
                if n is None or thing in ("of", "or", "and", "to", "more", "other"):
                    continue
                a = "an" if name[:1] in "aeiou" else "a"
                out.setdefault(n, []).extend([
                    f"the number of {thing} of {a} {name}", f"the number of {thing} on {a} {name}",
                    f"how many {thing} {a} {name} has", f"the number of {thing} {a} {name} has",
                    f"the count of {thing} of the {name}", f"the number of {thing} of {name}",
                ])
    return out


def number_of(picture: dict) -> Optional[int]:
    pid = picture["id"]
    return int(pid[len("number-"):]) if pid.startswith("number-") else None


def picture_text(rng: random.Random, picture: dict, facts: Dict[int, List[str]]) -> str:
    """A knowledge text for a picture: one of its texts, two of them joined, arithmetic for
    numbers, a counting fact; sometimes with words dropped (partial descriptions)."""
    texts = picture["texts"]
    n = number_of(picture)
    r = rng.random()
    if n is not None and r < 0.35:
        return arithmetic_phrase(rng, n)
    if n is not None and r < 0.45 and facts.get(n):
        return _pick(rng, facts[n])
    t = _pick(rng, texts)
    r = rng.random()
    if r < 0.2 and len(texts) > 1:
        u = _pick(rng, texts)
        if u != t:
            t = _pick(rng, [f"{t} that is {u}", f"{t}, {u}", f"{t} and {u}", f"{t}: {u}",
                            f"{u}, {t}"])
    elif r < 0.35:
        words = t.split()
        if len(words) >= 4:
            keep = [w for w in words if rng.random() > 0.3]
            if keep:
                t = " ".join(keep)
    return t


# ---------------------------------------------------------------- sub-task frames --

def pick_prompt(rng: random.Random, cube: str) -> str:
    """A pick instruction around a cube phrase; the planner's own frame among others."""
    x = cube[4:] if cube.startswith("the ") else cube
    return _pick(rng, [
        cube, cube, f"Pick up the {x} from the table", f"Pick up the {x} from the table",
        f"pick up {cube}", f"grab {cube}", f"take {cube}", f"lift {cube}", f"get {cube}",
        f"pick {cube} up", f"the robot picks up {cube}", f"grasp {cube}", f"select {cube}",
        f"go to {cube}", f"reach for {cube}", f"pick up {cube} from the table",
    ])


def place_prompt(rng: random.Random, picture: str) -> str:
    """A place instruction around a picture phrase; the planner's own frame among others."""
    y = picture[4:] if picture.startswith("the ") else picture
    return _pick(rng, [
        picture, picture, f"Place the grasped object to the {y} on the table",
        f"Place the grasped object to the {y} on the table", f"put it on {picture}",
        f"place the cube onto {picture}", f"put the block on {picture}",
        f"set it down on {picture}", f"move the held cube to {picture}",
        f"drop it onto {picture}", f"place it onto {picture}", f"lay the cube on {picture}",
    ])


# -------------------------------------------------------------------- sampling --

def sample_phrases(pictures: Sequence[dict], colours: Sequence[str], per_kind: int,
                   seed: int = 0) -> Dict[str, List[str]]:
    """Up to `per_kind` distinct phrases of each kind the corpus draws from (bare, without the
    sub-task frames): "position", "colour", "picture"."""
    rng = random.Random(seed)
    facts = count_facts(pictures)
    out: Dict[str, List[str]] = {}
    makers = {
        "position": lambda: position_phrase(rng, rng.randrange(4)),
        "colour": lambda: colour_phrase(rng, _pick(rng, list(colours))),
        "picture": lambda: picture_phrase(rng, picture_text(rng, _pick(rng, list(pictures)), facts)),
    }
    for kind, make in makers.items():
        seen: Dict[str, None] = {}
        for _ in range(per_kind * 3):
            seen.setdefault(make(), None)
            if len(seen) >= per_kind:
                break
        out[kind] = list(seen)
    return out
