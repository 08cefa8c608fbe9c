#!/usr/bin/python3
"""Builds the public-knowledge table that wiser-mini is pretrained from.

Every fact comes from a file that a Debian 12 package installs (emoji font,
Unicode emoji data, CLDR, WordNet 3.0, X11 rgb.txt) or from generic rules
written here (number arithmetic, shape geometry). Nothing is read from the
benchmark's task catalog: this script never opens anything under tasks/, so
the test set cannot leak into pretraining. The shape names are the renderer's
(ShapeNames(), renderer code, not the catalog), read from the scene facts that
`wiser facts --out FILE` writes.

The output is deterministic: same package versions => identical bytes. It is
written canonically (sorted keys) and atomically (FILE.tmp, then rename).

Usage: /usr/bin/python3 -m mini.knowledge --facts FACTS.json --out FILE.json
Exit codes: 0 written, 1 a source is missing or malformed, 2 usage error.
"""

import argparse
import gzip
import hashlib
import json
import os
import re
import subprocess
import sys
import unicodedata
import xml.etree.ElementTree as ET

from mini import camera

SCHEMA = "wiser-mini-knowledge-1"
MAX_TEXTS = 30

EMOJI_FONT = "/usr/share/fonts/truetype/noto/NotoColorEmoji.ttf"
EMOJI_TEST = "/usr/share/unicode/emoji/emoji-test.txt"
CLDR = "/usr/share/unicode/cldr/common"
CLDR_ANNOTATIONS = CLDR + "/annotations/en.xml"
CLDR_DERIVED = CLDR + "/annotationsDerived/en.xml"
CLDR_MAIN = CLDR + "/main/en.xml"
WORDNET = "/usr/share/wordnet"
RGB_TXT_CANDIDATES = ["/usr/share/X11/rgb.txt", "/etc/X11/rgb.txt"]

SHAPE_COLOR = "#D02020"
SHAPE_COLOR_NAME = "red"
NUMBER_COLOR = "#1A1A1A"

# WordNet 3.0 lexicographer files (lexnames), noun part.
LEXNAMES = {3: "noun.Tops", 4: "noun.act", 5: "noun.animal", 6: "noun.artifact",
            7: "noun.attribute", 8: "noun.body", 9: "noun.cognition", 10: "noun.communication",
            11: "noun.event", 12: "noun.feeling", 13: "noun.food", 14: "noun.group",
            15: "noun.location", 16: "noun.motive", 17: "noun.object", 18: "noun.person",
            19: "noun.phenomenon", 20: "noun.plant", 21: "noun.possession", 22: "noun.process",
            23: "noun.quantity", 24: "noun.relation", 25: "noun.shape", 26: "noun.state",
            27: "noun.substance", 28: "noun.time"}
# Generic category phrases for some lexicographer files.
LEX_PHRASE = {5: "an animal", 6: "a man-made object", 8: "a part of the body", 13: "a food",
              15: "a place", 17: "a natural object", 18: "a person", 20: "a plant",
              25: "a shape", 27: "a substance"}

# Lexicographer files of things a picture can show.
CONCRETE_LEX = {5, 6, 8, 13, 17, 20, 25, 27}

STOPWORDS = set("a an the of and or in on at to for with by from as is are be it its that this "
                "which who any some one two used into out up down over under not no".split())


class SourceError(Exception):
    pass


def Fail(message):
    raise SourceError(message)


def ReadText(path, package):
    if not os.path.isfile(path):
        Fail(f"knowledge: missing {path}; install Debian package {package}")
    with open(path, "r", encoding="utf-8") as f:
        return f.read()


def Sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def PackageVersion(package):
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f", "${Version}", package],
                             capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        Fail(f"knowledge: Debian package {package} is not installed")
    return out.stdout.strip()


def Clean(text):
    text = text.replace("_", " ").replace("\u2019", "'")
    return re.sub(r"\s+", " ", text).strip().lower()


def Article(phrase):
    return ("an " if phrase[:1] in "aeiou" else "a ") + phrase


