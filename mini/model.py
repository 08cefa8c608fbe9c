"""wiser-mini: a small vision-language embedding model for WISER frames and clips.

One L2-normalised space of 196 dimensions, in three named parts:

    colour   (64)  what colour the object at the gripper is
    picture (128)  what the picture under the gripper shows
    position  (4)  where in the row of cubes the gripper is (square roots of
                   probabilities over the four slots, left to right)

Image side (`encode_clips`, `encode_frames`): a frame (main camera, 448 x 224,
pooled to 224 x 112) goes through a small CNN that locates two points, the
gripper's tool centre point (TCP) and the point on the table below it; a
colour tower reads a small glimpse at the TCP, a picture tower a wide glimpse
at the ground point, and a position head reads the ground point. Each part is
normalised and the three are concatenated and divided by sqrt(3). A clip is
embedded by its last frame: where the candidate ends up is what its sub-task
is about.

Text side (`encode_text`): lower-case words (letters and digits, and the
arithmetic symbols), each read as the mean of its pieces' vectors (the word
and its character 3- to 5-grams, fastText's scheme, so a word never seen in
training is read from the n-grams it shares with known words, and no word is
dropped), one attention pooling per part (the position part over two
transformer layers, for word order), and one gate per part (how much the text talks about colour, pictures
or positions: the largest over its words). The text embedding is the gated
parts, normalised.

Both sides are TorchScript-compatible; `export.py` writes the module that the
C++ `mini` backend loads (methods `encode_text(List[str])` and
`encode_clips(uint8 [N, K, 224, 448, 3])`).
"""

import math
from typing import Dict, List, Tuple

import torch
import torch.nn as nn
import torch.nn.functional as F

from mini.pooling import half_size

COLOUR_DIM = 64
PICTURE_DIM = 128
SLOTS = 4
EMBED_DIM = COLOUR_DIM + PICTURE_DIM + SLOTS

# Frames as stored in the corpus and as the model works on them (literals in
# the scripted code below, too).
FRAME_W, FRAME_H = 224, 112
# Glimpses, in frame pixels: (height, width) read and (height, width) sampled.
# (TorchScript reads no module globals: the scripted code repeats these
# numbers as literals; keep them equal.)
COLOUR_GLIMPSE = (20.0, 20.0)
COLOUR_SAMPLES = (16, 16)
PICTURE_GLIMPSE = (56.0, 104.0)
PICTURE_SAMPLES = (28, 52)
# Locator heatmap cells (of the 56 x 112 input, stride 2).
HEAT_H, HEAT_W = 28, 56


def conv(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout),
                         nn.ReLU(inplace=True))


class Locator(nn.Module):
    """Frame (B, 3, 112, 224) in [0, 1] -> heatmap logits (B, 2, 28, 56): TCP, ground point."""

    def __init__(self, width: int = 16):
        super().__init__()
        self.body = nn.Sequential(conv(3, width), conv(width, 2 * width, 2), conv(2 * width, 2 * width),
                                  conv(2 * width, 2 * width), conv(2 * width, 2 * width))
        self.head = nn.Conv2d(2 * width, 2, 1)

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        x = F.avg_pool2d(frames, 2)  # 56 x 112
        return self.head(self.body(x))


def heat_to_points(heat: torch.Tensor) -> torch.Tensor:
    """Heatmap logits (B, 2, h, w) -> expected points (B, 2, 2) as (u, v) frame pixels."""
    b, k, h, w = heat.shape
    p = torch.softmax(heat.reshape(b, k, h * w), dim=2).reshape(b, k, h, w)
    cell_u = (torch.arange(w, dtype=heat.dtype, device=heat.device) + 0.5) * (224.0 / w)
    cell_v = (torch.arange(h, dtype=heat.dtype, device=heat.device) + 0.5) * (112.0 / h)
    u = (p.sum(dim=2) * cell_u).sum(dim=2)
    v = (p.sum(dim=3) * cell_v).sum(dim=2)
    return torch.stack([u, v], dim=2)


