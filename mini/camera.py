"""The scene facts the wiser binary writes (benchmark/scene_facts.h): cameras, layout, shapes.

Python never copies them: `wiser render`, `wiser demos` and `wiser corpus` write
OUT/scene_facts.json beside their images, and `wiser facts --out FILE` writes the same file alone.
"""

import json
import os
from typing import List

import numpy as np

SCHEMA_VERSION = 1
FILE_NAME = "scene_facts.json"


class Camera:
    """A pinhole camera of the facts file: intrinsics (pixels) and pose X_WC, the camera frame C
    with +z along the optical axis, +x to image-right and +y to image-down (OpenCV)."""

    def __init__(self, name: str, facts: dict):
        self.name = name
        self.width, self.height = int(facts["width"]), int(facts["height"])
        self.fx, self.fy = float(facts["fx"]), float(facts["fy"])
        self.cx, self.cy = float(facts["cx"]), float(facts["cy"])
        self.R_WC = np.array(facts["X_WC"]["rotation"], dtype=np.float64)
        self.p_WC = np.array(facts["X_WC"]["translation"], dtype=np.float64)

    def project(self, p_W: np.ndarray, scale: float = 1.0) -> np.ndarray:
        """World point (metres) -> (u, v) pixel of this camera's image, divided by `scale`
        (2: the pixel in the half-size frames the models see)."""
        p_C = self.R_WC.T @ (np.asarray(p_W, dtype=np.float64) - self.p_WC)
        return np.array([self.fx * p_C[0] / p_C[2] + self.cx,
                         self.fy * p_C[1] / p_C[2] + self.cy]) / scale


class SceneFacts:
    """One scene_facts.json: `cameras` (name -> Camera), `layout` (the table layout's numbers,
    scenes/layout.h) and `picture_shapes` (the names the picture renderer draws, sorted)."""

    def __init__(self, facts: dict, path: str):
        if facts.get("schema_version") != SCHEMA_VERSION:
            raise ValueError(f"{path}: schema_version {facts.get('schema_version')!r}; this code "
                             f"reads {SCHEMA_VERSION} (re-make it with `wiser facts --out {path}`)")
        self.path = path
        self.cameras = {name: Camera(name, c) for name, c in facts["cameras"].items()}
        self.layout = facts["layout"]
        self.picture_shapes: List[str] = list(facts["picture_shapes"])

    def cube_rest(self, slot: int) -> np.ndarray:
        """Centre of the cube of `slot` at rest (world frame, metres)."""
        return np.array([self.layout["cube_x"], self.layout["cube_y"][slot], self.layout["cube_z"]])

    def picture_centre(self, slot: int) -> np.ndarray:
        """Centre of the picture card of `slot` (world frame, metres)."""
        return np.array([self.layout["picture_x"], self.layout["picture_y"][slot],
                         self.layout["picture_z"]])


def load(path: str, made_by: str = "") -> SceneFacts:
    """The facts in `path` (a scene_facts.json, or a folder holding one). Raises
    FileNotFoundError naming the file and the command that writes it (`made_by`, e.g.
    "wiser demos --out DIR"; `wiser facts --out FILE` always works)."""
    if os.path.isdir(path):
        path = os.path.join(path, FILE_NAME)
    if not os.path.exists(path):
        how = f"`{made_by}` writes it, or " if made_by else ""
        raise FileNotFoundError(f"{path}: no scene facts (cameras, layout, shapes); {how}"
                                f"`wiser facts --out {path}` writes it alone")
    with open(path) as f:
        return SceneFacts(json.load(f), path)