def Dedupe(texts, limit=MAX_TEXTS):
    seen, out = set(), []
    for t in texts:
        t = Clean(t)
        if t and t not in seen:
            seen.add(t)
            out.append(t)
    return out[:limit]


def Words(text):
    return {w for w in re.findall(r"[a-z]+", text.lower()) if w not in STOPWORDS and len(w) > 2}


# ---------------------------------------------------------------- WordNet --

class WordNet:
    """Reads WordNet 3.0 noun (and adjective pertainym) data from wordnet-base."""

    def __init__(self):
        self.files = [os.path.join(WORDNET, n) for n in
                      ("data.adj", "data.noun", "index.noun", "noun.exc")]
        self.data = {}
        for n in ("data.noun", "data.adj"):
            path = os.path.join(WORDNET, n)
            if not os.path.isfile(path):
                Fail(f"knowledge: missing {path}; install Debian package wordnet-base")
            with open(path, "rb") as f:
                self.data[n] = f.read()
        self.index = {}
        for line in ReadText(os.path.join(WORDNET, "index.noun"), "wordnet-base").splitlines():
            if line.startswith(" "):
                continue
            f = line.split()
            synset_cnt, p_cnt = int(f[2]), int(f[3])
            offsets = f[6 + p_cnt:6 + p_cnt + synset_cnt]
            self.index[f[0]] = [int(o) for o in offsets]
        self.exc = {}
        for line in ReadText(os.path.join(WORDNET, "noun.exc"), "wordnet-base").splitlines():
            f = line.split()
            if len(f) >= 2:
                self.exc.setdefault(f[0], f[1])
        self.cache = {}
        self.pertainyms = self._Pertainyms()

    def _Line(self, name, offset):
        data = self.data[name]
        end = data.index(b"\n", offset)
        return data[offset:end].decode("utf-8")

    def Synset(self, offset):
        """Parses the noun synset at `offset` into a dict (cached)."""
        if offset in self.cache:
            return self.cache[offset]
        line = self._Line("data.noun", offset)
        head, _, gloss = line.partition(" | ")
        f = head.split()
        if int(f[0]) != offset:
            Fail(f"knowledge: WordNet data.noun offset {offset} does not start a synset")
        w_cnt = int(f[3], 16)
        lemmas = [f[4 + 2 * i] for i in range(w_cnt)]
        i = 4 + 2 * w_cnt
        p_cnt = int(f[i])
        pointers = []
        for k in range(p_cnt):
            sym, off, pos = f[i + 1 + 4 * k], int(f[i + 2 + 4 * k]), f[i + 3 + 4 * k]
            if pos == "n":
                pointers.append((sym, off))
        definition = gloss.strip()
        # Drop quoted example sentences: the definition is what precedes them.
        definition = re.split(r';\s*"|^"', definition)[0].strip().rstrip(";").strip()
        s = {"offset": offset, "lex": int(f[1]), "lemmas": lemmas, "pointers": pointers,
             "gloss": definition}
        self.cache[offset] = s
        return s

    def _Pertainyms(self):
        """Maps a noun synset offset to adjective lemmas that pertain to it ("french")."""
        out = {}
        for line in self.data["data.adj"].decode("utf-8").splitlines():
            if line.startswith(" "):
                continue
            head = line.partition(" | ")[0].split()
            w_cnt = int(head[3], 16)
            lemmas = [re.sub(r"\(.*\)$", "", head[4 + 2 * i]) for i in range(w_cnt)]
            i = 4 + 2 * w_cnt
            for k in range(int(head[i])):
                sym, off, pos, st = head[i + 1 + 4 * k:i + 5 + 4 * k]
                if sym == "\\" and pos == "n":
                    src = int(st[:2], 16)
                    lemma = lemmas[src - 1] if src else lemmas[0]
                    out.setdefault(int(off), [])
                    if lemma not in out[int(off)]:
                        out[int(off)].append(lemma)
        return out

    def Lookup(self, phrase):
        """Noun synset offsets for `phrase` in sense order, trying base forms."""
        key = Clean(phrase).replace(" ", "_")
        if key in self.index:
            return self.index[key]
        if key in self.exc and self.exc[key] in self.index:
            return self.index[self.exc[key]]
        for suffix, repl in (("ies", "y"), ("ches", "ch"), ("shes", "sh"), ("ses", "s"),
                             ("xes", "x"), ("zes", "z"), ("men", "man"), ("s", "")):
            if key.endswith(suffix) and key[:-len(suffix)] + repl in self.index:
                return self.index[key[:-len(suffix)] + repl]
        return []

    def Related(self, synset, symbols):
        return [self.Synset(off) for sym, off in synset["pointers"] if sym in symbols]

    def Bag(self, synset):
        words = Words(synset["gloss"]) | Words(" ".join(synset["lemmas"]).replace("_", " "))
        for h in self.Related(synset, ("@", "@i")):
            words |= Words(" ".join(h["lemmas"]).replace("_", " "))
        words |= Words(LEXNAMES.get(synset["lex"], "").split(".")[-1])
        return words

    def Choose(self, offsets, context, prefer_lex=None, max_senses=2):
        """Picks up to `max_senses` senses of a lemma.

        With `prefer_lex`, the first senses in those lexicographer files (none
        if there are none). Otherwise, of the first four senses, the one that
        shares most words with `context` (ties: the more frequent sense), plus
        others only if they share words with the context.
        """
        senses = [self.Synset(off) for off in offsets]
        if prefer_lex is not None:
            return [s for s in senses if s["lex"] in prefer_lex][:max_senses]
        # Pictures show things, so concrete senses and the most frequent sense
        # each get one point; a second sense must share words with the context.
        scored = sorted(((len(self.Bag(s) & context), rank, s) for rank, s in
                         enumerate(senses[:4])),
                        key=lambda c: (-c[0] - (c[2]["lex"] in CONCRETE_LEX) - (c[1] == 0), c[1]))
        return [s for i, (overlap, _, s) in enumerate(scored[:max_senses])
                if i == 0 or overlap > 0]

    def Texts(self, synset, name):
        """Knowledge phrases from one synset about the thing called `name`."""
        out = []
        out += [l for l in synset["lemmas"] if Clean(l) != Clean(name)]
        if synset["gloss"]:
            out.append(synset["gloss"])
        for h in self.Related(synset, ("@",)):
            out += ["a kind of " + Clean(l) for l in h["lemmas"][:2]]
        for h in self.Related(synset, ("@i",)):
            out += [Article(Clean(h["lemmas"][0]))]
        if synset["lex"] in LEX_PHRASE:
            out.append(LEX_PHRASE[synset["lex"]])
        for h in self.Related(synset, ("#p",)):
            if Clean(h["lemmas"][0]) != Clean(name):
                out.append("part of " + Clean(h["lemmas"][0]))
        for m in self.Related(synset, ("%p",))[:4]:
            if Clean(m["lemmas"][0]) != Clean(name):
                out.append(Article(Clean(name)) + " has " + Article(Clean(m["lemmas"][0])))
        for h in self.Related(synset, ("#m",))[:1]:
            lemma = next((l for l in h["lemmas"] if "_" in l), h["lemmas"][0])
            out.append("a member of " + Clean(lemma))
        return out


