"""A top-down picture of an episode: the estimated map, the vehicles and their goals.

Pure numpy (no plotting library): an (H, W, 3) uint8 image with north up, covering the
world's bounds at ``PIXEL_M`` per pixel (coarser for large worlds, so the longer side is at
most ``MAX_SIDE_PX``). Unknown cells are grey, free white, occupied black; each vehicle is a
disc in its colour at its *estimated* pose with a heading tick; goal candidates are blue dots.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from slam_uav.grid import OccupancyGrid

PIXEL_M = 0.1
MAX_SIDE_PX = 512
UNKNOWN_RGB, FREE_RGB, OCCUPIED_RGB = (150, 150, 150), (255, 255, 255), (0, 0, 0)
GOAL_RGB = (40, 90, 255)
VEHICLE_RGB = ((220, 30, 30), (30, 160, 60), (230, 140, 0), (150, 60, 200))


class TopDownRenderer:
    """Renders grids and poses onto a fixed window ``bounds_xy`` (x0, y0, x1, y1), m."""

    def __init__(self, bounds_xy: tuple[float, float, float, float], margin_m: float = 1.0):
        x0, y0, x1, y1 = bounds_xy
        self.x0, self.y0 = x0 - margin_m, y0 - margin_m
        w_m, h_m = x1 - x0 + 2 * margin_m, y1 - y0 + 2 * margin_m
        self.px_m = max(PIXEL_M, max(w_m, h_m) / MAX_SIDE_PX)
        self.width, self.height = int(math.ceil(w_m / self.px_m)), int(math.ceil(h_m / self.px_m))
        cols, rows = np.meshgrid(np.arange(self.width), np.arange(self.height))
        # pixel centres in the world; image row 0 is the top (largest y)
        self._xy = np.column_stack(
            (
                (self.x0 + (cols.ravel() + 0.5) * self.px_m),
                (self.y0 + (self.height - rows.ravel() - 0.5) * self.px_m),
            )
        )

    def render(
        self,
        grid: OccupancyGrid,
        poses: Sequence[np.ndarray],
        goals_xy: Sequence[np.ndarray] = (),
    ) -> np.ndarray:
        """The image: ``grid`` (map frame = world after alignment), ``poses`` (x, y, yaw) per
        vehicle, ``goals_xy`` (M, 2) per vehicle."""
        img = np.empty((self.height * self.width, 3), dtype=np.uint8)
        img[:] = UNKNOWN_RGB
        rows, cols = grid.world_to_cell(self._xy)
        inside = grid.in_bounds(rows, cols)
        idx = np.flatnonzero(inside)
        free = grid.free_mask()[rows[inside], cols[inside]]
        occ = grid.occupied_mask()[rows[inside], cols[inside]]
        img[idx[free]] = FREE_RGB
        img[idx[occ]] = OCCUPIED_RGB
        img = img.reshape(self.height, self.width, 3)
        for goals in goals_xy:
            for g in np.asarray(goals, dtype=float).reshape(-1, 2):
                self._disc(img, g, 0.15, GOAL_RGB)
        for i, pose in enumerate(poses):
            colour = VEHICLE_RGB[i % len(VEHICLE_RGB)]
            self._disc(img, pose[:2], 0.3, colour)
            for d in np.linspace(0.3, 0.7, 5):
                tip = pose[:2] + d * np.array([math.cos(pose[2]), math.sin(pose[2])])
                self._disc(img, tip, 0.06, colour)
        return img

    def _disc(self, img: np.ndarray, xy: np.ndarray, radius_m: float, rgb) -> None:
        c = (xy[0] - self.x0) / self.px_m
        r = self.height - (xy[1] - self.y0) / self.px_m
        rad = max(radius_m / self.px_m, 1.0)
        r0, r1 = int(max(0, r - rad)), int(min(self.height, r + rad + 1))
        c0, c1 = int(max(0, c - rad)), int(min(self.width, c + rad + 1))
        if r0 >= r1 or c0 >= c1:
            return
        rr, cc = np.mgrid[r0:r1, c0:c1]
        mask = (rr + 0.5 - r) ** 2 + (cc + 0.5 - c) ** 2 <= rad**2
        img[rr[mask], cc[mask]] = rgb
