"""What a trained artefact records about how it was made: revision stamps, digests, manifests.

Used by mini/train.py, mini/gwm.py, mini/second_hop.py, mini/probe.py and the chunk policy's
train.py, so that every manifest states its revision in one format, the one `wiser version` and
the run folders' `git_revision` use (cmake/revision.cmake).
"""

import hashlib
import json
import os
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def revision(folder: str = ROOT) -> str:
    """The checkout's commit in 12 hex digits, with "-dirty" when a tracked file differs from it
    ("3f2a9c1b7d4e-dirty"); "unknown" without git or outside a checkout. The same command and
    format as cmake/revision.cmake, which stamps the wiser binary."""
    try:
        described = subprocess.run(
            ["git", "-C", folder, "describe", "--always", "--abbrev=12", "--dirty", "--exclude=*"],
            capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    head = described[:-len("-dirty")] if described.endswith("-dirty") else described
    if not head or any(c not in "0123456789abcdef" for c in head):
        return "unknown"
    return described


def sha256_file(path: str) -> str:
    """The 64 hex digits of SHA-256 of a file's bytes, read in blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def state_sha256(module) -> str:
    """Digest of a torch module's parameters and buffers (names, dtypes, shapes, bytes), in order.

    What determinism is checked by: the TorchScript file itself also holds generated code whose
    bytes can differ between two exports of equal weights."""
    import torch
    h = hashlib.sha256()
    for name, t in module.state_dict().items():
        t = t.detach().contiguous().cpu()
        h.update(f"{name}:{t.dtype}:{tuple(t.shape)}".encode())
        h.update(t.numpy().tobytes() if t.dtype != torch.bfloat16 else t.float().numpy().tobytes())
    return h.hexdigest()


def write_json(path: str, value, sort_keys: bool = False) -> None:
    """Writes `value` as indented JSON and a newline, atomically (PATH.tmp, then rename).
    sort_keys=False keeps the order the manifest was written in."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(value, f, indent=2, sort_keys=sort_keys)
        f.write("\n")
    os.replace(tmp, path)


def command(module: str, argv) -> str:
    """The command line that re-makes an artefact: `/usr/bin/python3 -m MODULE ARGS...`."""
    return " ".join(["/usr/bin/python3", "-m", module] + list(argv))