# ------------------------------------------------------------------ gcide --

GCIDE_INDEX = "/usr/share/dictd/gcide.index"
GCIDE_DICT = "/usr/share/dictd/gcide.dict.dz"
B64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/"


class Gcide:
    """Noun definitions from GCIDE (dict-gcide: the dictd index and its gzip'd text)."""

    def __init__(self):
        for path in (GCIDE_INDEX, GCIDE_DICT):
            if not os.path.isfile(path):
                Fail(f"knowledge: missing {path}; install Debian package dict-gcide")
        self.files = [GCIDE_INDEX, GCIDE_DICT]
        self.used = 0  # names that got a definition
        self.index = {}
        with open(GCIDE_INDEX, encoding="utf-8", errors="replace") as f:
            for line in f:
                fields = line.rstrip("\n").split("\t")
                if len(fields) < 3 or fields[0].startswith("00-"):
                    continue
                self.index.setdefault(fields[0].lower(), []).append(
                    (self.Number(fields[1]), self.Number(fields[2])))
        with gzip.open(GCIDE_DICT) as f:
            self.data = f.read()

    @staticmethod
    def Number(text):
        value = 0
        for ch in text:
            value = value * 64 + B64.index(ch)
        return value

    @staticmethod
    def Unnest(text, open_ch, close_ch):
        """`text` without its (possibly nested) open_ch ... close_ch groups."""
        out, depth = [], 0
        for ch in text:
            if ch == open_ch:
                depth += 1
            elif ch == close_ch and depth:
                depth -= 1
            elif depth == 0:
                out.append(ch)
        return "".join(out)

    def Definitions(self, word, max_senses=1, max_words=30):
        """The first sentences of the first noun senses of `word` (its longest entries
        first: the main entry, not a compound's), cleaned of markup."""
        out = []
        entries = sorted(self.index.get(word.lower(), []), key=lambda e: -e[1])[:3]
        for offset, length in entries:
            text = " ".join(self.data[offset:offset + length].decode("utf-8", "replace").split())
            text = re.sub(r"\\[^\\]*\\", " ", text)                # pronunciations
            text = self.Unnest(self.Unnest(text, "[", "]"), "(", ")")  # sources, labels
            pos = re.search(r",? n\.(?: pl\.[^.]*\.)?\s", text)
            if not pos or pos.start() > 60:
                continue
            text = re.sub(r"[{}]", "", text[pos.end():])
            text = re.sub(r"\s+", " ", text).strip()
            for sense in re.split(r"(?:^|\s)\d+\.\s", text):
                sense = sense.strip()
                if not sense or sense.startswith(("Syn", "See", "Note", "--")):
                    continue
                first = re.split(r"(?<=[a-z])[.;:]\s", sense)[0].strip(" .;:,")
                words = first.split()
                if 3 <= len(words) <= max_words and Ascii(first) == first:
                    out.append(first[0].lower() + first[1:])
                if len(out) >= max_senses:
                    return out
        return out


