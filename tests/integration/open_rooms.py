"""A family of open single-room floor plans (HouseExpo JSON) for tests: rectangles from
4 m x 4 m to 8 m x 14 m of several aspect ratios, and L-shapes, drawn from a seed; and the
world's start nearest to a corner, to a wall's middle or to the centre."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from slam_uav.world.houseexpo import import_houseexpo

MIN_ARM_M = 2.6
"""The narrow side of an L-shape's arms, at least (the vehicle needs 0.72 m plus its view)."""


def open_room_contour(seed: int) -> tuple[list[list[float]], str]:
    """``(verts, kind)``: an open room, counter-clockwise, metres; ``kind`` rect or L."""
    rng = np.random.default_rng(seed)
    w = float(np.round(rng.uniform(4.0, 8.0), 2))
    h = float(np.round(rng.uniform(4.0, 14.0), 2))
    if rng.random() < 0.6 or min(w, h) < 2 * MIN_ARM_M:
        return [[0, 0], [w, 0], [w, h], [0, h]], "rect"
    cw = float(np.round(rng.uniform(MIN_ARM_M, w - MIN_ARM_M), 2))  # the cut-out corner
    ch = float(np.round(rng.uniform(MIN_ARM_M, h - MIN_ARM_M), 2))
    verts = [[0, 0], [w, 0], [w, h - ch], [w - cw, h - ch], [w - cw, h], [0, h]]
    return [[round(x, 2), round(y, 2)] for x, y in verts], "L"


def write_open_room(seed: int, folder: Path) -> Path:
    verts, kind = open_room_contour(seed)
    path = Path(folder) / f"open_{kind}_{seed}.json"
    path.write_text(json.dumps({"verts": verts, "id": f"open_{kind}_{seed}"}))
    return path


def start_of_kind(plan: Path, kind: str) -> int:
    """The start index nearest to a corner of the plan (``corner``), to the middle of a wall
    (``wall``), or to the plan's centroid (``centre``)."""
    spec = import_houseexpo(plan)
    verts = np.array(json.loads(plan.read_text())["verts"], dtype=float)
    starts = np.array([s.xy for s in spec.starts])
    if kind == "corner":
        targets = verts
    elif kind == "wall":
        targets = (verts + np.roll(verts, -1, axis=0)) / 2
    else:
        targets = verts.mean(axis=0, keepdims=True)
    d = np.hypot(*(starts[:, None, :] - targets[None, :, :]).transpose(2, 0, 1)).min(axis=1)
    return int(np.argmin(d))
