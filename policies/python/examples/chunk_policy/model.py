"""A small language-conditioned visuomotor policy with action chunking, for wiser.

Inputs: the main and wrist camera images, the 9-d joint state and the instruction. Output: the next
H actions (an ACT / pi0-style chunk), as wiser's 8-number rows: 7 absolute arm joint targets (rad)
and the gripper command (+1 open, -1 closed).

    text  -> text encoder -> t (text_dim)   [scratch: word embeddings + a small transformer;
                                            mini: a frozen encoder + a learned projection]
    image -> conv blocks, each FiLM-modulated by t -> spatial softmax keypoints (x, y per keypoint)
    [main keypoints, wrist keypoints, state MLP, t] -> MLP -> H x (7 arm deltas, 1 gripper logit)

The arm columns are predicted as offsets from the current joint positions, standardised per chunk
row and joint with statistics of the training set; the gripper as the logit of "open". Everything
here is shared by training (train.py) and serving (serve.py), so both see the same pixels, tokens
and normalisation. No state is kept between calls: one `ChunkPolicyNet` can serve any number of
episodes. Not thread-safe (a torch module): call it from one thread.
"""
import json
import re

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

STATE_SIZE = 9
ARM_JOINTS = 7
ACTION_SIZE = 8
MAIN_SOURCE = (224, 448)   # wiser's main camera, height x width
WRIST_SOURCE = (128, 128)  # wiser's default wrist camera

PAD, UNK = "<pad>", "<unk>"
_TOKEN = re.compile(r"[a-z0-9]+|[^\sa-z0-9]")


def tokenize(text: str):
    """Lower-case words and punctuation marks: 'Pick up the red cube.' -> pick up the red cube ."""
    return _TOKEN.findall(text.lower())


class Vocabulary:
    """Word-level vocabulary built from the training instructions; unseen words map to <unk>."""

    def __init__(self, words):
        self.words = list(words)
        if self.words[:2] != [PAD, UNK]:
            raise ValueError(f"Vocabulary: the first two words must be {PAD!r}, {UNK!r}")
        self.index = {w: i for i, w in enumerate(self.words)}

    @classmethod
    def build(cls, instructions):
        seen = sorted({t for text in instructions for t in tokenize(text)})
        return cls([PAD, UNK] + seen)

    def encode(self, texts, max_tokens):
        """Token ids (len(texts), L) int64: L = the longest text's token count, at most
        max_tokens (longer texts are truncated); shorter rows are padded with 0."""
        rows = [[self.index.get(t, 1) for t in tokenize(text)][:max_tokens] for text in texts]
        ids = np.zeros((len(texts), max(1, max(len(r) for r in rows))), np.int64)
        for i, tokens in enumerate(rows):
            ids[i, :len(tokens)] = tokens
        return torch.from_numpy(ids)

    def unknown_words(self, text):
        return [t for t in tokenize(text) if t not in self.index]