# ------------------------------------------------------------------ emoji --

def FontCharset(path):
    if not os.path.isfile(path):
        Fail(f"knowledge: missing {path}; install Debian package fonts-noto-color-emoji")
    try:
        out = subprocess.run(["fc-query", "--format=%{charset}\n", path],
                             capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        Fail(f"knowledge: fc-query failed on {path} ({e}); install Debian package fontconfig")
    cps = set()
    for tok in out.split():
        a, _, b = tok.partition("-")
        cps.update(range(int(a, 16), int(b or a, 16) + 1))
    if not cps:
        Fail(f"knowledge: fc-query reported an empty charset for {path}")
    return cps


def EmojiTest():
    """Fully-qualified emoji from emoji-test.txt: (code points tuple) -> name."""
    out = {}
    for line in ReadText(EMOJI_TEST, "unicode-data").splitlines():
        m = re.match(r"^([0-9A-F ]+?)\s*; fully-qualified\s*# \S+ E\d+\.\d+ (.*)$", line)
        if m:
            out[tuple(int(c, 16) for c in m.group(1).split())] = m.group(2).strip()
    if not out:
        Fail(f"knowledge: no fully-qualified emoji found in {EMOJI_TEST}")
    return out


def CldrAnnotations():
    """Code points string (FE0F removed) -> (tts name or None, keywords list)."""
    out = {}
    for path in (CLDR_DERIVED, CLDR_ANNOTATIONS):  # the main file wins
        ReadText(path, "unicode-cldr-core")
        for a in ET.parse(path).getroot().iter("annotation"):
            cp = a.get("cp", "").replace("\uFE0F", "")
            name, keywords = out.get(cp, (None, []))
            if a.get("type") == "tts":
                name = a.text.strip()
            else:
                keywords = [k.strip() for k in (a.text or "").split("|") if k.strip()]
            out[cp] = (name, keywords)
    return out


def EmojiPictures(wn, cldr, tests, charset, gcide):
    pictures = []
    for cps, test_name in sorted(tests.items()):
        base = [c for c in cps if c != 0xFE0F]
        if len(base) != 1 or base[0] < 0x203C or base[0] not in charset:
            continue
        if len(cps) == 2 and cps[1] != 0xFE0F:
            continue
        cp = base[0]
        name, keywords = cldr.get(chr(cp), (None, []))
        name = Clean(name or test_name)
        offsets = wn.Lookup(name)
        # "a kangaroo", but no article before an adjective name ("foggy").
        is_noun = bool(offsets) or bool(wn.Lookup(name.split()[-1]))
        texts = [name] + ([Article(name)] if is_noun else []) + keywords
        context = Words(" ".join(keywords)) - Words(name)
        n_plain = len(texts)
        face = re.fullmatch(r"(.+) face", name)
        if offsets:
            for s in wn.Choose(offsets, context):
                texts += wn.Texts(s, name)
        elif face and wn.Lookup(face.group(1)):
            # "mouse face", "grinning face": the face of a mouse, a grin.
            texts.append("a face")
            for s in wn.Choose(wn.Lookup(face.group(1)), context, max_senses=1):
                texts += wn.Texts(s, face.group(1))
        elif " " in name:
            head = name.split()[-1]
            offsets = wn.Lookup(head)
            if offsets:
                texts.append("a kind of " + head)
                # "red heart", "white medium star": the head is a shape if it can be.
                senses = wn.Choose(offsets, set(), prefer_lex={25}, max_senses=1)
                for s in senses or wn.Choose(offsets, context, max_senses=1):
                    texts.append(s["gloss"])
        if len(texts) == n_plain:
            # "person frowning" -> "frown", "foggy" -> "fog": a keyword that
            # shares its stem with a word of the name.
            name_words = re.findall(r"[a-z]+", name)
            for k in map(Clean, keywords):
                if (len(k) >= 3 and any(w.startswith(k[:4]) for w in name_words)
                        and wn.Lookup(k)):
                    for s in wn.Choose(wn.Lookup(k), context, max_senses=1):
                        texts += wn.Texts(s, k)
                    break
        # GCIDE's definitions of the name (or, for "red apple", of its head noun) go first
        # among the facts, so that Dedupe's limit keeps them.
        definitions = gcide.Definitions(name) or (
            gcide.Definitions(name.split()[-1], max_senses=1) if " " in name else [])
        gcide.used += bool(definitions)
        texts = texts[:n_plain] + definitions + texts[n_plain:]
        hexcp = f"{cp:04X}"
        pictures.append({"id": "emoji-" + hexcp, "source": {"emoji": hexcp}, "name": name,
                         "texts": Dedupe(texts)})
    return pictures


# ------------------------------------------------------------------ flags --

COUNTRY_ALIASES = {  # CLDR name -> WordNet lemma, where the two spell it differently
    "CD": ["Democratic Republic of the Congo"], "CG": ["Republic of the Congo"],
    "CI": ["Ivory Coast"], "CZ": ["Czech Republic"], "KP": ["North Korea"],
    "KR": ["South Korea"], "MK": ["Macedonia"], "SZ": ["Swaziland"], "TL": ["East Timor"],
    "VA": ["Vatican City"], "FM": ["Micronesia"], "PS": ["Palestine"], "MM": ["Myanmar"],
    "US": ["United States"], "GB": ["United Kingdom"], "TR": ["Turkey"],
}


POLITY = (r"\b(republic|monarchy|kingdom|country|nation|state|principality|sultanate|emirate|"
          r"territory|colony|dependency|commonwealth|federation|confederation)\b")


def Territories():
    """Two-letter code -> [name, alternative names...] from CLDR main/en.xml."""
    ReadText(CLDR_MAIN, "unicode-cldr-core")
    out = {}
    for t in ET.parse(CLDR_MAIN).getroot().iter("territory"):
        code = t.get("type", "")
        if not re.fullmatch(r"[A-Z]{2}", code) or not t.text:
            continue
        names = out.setdefault(code, [])
        if t.get("alt") is None:
            names.insert(0, t.text.strip())
        else:
            names.append(t.text.strip())
    return out


def Ascii(text):
    text = unicodedata.normalize("NFKD", text.replace("\u2019", "'"))
    return "".join(c for c in text if not unicodedata.combining(c))


def CountryCandidates(names, code):
    out = []
    for n in COUNTRY_ALIASES.get(code, []) + names:
        n = Ascii(n)
        out += [n, n.replace("&", "and"), re.sub(r"\bSt\. ", "Saint ", n),
                re.sub(r"\s*\(.*\)", "", n), n.split(" - ")[0]]
        m = re.search(r"\((.*)\)", n)
        if m:
            out.append(m.group(1))
    return [c for i, c in enumerate(out) if c and c not in out[:i]]


def CountrySynset(wn, names, code):
    # A place first, a polity before other places ("Japan" the monarchy, not
    # the islands); failing that a land mass (Antarctica) or a body (the EU).
    for lex in (15, 17, 14):
        senses = []
        for cand in CountryCandidates(names, code):
            senses += wn.Choose(wn.Lookup(cand), set(), prefer_lex={lex}, max_senses=6)
        for s in senses:
            if re.search(POLITY, s["gloss"]):
                return s
        if senses:
            return senses[0]
    return None


def FlagPictures(wn, cldr, tests, territories):
    pictures, matched = [], 0
    for cps in sorted(tests):
        if len(cps) != 2 or not all(0x1F1E6 <= c <= 0x1F1FF for c in cps):
            continue
        code = "".join(chr(ord("A") + c - 0x1F1E6) for c in cps)
        if code not in territories:
            Fail(f"knowledge: flag {code} has no territory name in {CLDR_MAIN}")
        names = territories[code]
        country = names[0]
        texts = [f"flag of {country}"]
        for n in names:
            texts += [f"the flag of {n}", f"the national flag of {n}"]
        texts += cldr.get("".join(map(chr, cps)), (None, []))[1]
        texts += ["a flag", "a national flag"]
        s = CountrySynset(wn, names, code)
        if s is not None:
            matched += 1
            adjs = [a for a in wn.pertainyms.get(s["offset"], []) if not a.startswith(("anti", "pro-"))]
            for adj in adjs[:2]:
                texts.append(f"the {Clean(adj)} flag")
            texts.append(s["gloss"])
            texts += [l for l in s["lemmas"] if Clean(l) != Clean(country)]
            for h in wn.Related(s, ("#p",))[:3]:
                if Clean(h["lemmas"][0]) != Clean(country):
                    texts.append(f"{country} is in {Clean(h['lemmas'][0])}")
            country_names = sorted({Clean(Ascii(n)) for n in names} |
                                   {Clean(l) for l in s["lemmas"]})
            capital_of = re.compile(r"\bcapital (and largest city )?of (the )?(" +
                                    "|".join(re.escape(n) for n in country_names) + r")\b")
            for m in wn.Related(s, ("%p",)):
                if capital_of.search(Ascii(m["gloss"].lower())):
                    capital = Clean(m["lemmas"][0])
                    texts += [f"the capital of {country} is {capital}", m["gloss"]]
                    break
        pictures.append({"id": "flag-" + code,
                         "source": {"emoji": " ".join(f"{c:04X}" for c in cps)},
                         "name": f"flag of {country}", "texts": Dedupe(texts)})
    return pictures, matched


# ---------------------------------------------------------------- numbers --

ONES = ["zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
        "eleven", "twelve", "thirteen", "fourteen", "fifteen", "sixteen", "seventeen",
        "eighteen", "nineteen"]
TENS = ["", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety"]
NUMBER_NAMES = {0: ["nothing", "none"], 2: ["a pair", "a couple"], 12: ["a dozen"],
                13: ["a baker's dozen"], 20: ["a score"], 24: ["two dozen"], 40: ["two score"],
                50: ["half a hundred"], 100: ["a hundred", "a century"]}


def NumberWord(n):
    if n < 20:
        return ONES[n]
    if n < 100:
        return TENS[n // 10] + ("" if n % 10 == 0 else "-" + ONES[n % 10])
    if n == 100:
        return "one hundred"
    Fail(f"knowledge: NumberWord({n}) out of range 0..100")


def IsPrime(n):
    return n >= 2 and all(n % d for d in range(2, int(n ** 0.5) + 1))


def NumberPictures(wn):
    pictures = []
    for n in range(0, 101):
        w = NumberWord(n)
        texts = [str(n), w, f"the number {w}"]
        if n < 10:
            texts.append(f"the digit {w}")
        texts += NUMBER_NAMES.get(n, [])
        if n >= 1:
            texts += [f"one more than {NumberWord(n - 1)}", f"the number after {NumberWord(n - 1)}"]
        if n < 100:
            texts += [f"one less than {NumberWord(n + 1)}", f"the number before {NumberWord(n + 1)}"]
        if n >= 2:
            a = n // 2
            texts.append(f"{NumberWord(a)} plus {NumberWord(n - a)}")
        if n <= 90:
            texts.append(f"{NumberWord(n + 10)} minus ten")
        if 2 * n <= 100 and n >= 1:
            texts.append(f"half of {NumberWord(2 * n)}")
        if n >= 2 and n % 2 == 0:
            texts += [f"two times {NumberWord(n // 2)}", f"twice {NumberWord(n // 2)}"]
        r = int(round(n ** 0.5))
        if r * r == n and n >= 4:
            texts += [f"{NumberWord(r)} times {NumberWord(r)}", f"{NumberWord(r)} squared"]
        if n % 10 == 0 and 10 <= n <= 100:
            texts.append(f"{NumberWord(n // 10)} times ten")
        if 10 <= n < 100:
            tens, ones = divmod(n, 10)
            texts.append(f"{NumberWord(tens)} ten{'s' if tens > 1 else ''}" +
                         (f" and {NumberWord(ones)} one{'s' if ones > 1 else ''}" if ones else ""))
        if 2 <= n <= 10:
            texts.append(f"{w} ones")
        if n >= 1:
            texts.append("an even number" if n % 2 == 0 else "an odd number")
        if IsPrime(n):
            texts.append("a prime number")
        for s in wn.Choose(wn.Lookup(w), set(), prefer_lex={23}, max_senses=1):
            texts.append(s["gloss"])
        pictures.append({"id": f"number-{n}", "source": {"text": str(n), "color": NUMBER_COLOR},
                         "name": str(n), "texts": Dedupe(texts)})
    return pictures


# ----------------------------------------------------------------- shapes --

SIDES = {"triangle": 3, "square": 4, "rectangle": 4, "diamond": 4, "pentagon": 5, "hexagon": 6,
         "octagon": 8}
SHAPE_FACTS = {  # generic geometry, one or two phrases per shape
    "circle": ["a round shape", "a shape with no corners"],
    "oval": ["an egg shape", "a stretched circle"],
    "ring": ["a circle with a hole in the middle", "a round band"],
    "semicircle": ["half a circle", "a half circle"],
    "crescent": ["the shape of the moon in its first or last quarter"],
    "star": ["a star shape", "a shape with pointed tips"],
    "heart": ["a heart shape", "a symbol of love"],
    "cross": ["a plus sign", "two bars that cross"],
    "arrow": ["an arrow shape", "a sign that points in a direction"],
    "square": ["a shape with four equal sides"],
    "rectangle": ["a shape with four right angles"],
    "diamond": ["a rhombus", "a square standing on a corner"],
}


def ShapePictures(wn, shape_names):
    pictures = []
    for name in sorted(shape_names):
        texts = [name, Article(name), f"{Article(SHAPE_COLOR_NAME)} {name}", "a shape",
                 "a geometric shape"]
        if name in SIDES:
            k = NumberWord(SIDES[name])
            texts += [f"a shape with {k} sides", f"a shape with {k} corners", "a polygon"]
        texts += SHAPE_FACTS.get(name, [])
        # The senses filed as shapes; failing those, marks (cross, arrow).
        for lex in ({25}, {7, 10}):
            senses = wn.Choose(wn.Lookup(name), set(), prefer_lex=lex, max_senses=2)
            for s in senses:
                texts += wn.Texts(s, name)
            if senses:
                break
        pictures.append({"id": "shape-" + name, "source": {"shape": name, "color": SHAPE_COLOR},
                         "name": name, "texts": Dedupe(texts)})
    return pictures


# ---------------------------------------------------------------- colours --

def RgbPath():
    for p in RGB_TXT_CANDIDATES:
        if os.path.isfile(p):
            return p
    Fail(f"knowledge: no rgb.txt in {', '.join(RGB_TXT_CANDIDATES)}; install x11-common")


def Colours(path):
    """X11 colour names, normalised to lowercase words, numbered variants dropped."""
    out = {}
    for line in ReadText(path, "x11-common").splitlines():
        m = re.match(r"^\s*(\d+)\s+(\d+)\s+(\d+)\s+(.+?)\s*$", line)
        if not m:
            continue
        raw = m.group(4)
        if re.search(r"\d$", raw):
            continue  # gray41, SeaGreen3: keep only the base names
        name = re.sub(r"(?<=[a-z])(?=[A-Z])", " ", raw)
        name = re.sub(r"\s+", " ", name).strip().lower()
        rgb = [int(m.group(i)) for i in (1, 2, 3)]
        if name in out and out[name] != rgb:
            Fail(f"knowledge: {path} gives '{name}' two values {out[name]} and {rgb}")
        out[name] = rgb
    return [{"name": n, "rgb": out[n]} for n in sorted(out)]


# ------------------------------------------------------------------- main --

def Build(shape_names):
    charset = FontCharset(EMOJI_FONT)
    tests = EmojiTest()
    cldr = CldrAnnotations()
    wn = WordNet()
    gcide = Gcide()
    rgb_path = RgbPath()

    emoji = EmojiPictures(wn, cldr, tests, charset, gcide)
    flags, flags_wn = FlagPictures(wn, cldr, tests, Territories())
    numbers = NumberPictures(wn)
    shapes = ShapePictures(wn, shape_names)
    colours = Colours(rgb_path)

    print(f"knowledge: fonts-noto-color-emoji+unicode-data: {len(emoji)} single-code-point emoji",
          file=sys.stderr)
    print(f"knowledge: unicode-cldr-core: {len(flags)} flags, "
          f"{sum(1 for p in emoji if chr(int(p['source']['emoji'], 16)) in cldr)} emoji with "
          f"annotations", file=sys.stderr)
    print(f"knowledge: wordnet-base: {flags_wn}/{len(flags)} countries matched; "
          f"{len(wn.cache)} synsets read", file=sys.stderr)
    print(f"knowledge: rules: {len(numbers)} numbers, {len(shapes)} shapes", file=sys.stderr)
    print(f"knowledge: x11-common: {len(colours)} colours", file=sys.stderr)
    print(f"knowledge: dict-gcide: {gcide.used} emoji with "
          f"definitions", file=sys.stderr)

    sources = [
        ("fonts-noto-color-emoji", [EMOJI_FONT]),
        ("unicode-cldr-core", [CLDR_ANNOTATIONS, CLDR_DERIVED, CLDR_MAIN]),
        ("unicode-data", [EMOJI_TEST]),
        ("wordnet-base", wn.files),
        ("dict-gcide", gcide.files),
        ("x11-common", [rgb_path]),
    ]
    return {
        "schema": SCHEMA,
        "sources": [{"package": pkg, "version": PackageVersion(pkg),
                     "files": [{"path": p, "sha256": Sha256(p)} for p in sorted(files)]}
                    for pkg, files in sorted(sources)],
        "pictures": sorted(emoji + flags + numbers + shapes, key=lambda p: p["id"]),
        "colours": colours,
    }


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--facts", required=True,
                        help="scene facts of the wiser binary (`wiser facts --out FILE`): the shapes")
    parser.add_argument("--out", required=True, help="JSON file to write (atomically)")
    args = parser.parse_args(argv)  # exits 2 on a usage error
    try:
        table = Build(camera.load(args.facts).picture_shapes)
    except FileNotFoundError as e:
        print(f"knowledge: {e}", file=sys.stderr)
        return 1
    except (SourceError, ET.ParseError) as e:
        print(e, file=sys.stderr)
        return 1
    text = json.dumps(table, sort_keys=True, ensure_ascii=False, indent=1) + "\n"
    tmp = args.out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
