"""Block-mean pooling of camera frames: the one implementation of "half size" and its kin.

Two meanings stay, because weights were trained with each and must see the same pixels:
  - rounded (`area_downsample`): exact integer means of uint8 pixels, rounded half up, on numpy
    arrays. What the stored frames are made with: wiser corpus (benchmark/cli/corpus_command.cc,
    in C++), the world model's training samples (mini/gwm.py) and the chunk policy's images, in
    training and in serving (policies/python/examples/chunk_policy);
  - unrounded (`half_size`): the float mean of each 2 x 2 block of the frame scaled to [0, 1],
    inside TorchScript. What wiser-mini's `encode_frames` and the world model's `encode_clips`
    do with the frames the C++ backend hands them (mini/model.py, mini/gwm.py), and the probe.
Which one a caller uses is part of its trained weights' contract: never swap one for the other.
"""

import numpy as np
import torch
import torch.nn.functional as F


def area_downsample(images: np.ndarray, size) -> np.ndarray:
    """(..., H, W, 3) uint8 -> (..., h, w, 3) uint8 by averaging whole blocks of pixels (rounded).

    H and W must be integer multiples of h and w; raises ValueError naming the sizes otherwise.
    Exact integer arithmetic, so training and serving see the same pixels bit for bit.
    """
    h, w = int(size[0]), int(size[1])
    H, W = images.shape[-3], images.shape[-2]
    if h <= 0 or w <= 0 or H % h or W % w:
        raise ValueError(f"area_downsample: {H} x {W} images cannot be reduced to {h} x {w}; "
                         f"valid sizes divide both ({H} x {W}) exactly, e.g. {H // 4} x {W // 4}")
    fy, fx = H // h, W // w
    if fy == 1 and fx == 1:
        return np.ascontiguousarray(images)
    # Strided sums (the sum of up to 257 pixels fits uint16): ten times faster than a
    # reshape-and-sum, which matters when the whole training split is reduced.
    acc = np.uint16 if fy * fx <= 257 else np.uint32
    rows = images[..., 0::fy, :, :].astype(acc)
    for i in range(1, fy):
        rows += images[..., i::fy, :, :]
    total = rows[..., 0::fx, :].copy()
    for j in range(1, fx):
        total += rows[..., j::fx, :]
    n = fy * fx
    return ((total + n // 2) // n).astype(np.uint8)


def half_size(frames: torch.Tensor) -> torch.Tensor:
    """uint8 (B, H, W, 3) frames -> float32 (B, 3, H / 2, W / 2) in [0, 1]: the mean of each
    2 x 2 block, unrounded. Scriptable (torch.jit)."""
    return F.avg_pool2d(frames.permute(0, 3, 1, 2).to(torch.float32) / 255.0, 2)