class ScratchTextEncoder(nn.Module):
    """Word embeddings and a small transformer learned from scratch; masked mean pooling."""

    def __init__(self, vocab_size, dim, layers, heads, max_tokens):
        super().__init__()
        self.embed = nn.Embedding(vocab_size, dim, padding_idx=0)
        self.position = nn.Parameter(torch.zeros(max_tokens, dim))
        nn.init.normal_(self.position, std=0.02)
        layer = nn.TransformerEncoderLayer(dim, heads, dim_feedforward=2 * dim, dropout=0.0,
                                           batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(dim)

    def forward(self, ids):
        mask = ids != 0
        x = self.embed(ids) + self.position[:ids.shape[1]]
        x = self.encoder(x, src_key_padding_mask=~mask)
        m = mask.unsqueeze(-1).float()
        return self.norm((x * m).sum(1) / m.sum(1).clamp(min=1.0))


class FrozenFeatureEncoder(nn.Module):
    """A frozen text encoder's features (computed outside, one vector per instruction) and a learned
    projection to the policy's text width."""

    def __init__(self, feature_dim, dim):
        super().__init__()
        self.project = nn.Sequential(nn.LayerNorm(feature_dim), nn.Linear(feature_dim, dim),
                                     nn.GELU(), nn.Linear(dim, dim), nn.LayerNorm(dim))

    def forward(self, features):
        return self.project(features)


class SpatialSoftmax(nn.Module):
    """Per channel, the softmax-weighted mean image position (x, y in [-1, 1]): 2 numbers each."""

    def forward(self, x):
        b, c, h, w = x.shape
        weights = torch.softmax(x.reshape(b, c, h * w), dim=-1).reshape(b, c, h, w)
        ys = torch.linspace(-1.0, 1.0, h, device=x.device)
        xs = torch.linspace(-1.0, 1.0, w, device=x.device)
        ex = (weights.sum(2) * xs).sum(-1)
        ey = (weights.sum(3) * ys).sum(-1)
        return torch.cat([ex, ey], dim=1)


class FilmConvTrunk(nn.Module):
    """Strided 3x3 conv blocks (GroupNorm, FiLM from the text vector, ReLU), then keypoints."""

    def __init__(self, channels, keypoints, text_dim):
        super().__init__()
        self.convs = nn.ModuleList()
        self.norms = nn.ModuleList()
        self.films = nn.ModuleList()
        previous = 3
        for i, c in enumerate(channels):
            stride = 2 if i < len(channels) - 1 else 1
            self.convs.append(nn.Conv2d(previous, c, 3, stride=stride, padding=1))
            self.norms.append(nn.GroupNorm(min(8, c), c))
            film = nn.Linear(text_dim, 2 * c)
            nn.init.zeros_(film.weight)
            nn.init.zeros_(film.bias)
            self.films.append(film)
            previous = c
        self.keypoints = nn.Conv2d(previous, keypoints, 1)
        self.softmax = SpatialSoftmax()

    def forward(self, image, text):
        x = image
        for conv, norm, film in zip(self.convs, self.norms, self.films):
            gamma, beta = film(text).unsqueeze(-1).unsqueeze(-1).chunk(2, dim=1)
            x = F.relu(norm(conv(x)) * (1 + gamma) + beta)
        return self.softmax(self.keypoints(x))


class ChunkPolicyNet(nn.Module):
    """The whole network. `config` is the model part of a training configuration (see train.py)."""

    def __init__(self, config, vocab_size=None, text_feature_dim=None):
        super().__init__()
        m = config
        self.horizon = int(m["horizon"])
        text_dim = int(m["text_dim"])
        if m["text_encoder"] == "scratch":
            self.text = ScratchTextEncoder(vocab_size, text_dim, int(m["text_layers"]),
                                           int(m["text_heads"]), int(m["max_tokens"]))
        else:
            self.text = FrozenFeatureEncoder(text_feature_dim, text_dim)
        self.main = FilmConvTrunk(m["main_channels"], int(m["keypoints"]), text_dim)
        self.wrist = FilmConvTrunk(m["wrist_channels"], int(m["keypoints"]), text_dim)
        self.state = nn.Sequential(nn.Linear(STATE_SIZE, 64), nn.ReLU(), nn.Linear(64, 64))
        width = 4 * int(m["keypoints"]) + 64 + text_dim
        hidden = int(m["hidden"])
        self.head = nn.Sequential(nn.Linear(width, hidden), nn.LayerNorm(hidden), nn.ReLU(),
                                  nn.Linear(hidden, hidden), nn.ReLU(),
                                  nn.Linear(hidden, self.horizon * ACTION_SIZE))
        self.register_buffer("state_mean", torch.zeros(STATE_SIZE))
        self.register_buffer("state_std", torch.ones(STATE_SIZE))
        self.register_buffer("delta_mean", torch.zeros(self.horizon, ARM_JOINTS))
        self.register_buffer("delta_std", torch.ones(self.horizon, ARM_JOINTS))

    @staticmethod
    def image_input(images_u8):
        """(B, H, W, 3) uint8 -> (B, 3, H, W) float in [-0.5, 0.5]."""
        return images_u8.permute(0, 3, 1, 2).float().div(255.0).sub(0.5)

    def forward(self, main_u8, wrist_u8, state, text_input):
        """Returns (arm, gripper_logit): (B, H, 7) standardised arm offsets, (B, H) logits."""
        t = self.text(text_input)
        features = torch.cat([
            self.main(self.image_input(main_u8), t),
            self.wrist(self.image_input(wrist_u8), t),
            self.state((state - self.state_mean) / self.state_std),
            t,
        ], dim=1)
        out = self.head(features).reshape(-1, self.horizon, ACTION_SIZE)
        return out[..., :ARM_JOINTS], out[..., ARM_JOINTS]

    def actions(self, main_u8, wrist_u8, state, text_input):
        """(B, H, 8) float32: absolute arm joint targets (rad), gripper +1 open, -1 closed."""
        arm, grip = self.forward(main_u8, wrist_u8, state, text_input)
        targets = state[:, None, :ARM_JOINTS] + self.delta_mean + self.delta_std * arm
        gripper = torch.where(grip > 0, 1.0, -1.0).unsqueeze(-1)
        return torch.cat([targets, gripper], dim=-1)


def save_checkpoint(path, net, config, vocab, extra):
    """One file with everything serve.py needs (weights, configuration, vocabulary)."""
    torch.save({"format": "wiser-chunk-policy-1", "config": config, "state_dict": net.state_dict(),
                "vocabulary": None if vocab is None else vocab.words, "extra": extra}, path)


def load_checkpoint(path):
    """(net, config, vocab, extra) from `save_checkpoint`'s file; the net is in eval mode."""
    blob = torch.load(path, map_location="cpu")
    if not isinstance(blob, dict) or blob.get("format") != "wiser-chunk-policy-1":
        found = blob.get("format") if isinstance(blob, dict) else type(blob).__name__
        raise ValueError(f"{path}: not a chunk-policy checkpoint (format {found!r}; valid: "
                         "wiser-chunk-policy-1)")
    config = blob["config"]
    vocab = Vocabulary(blob["vocabulary"]) if blob["vocabulary"] is not None else None
    extra = blob["extra"]
    net = ChunkPolicyNet(config["model"], vocab_size=None if vocab is None else len(vocab.words),
                         text_feature_dim=extra.get("text_feature_dim"))
    net.load_state_dict(blob["state_dict"])
    net.eval()
    return net, config, vocab, extra


def describe(net):
    """Parameter counts per part, for logs."""
    parts = {name: sum(p.numel() for p in module.parameters())
             for name, module in net.named_children()}
    parts["total"] = sum(p.numel() for p in net.parameters())
    return json.dumps(parts)