def glimpse(frames: torch.Tensor, centres: torch.Tensor, size: Tuple[float, float],
            samples: Tuple[int, int]) -> torch.Tensor:
    """Bilinear crops (B, 3, samples) of `size` (h, w) pixels centred at (B, 2) (u, v) pixels."""
    b = frames.shape[0]
    fw = float(frames.shape[3])
    fh = float(frames.shape[2])
    theta = torch.zeros(b, 2, 3, dtype=frames.dtype, device=frames.device)
    theta[:, 0, 0] = size[1] / fw
    theta[:, 1, 1] = size[0] / fh
    theta[:, 0, 2] = centres[:, 0] / fw * 2.0 - 1.0
    theta[:, 1, 2] = centres[:, 1] / fh * 2.0 - 1.0
    grid = F.affine_grid(theta, [b, 3, samples[0], samples[1]], align_corners=False)
    return F.grid_sample(frames, grid, mode="bilinear", padding_mode="zeros", align_corners=False)


class Tower(nn.Module):
    """A glimpse (B, 3, h, w) -> (B, dim), L2-normalised."""

    def __init__(self, dim: int, width: int, depth: int):
        super().__init__()
        layers = [conv(3, width)]
        c = width
        for _ in range(depth):
            layers += [conv(c, 2 * c, 2), conv(2 * c, 2 * c)]
            c *= 2
        self.body = nn.Sequential(*layers)
        self.head = nn.Linear(2 * c, dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.body(x - 0.5)
        y = torch.cat([y.mean(dim=(2, 3)), y.amax(dim=(2, 3))], dim=1)
        return F.normalize(self.head(y), dim=1)


class PositionHead(nn.Module):
    """Ground point (B, 2) frame pixels -> (B, 4) slot logits."""

    def __init__(self):
        super().__init__()
        self.mlp = nn.Sequential(nn.Linear(2, 64), nn.ReLU(), nn.Linear(64, 64), nn.ReLU(),
                                 nn.Linear(64, SLOTS))

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        x = torch.stack([points[:, 0] / 224.0 - 0.5, points[:, 1] / 112.0 - 0.5], dim=1)
        return self.mlp(4.0 * x)


SYMBOLS = "+*/=#×÷"


def tokenize(text: str) -> List[str]:
    """Lower-case runs of letters and digits, and arithmetic symbols as tokens of their own.

    "T-shirt's" -> ["t", "shirt", "s"]; "2 + 6" -> ["2", "+", "6"]; a "-" between a space or a
    digit and a space or a digit is a minus sign ("8 - 1", "8-1"), elsewhere it joins words."""
    words: List[str] = []
    current = ""
    chars = list(text.lower())
    for i, ch in enumerate(chars):
        minus = False
        if ch == "-":
            before = chars[i - 1] if i > 0 else " "
            after = chars[i + 1] if i + 1 < len(chars) else " "
            minus = (before == " " or before.isdigit()) and (after == " " or after.isdigit())
        if ch.isalnum():
            current += ch
            continue
        if current != "":
            words.append(current)
            current = ""
        if minus or "+*/=#×÷".find(ch) >= 0:  # SYMBOLS (TorchScript reads no globals)
            words.append(ch)
    if current != "":
        words.append(current)
    return words


def word_pieces(word: str, min_n: int = 3, max_n: int = 5) -> List[str]:
    """The pieces a word is read by: the word itself and its character n-grams (fastText's),
    with "<" and ">" marking the word's ends ("cube" -> "<cube>", "<cu", "cub", ...)."""
    marked = "<" + word + ">"
    pieces = [marked]
    for n in range(min_n, max_n + 1):
        for i in range(0, len(marked) - n + 1):
            g = marked[i:i + n]
            if g != marked:
                pieces.append(g)
    return pieces


class Block(nn.Module):
    """One pre-norm transformer layer over the words of a text."""

    def __init__(self, width: int, heads: int):
        super().__init__()
        self.norm1 = nn.LayerNorm(width)
        self.attn = nn.MultiheadAttention(width, heads, batch_first=True)
        self.norm2 = nn.LayerNorm(width)
        self.ff = nn.Sequential(nn.Linear(width, 2 * width), nn.GELU(), nn.Linear(2 * width, width))

    def forward(self, x: torch.Tensor, pad: torch.Tensor) -> torch.Tensor:
        y = self.norm1(x)
        y, _ = self.attn(y, y, y, key_padding_mask=pad, need_weights=False)
        x = x + y
        return x + self.ff(self.norm2(x))


class TextEncoder(nn.Module):
    """Words read through their pieces (so no word is unknown: an unseen word is the mean of
    its known n-grams), one attention pooling and one gate per part. The colour and picture
    parts pool the word vectors themselves (what is named does not depend on word order); the
    position part pools the output of a small transformer over them, since there order is the
    meaning ("just left of the rightmost" is not "just right of the leftmost")."""

    def __init__(self, pieces: Dict[str, int], width: int = 128, layers: int = 2, heads: int = 4,
                 max_words: int = 48):
        super().__init__()
        self.pieces = pieces
        self.max_words = max_words
        n = len(pieces) + 1  # index 0: padding
        # The mean of a word's known pieces, without materialising (B, L, G, width).
        # Sparse gradients: a step touches a few thousand of the rows.
        self.table = nn.EmbeddingBag(n, width, mode="mean", padding_idx=0, sparse=True)
        nn.init.normal_(self.table.weight, std=0.3)
        with torch.no_grad():
            self.table.weight[0].zero_()
        self.place = nn.Embedding(max_words, width)
        nn.init.normal_(self.place.weight, std=0.02)
        self.blocks = nn.ModuleList([Block(width, heads) for _ in range(layers)])
        self.norm = nn.LayerNorm(width)
        self.attend = nn.Linear(width, 2)           # colour, picture: over the words
        self.attend_position = nn.Linear(width, 1)  # position: over the transformer's output
        self.gate = nn.Linear(width, 3)
        for lin in (self.attend, self.attend_position):
            nn.init.zeros_(lin.weight)
            nn.init.zeros_(lin.bias)
        nn.init.zeros_(self.gate.weight)
        nn.init.constant_(self.gate.bias, -2.0)
        self.colour = nn.Sequential(nn.Linear(width, width), nn.ReLU(), nn.Linear(width, COLOUR_DIM))
        self.picture = nn.Sequential(nn.Linear(width, 2 * width), nn.ReLU(),
                                     nn.Linear(2 * width, PICTURE_DIM))
        self.position = nn.Sequential(nn.Linear(width, width), nn.ReLU(), nn.Linear(width, SLOTS))

    def word_ids(self, word: str) -> List[int]:
        out: List[int] = []
        for p in word_pieces(word):
            if p in self.pieces:
                out.append(self.pieces[p])
        return out

    def ids(self, texts: List[str]) -> torch.Tensor:
        """Texts -> piece ids (B, L, G): L words (at most max_words), G pieces per word, 0 pads.
        A word none of whose pieces is known keeps its place (-1; its vector is zero)."""
        rows: List[List[List[int]]] = []
        longest = 1
        most = 1
        for t in texts:
            row: List[List[int]] = []
            for w in tokenize(t)[:self.max_words]:
                ids = self.word_ids(w)
                row.append(ids)
                most = max(most, len(ids))
            rows.append(row)
            longest = max(longest, len(row))
        out = torch.zeros(len(texts), longest, most, dtype=torch.long)
        for i, row in enumerate(rows):
            for j, ids in enumerate(row):
                if len(ids) == 0:
                    out[i, j, 0] = -1
                for k, v in enumerate(ids):
                    out[i, j, k] = v
        return out

    def parts(self, ids: torch.Tensor, with_position: bool = True) -> Tuple[
            torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """ids (B, L, G) -> colour (B, 64) unit, picture (B, 128) unit, slot logits (B, 4),
        gates (B, 3). with_position=False skips the transformer (slot logits are zeros): for
        training steps that do not read them."""
        present = (ids != 0).any(dim=2)                       # (B, L) a word is there
        known = ids.clamp(min=0)
        b, length, g = known.shape
        words = self.table(known.reshape(b * length, g)).reshape(b, length, -1)
        mask = present.unsqueeze(2)
        a = self.attend(words).masked_fill(~mask, -1e4)
        w = torch.softmax(a, dim=1) * mask.to(words.dtype)
        pooled = torch.einsum("blp,bld->bpd", w, words)       # (B, 2, width)
        colour = F.normalize(self.colour(pooled[:, 0]), dim=1)
        picture = F.normalize(self.picture(pooled[:, 1]), dim=1)
        gates = torch.sigmoid(self.gate(words).masked_fill(~mask, -30.0).amax(dim=1))
        if not with_position:
            return colour, picture, torch.zeros(b, 4, dtype=words.dtype), gates  # 4: SLOTS
        x = words + self.place(torch.arange(length, device=ids.device)).unsqueeze(0)
        pad = ~present
        for block in self.blocks:
            x = block(x, pad)
        h = self.norm(x)
        ap = self.attend_position(h).masked_fill(~mask, -1e4)
        wp = torch.softmax(ap, dim=1) * mask.to(h.dtype)
        slots = self.position((wp * h).sum(dim=1))
        return colour, picture, slots, gates


def hop_phrase(text: str) -> str:
    """The object phrase of the planner's sub-task prompts ("Pick up the X from the table",
    "Place the grasped object to the Y on the table": policies/builtin/gwm_mpc_policy.h), so that the
    frame's own words ("object", "table") do not search the knowledge table; other texts whole."""
    t = text.strip()
    low = t.lower()
    for head, tail in [("place the grasped object to ", " on the table"), ("pick up ", " from the table")]:
        if low.startswith(head) and low.endswith(tail) and len(low) > len(head) + len(tail):
            return t[len(head):len(t) - len(tail)]
    return t


def hop_stem(word: str) -> str:
    """A light suffix stripper for the second hop's index ("giraffes" -> "giraff", "striped" ->
    "strip"): the same on both sides, so only consistency matters."""
    for suffix in ["ies", "es", "s", "ing", "ed", "ly"]:
        if len(word) > len(suffix) + 3 and word.endswith(suffix):
            return word[:len(word) - len(suffix)]
    return word


def combine(colour: torch.Tensor, picture: torch.Tensor, slot_logits: torch.Tensor,
            weights: torch.Tensor) -> torch.Tensor:
    """The joint embedding: parts scaled by weights (B, 3), concatenated, normalised."""
    slots = torch.sqrt(torch.softmax(slot_logits, dim=1) + 1e-8)
    joint = torch.cat([colour * weights[:, 0:1], picture * weights[:, 1:2],
                       slots * weights[:, 2:3]], dim=1)
    return F.normalize(joint, dim=1)


class WiserMini(nn.Module):
    hop_postings: Dict[str, List[int]]
    hop_weights: Dict[str, List[float]]
    hop_stop: Dict[str, int]

    def __init__(self, pieces: Dict[str, int], locator_width: int = 16, colour_width: int = 16,
                 picture_width: int = 16, text_width: int = 128, text_layers: int = 2):
        super().__init__()
        self.locator = Locator(locator_width)
        self.colour_tower = Tower(COLOUR_DIM, colour_width, 2)
        self.picture_tower = Tower(PICTURE_DIM, picture_width, 3)
        self.position_head = PositionHead()
        self.text = TextEncoder(pieces, text_width, text_layers)
        self.logit_scale = nn.Parameter(torch.tensor(math.log(10.0)))
        # The knowledge second hop (mini/second_hop.py; off until set_second_hop): a BM25
        # index of the knowledge table's texts, word -> (entries, term weights), and the text
        # tower's picture part of each entry's name.
        self.hop_postings: Dict[str, List[int]] = {}
        self.hop_weights: Dict[str, List[float]] = {}
        self.hop_stop: Dict[str, int] = {}
        self.register_buffer("hop_names", torch.zeros(0, PICTURE_DIM))
        self.hop_alpha = 1.0
        self.hop_beta = 1.0
        self.hop_gamma = 0.0
        self.hop_recognised = 2.0

    def set_second_hop(self, postings: Dict[str, List[int]], weights: Dict[str, List[float]],
                       stop: List[str], names: torch.Tensor, alpha: float, beta: float,
                       gamma: float, recognised: float) -> None:
        self.hop_postings = postings
        self.hop_weights = weights
        self.hop_stop = {w: 1 for w in stop}
        self.hop_names = names.detach().clone()
        self.hop_alpha = float(alpha)
        self.hop_beta = float(beta)
        self.hop_gamma = float(gamma)
        self.hop_recognised = float(recognised)

    def second_hop(self, texts: List[str], picture: torch.Tensor) -> torch.Tensor:
        """The picture part, read through the knowledge table: each entry's evidence is beta times
        its BM25 score for the phrase's words plus gamma times the similarity of the text's own
        picture part to the entry name's; the names' picture parts are mixed by the softmax of
        that, with alpha of the text's own part. A text none of whose words is indexed keeps
        its own part, and so does one the tower already recognises as a name: its own part
        within cosine `recognised` of some entry name's."""
        if self.hop_names.shape[0] == 0:
            return picture
        rows: List[torch.Tensor] = []
        for i, t in enumerate(texts):
            scores = torch.zeros(self.hop_names.shape[0], dtype=picture.dtype)
            seen: Dict[str, int] = {}
            for w in tokenize(hop_phrase(t)):
                if w in self.hop_stop:
                    continue
                s = hop_stem(w)
                if s in seen or s not in self.hop_postings:
                    continue
                seen[s] = 1
                scores.index_add_(0, torch.tensor(self.hop_postings[s], dtype=torch.long),
                                  torch.tensor(self.hop_weights[s], dtype=picture.dtype))
            similarity = self.hop_names @ picture[i]
            if len(seen) == 0 or float(similarity.max()) >= self.hop_recognised:
                rows.append(picture[i])
                continue
            evidence = self.hop_beta * scores + self.hop_gamma * similarity
            mix = torch.softmax(evidence, dim=0) @ self.hop_names
            rows.append(F.normalize(self.hop_alpha * picture[i] + (1.0 - self.hop_alpha) * mix, dim=0))
        return torch.stack(rows)

    @torch.jit.export
    def text_parts(self, texts: List[str]) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor,
                                                    torch.Tensor]:
        """Texts -> colour (N, 64), picture (N, 128), slot logits (N, 4), gates (N, 3): the text
        tower's parts, the picture part through the second hop."""
        colour, picture, slots, gates = self.text.parts(self.text.ids(texts))
        return colour, self.second_hop(texts, picture), slots, gates

    def frame_parts(self, frames: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor,
                                                         torch.Tensor]:
        """frames (B, 3, 112, 224) in [0, 1] -> colour, picture, slot logits, points (B, 2, 2)."""
        points = heat_to_points(self.locator(frames))
        colour = self.colour_tower(glimpse(frames, points[:, 0], (20.0, 20.0), (16, 16)))
        picture = self.picture_tower(glimpse(frames, points[:, 1], (56.0, 104.0), (28, 52)))
        slots = self.position_head(points[:, 1])
        return colour, picture, slots, points

    @torch.jit.export
    def encode_frames(self, frames: torch.Tensor) -> torch.Tensor:
        """uint8 (B, 224, 448, 3) main-camera frames -> (B, 196) unit embeddings."""
        x = half_size(frames)
        colour, picture, slots, _ = self.frame_parts(x)
        ones = torch.ones(x.shape[0], 3, dtype=x.dtype, device=x.device)
        return combine(colour, picture, slots, ones)

    @torch.jit.export
    def encode_clips(self, clips: torch.Tensor) -> torch.Tensor:
        """uint8 (N, K, 224, 448, 3) clips -> (N, 196): the embedding of each clip's last frame."""
        return self.encode_frames(clips[:, -1])

    @torch.jit.export
    def encode_text(self, texts: List[str]) -> torch.Tensor:
        """Texts -> (N, 196) unit embeddings."""
        colour, picture, slots, gates = self.text_parts(texts)
        return combine(colour, picture, slots, gates)

    @torch.jit.export
    def text_gates(self, texts: List[str]) -> torch.Tensor:
        """(N, 3): how much each text is about colour, pictures, positions."""
        return self.text.parts(self.text.ids(texts))[3]

    def forward(self, clips: torch.Tensor) -> torch.Tensor:
        return self.encode_clips(clips)
