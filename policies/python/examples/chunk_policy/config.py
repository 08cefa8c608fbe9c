"""Training configuration: defaults, strict parsing, overrides.

A configuration is a JSON object with the sections below; a file needs to hold only what differs
from the defaults. Unknown keys are errors naming the key path and the valid keys, so a typo never
trains a different model than the one asked for.
"""
import copy
import json

DEFAULTS = {
    "name": "chunk-policy",
    "seed": 0,
    "data": {
        "main_size": [56, 112],      # main camera 224 x 448 reduced 4x (height, width)
        "wrist_size": [32, 32],      # wrist camera 128 x 128 reduced 4x
        "categories": None,          # null: every category in the demonstrations
        "val_categories": [],        # train-split categories held out entirely (a test proxy)
        "val_episodes": [5],         # demonstration starts held out of every training task
        "trajectories": None,        # null: all; a number keeps the first N (for smoke tests)
    },
    "model": {
        "text_encoder": "scratch",   # scratch | mini
        "horizon": 20,               # actions per chunk
        "text_dim": 128,
        "text_layers": 2,            # scratch encoder only
        "text_heads": 4,
        "max_tokens": 40,
        "main_channels": [16, 32, 64, 64],
        "wrist_channels": [16, 32, 64],
        "keypoints": 32,
        "hidden": 512,
    },
    "mini": {
        "model": "",                 # wiser-mini text encoder (TorchScript), for text_encoder: mini
    },
    "train": {
        # 3000 steps: about 33 min at the 1.5 steps/s two shared cores gave (0.8-1.1 on a host
        # loaded with other work), inside the hour with the data reduction. Chosen on training
        # data: development runs on 3 and 7 categories (docs/training.md).
        "steps": 3000,
        "batch_size": 64,
        "lr": 1e-3,
        "min_lr": 1e-5,              # cosine decay from lr to min_lr after warm-up
        "warmup_steps": 200,
        "weight_decay": 1e-4,
        "grad_clip": 1.0,
        "gripper_weight": 0.5,       # weight of the gripper's binary cross-entropy beside the L1
        "shift_px": 2,               # random image shift augmentation (pixels at model resolution)
        "threads": 2,                # torch intra-op threads
        "eval_every": 500,           # steps between validation losses
        "val_samples": 2048,         # fixed validation frames per held-out set
    },
    "serve": {
        "replan_steps": 10,          # chunk rows wiser executes before the next query
    },
}

TEXT_ENCODERS = ("scratch", "mini")


def _merge(base, update, path):
    out = copy.deepcopy(base)
    for key, value in update.items():
        where = f"{path}.{key}" if path else key
        if key not in base:
            raise ValueError(f"config: unknown key '{where}'; valid keys"
                             f"{' of ' + path if path else ''}: {', '.join(sorted(base))}")
        if isinstance(base[key], dict):
            if not isinstance(value, dict):
                raise ValueError(f"config: '{where}' must be an object, got {json.dumps(value)}")
            out[key] = _merge(base[key], value, where)
        else:
            out[key] = value
    return out


def load(path=None, overrides=()):
    """The defaults, updated by the JSON file at `path` and by `overrides` ("train.steps=1", values
    parsed as JSON, else taken as strings). Raises ValueError for unknown keys and bad values."""
    config = copy.deepcopy(DEFAULTS)
    if path:
        with open(path) as f:
            config = _merge(config, json.load(f), "")
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"config: override {item!r} must be KEY.PATH=VALUE, e.g. "
                             "train.steps=1")
        key, text = item.split("=", 1)
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text
        update = value
        for part in reversed(key.split(".")):
            update = {part: update}
        config = _merge(config, update, "")
    check(config)
    return config


def check(config):
    m, t, d = config["model"], config["train"], config["data"]
    if m["text_encoder"] not in TEXT_ENCODERS:
        raise ValueError(f"config: model.text_encoder {m['text_encoder']!r} is not valid; valid: "
                         f"{', '.join(TEXT_ENCODERS)}")
    if m["text_encoder"] == "mini" and not config["mini"]["model"]:
        raise ValueError("config: model.text_encoder 'mini' needs mini.model (the path of "
                         "wiser-mini's text encoder)")
    for key in ("steps", "batch_size", "threads", "eval_every", "val_samples"):
        if not isinstance(t[key], int) or t[key] < 1:
            raise ValueError(f"config: train.{key} must be an integer >= 1, got {t[key]!r}")
    if not isinstance(m["horizon"], int) or not 1 <= m["horizon"] <= 120:
        raise ValueError(f"config: model.horizon must be an integer in [1, 120], got "
                         f"{m['horizon']!r}")
    r = config["serve"]["replan_steps"]
    if not isinstance(r, int) or not 1 <= r <= m["horizon"]:
        raise ValueError(f"config: serve.replan_steps must be an integer in [1, model.horizon = "
                         f"{m['horizon']}], got {r!r}")
    for key in ("main_size", "wrist_size"):
        v = d[key]
        if not (isinstance(v, list) and len(v) == 2 and
                all(isinstance(x, int) and x > 0 for x in v)):
            raise ValueError(f"config: data.{key} must be [height, width], got {json.dumps(v)}")
