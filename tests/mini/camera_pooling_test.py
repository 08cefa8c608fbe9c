"""The scene facts reader (mini/camera.py) and the pooling functions (mini/pooling.py).

    PYTHONPATH=.:tests/python /usr/bin/python3 tests/mini/camera_pooling_test.py <wiser> <work>

Checks that `wiser facts` writes what mini.camera reads, that the main camera projects the layout's
cubes and pictures to the pixels the committed weights were trained and probed with (pinned here,
computed by the camera code they were made with), that a missing file is an error naming the
command that writes it, and that both pooling meanings keep their exact numbers: area_downsample
the rounded integer block mean, half_size the unrounded float mean, which TorchScript compiles.
"""

import os
import shutil
import subprocess
import sys

import numpy as np
import torch
import torch.nn.functional as F

from mini import camera, pooling
from test_support import Checks

check = Checks()

# Half-size pixels (224 x 112 frames) of the cube rest positions and picture centres, as the
# camera code that made the committed weights projected them.
CUBES_PX = [[52.168410417531184, 62.140852440357655], [92.05613680584374, 62.140852440357655],
            [131.94386319415628, 62.140852440357655], [171.8315895824688, 62.140852440357655]]
PICTURES_PX = [[34.96608045431533, 90.36317249008953], [112.0, 90.36317249008953],
               [189.03391954568468, 90.36317249008953]]
TOLERANCE_PX = 1e-9  # the rounding of a rotation built in C++ instead of numpy


def main():
    wiser, work = sys.argv[1], sys.argv[2]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    path = os.path.join(work, "facts.json")
    done = subprocess.run([wiser, "facts", "--out", path, "--cards-dir", os.path.join(work, "cards")],
                          capture_output=True, text=True, timeout=120)
    if not check(done.returncode == 0, "wiser facts exits 0", done.stderr[-800:]):
        check.finish()
    facts = camera.load(path)
    main_camera = facts.cameras["main"]
    check((main_camera.width, main_camera.height) == (448, 224)
          and set(facts.cameras) == {"main", "wrist"}, "the facts name the main (448 x 224) and wrist cameras", str(facts.cameras))
    got = [main_camera.project(facts.cube_rest(i), 2).tolist() for i in range(4)]
    check(np.abs(np.array(got) - CUBES_PX).max() <= TOLERANCE_PX, "the cubes project where they did",
          f"{got} vs {CUBES_PX}")
    got = [main_camera.project(facts.picture_centre(j), 2).tolist() for j in range(3)]
    check(np.abs(np.array(got) - PICTURES_PX).max() <= TOLERANCE_PX,
          "the pictures project where they did", f"{got} vs {PICTURES_PX}")
    check(len(facts.picture_shapes) == 16 and facts.picture_shapes == sorted(facts.picture_shapes),
          "16 picture shapes, sorted", str(facts.picture_shapes))
    missing = os.path.join(work, "nowhere")
    os.makedirs(missing)
    try:
        camera.load(missing, "wiser demos --out DIR")
        check(False, "a folder without scene facts is an error")
    except FileNotFoundError as e:
        check(str(e) == f"{missing}/scene_facts.json: no scene facts (cameras, layout, shapes); "
              f"`wiser demos --out DIR` writes it, or `wiser facts --out {missing}/scene_facts.json` "
              "writes it alone", "a folder without scene facts: the error names both commands", str(e))

    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, size=(3, 224, 448, 3), dtype=np.uint8)
    f = frames.astype(np.uint16)
    blocks = (f[..., 0::2, 0::2, :] + f[..., 1::2, 0::2, :] + f[..., 0::2, 1::2, :]
              + f[..., 1::2, 1::2, :])
    check(np.array_equal(pooling.area_downsample(frames, (112, 224)),
                         ((blocks + 2) // 4).astype(np.uint8)),
          "area_downsample: the rounded 2 x 2 mean, exactly")
    sums = frames.reshape(3, 56, 4, 112, 4, 3).astype(np.uint32).sum(axis=(2, 4))
    check(np.array_equal(pooling.area_downsample(frames, (56, 112)),
                         ((sums + 8) // 16).astype(np.uint8)), "area_downsample: the rounded 4 x 4 mean, exactly")
    try:
        pooling.area_downsample(frames, (100, 224))
        check(False, "area_downsample refuses a size that does not divide")
    except ValueError as e:
        check("224 x 448 images cannot be reduced to 100 x 224" in str(e),
              "area_downsample: a size that does not divide is an error naming both", str(e))
    x = torch.from_numpy(frames)
    reference = F.avg_pool2d(x.permute(0, 3, 1, 2).to(torch.float32) / 255.0, 2)
    check(torch.equal(pooling.half_size(x), reference), "half_size: the unrounded mean, bit for bit")
    scripted = torch.jit.script(pooling.half_size)
    check(torch.equal(scripted(x), reference), "half_size scripts (torch.jit) to the same numbers")
    check.finish()


if __name__ == "__main__":
    main()
