"""What an agent observes: the estimate only (never the truth).

Every value is computed from the planner's input (:class:`~slam_uav.nav.base.NavInput`: the
estimated pose, grid and the latest scan, map frame), the estimator's velocity and the gyro.
Keys of the ``Dict`` observation:

* ``map`` (S, S) uint8: the estimated grid around the vehicle, heading-aligned: row 0 is
  farthest ahead, column 0 farthest to the left, the vehicle at the centre; each cell
  ``crop_resolution_m`` wide is 0 unknown, 1 free, 2 occupied (occupied if any of its
  sub-samples is, else free if any is, else unknown: thin walls survive a coarse crop; the
  sub-samples are spaced below a grid cell's side over the square root of 2, so no cell of
  the grid is missed at any heading).
* ``pose`` (4,) float32: estimated x, y (m, map frame), cos and sin of the heading.
* ``velocity`` (3,) float32: estimated body-frame vx, vy (m/s) and the gyro's yaw rate (rad/s).
* ``scan`` (B,) float32, with ``include_scan``: the LIDAR ranges from the sensor, m; beams
  without a return read the maximum range.
* ``goals`` (K, 3) float32, with ``action_type="goal"``: the candidate destinations of the
  goal action, body frame (dx, dy m) and 1 where a candidate exists (rows of 0 pad the list);
  action ``k`` flies to row ``k``.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from slam_uav.grid import OccupancyGrid
from slam_uav.gym.config import ExploreEnvConfig
from slam_uav.nav.base import NavInput

UNKNOWN, FREE, OCCUPIED = 0, 1, 2
SUBSAMPLES_MAX = 8  # per crop-cell side


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


class ObservationBuilder:
    """Builds the observation dict of one vehicle from its estimated state."""

    def __init__(
        self,
        cfg: ExploreEnvConfig,
        grid_resolution_m: float,
        scan_beams: int,
        scan_max_range_m: float,
    ) -> None:
        self.cfg = cfg
        self.beams, self.max_range_m = scan_beams, scan_max_range_m
        # sub-samples closer than a grid cell's side / sqrt(2): a rotated lattice misses no cell
        ratio = math.sqrt(2.0) * cfg.crop_resolution_m / grid_resolution_m
        sub = int(min(SUBSAMPLES_MAX, max(1, math.ceil(ratio))))
        self._sub = sub
        n, res = cfg.crop_cells, cfg.crop_resolution_m
        centres = (np.arange(n) - (n - 1) / 2.0) * res
        fine = (np.arange(sub) - (sub - 1) / 2.0) * (res / sub)
        # body frame: row i -> x from +half (ahead) down, column j -> y from +half (left)
        ax = (-centres)[:, None] + fine[None, :]  # (n, sub)
        x = np.broadcast_to(ax[:, :, None, None], (n, sub, n, sub))
        y = np.broadcast_to(ax[None, None, :, :], (n, sub, n, sub))
        self._offsets = np.column_stack((x.ravel(), y.ravel()))

    def space(self) -> spaces.Dict:
        n, cfg = self.cfg.crop_cells, self.cfg
        parts: dict[str, spaces.Space] = {
            "map": spaces.Box(0, OCCUPIED, (n, n), np.uint8),
            "pose": spaces.Box(-np.inf, np.inf, (4,), np.float32),
            "velocity": spaces.Box(-np.inf, np.inf, (3,), np.float32),
        }
        if cfg.include_scan:
            parts["scan"] = spaces.Box(0.0, self.max_range_m, (self.beams,), np.float32)
        if cfg.action_type == "goal":
            parts["goals"] = spaces.Box(-np.inf, np.inf, (cfg.num_goals, 3), np.float32)
        return spaces.Dict(parts)

    def build(
        self,
        inp: NavInput,
        velocity_xy_map: np.ndarray,
        yaw_rate_rps: float,
        goals_xy_map: np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """The observation at ``inp`` (map frame); ``goals_xy_map`` (M, 2) in goal mode."""
        yaw = inp.pose.yaw
        c, s = math.cos(yaw), math.sin(yaw)
        v = np.asarray(velocity_xy_map, dtype=float)
        obs = {
            "map": self.crop(inp.grid, np.array([inp.pose.x, inp.pose.y]), yaw),
            "pose": np.array([inp.pose.x, inp.pose.y, c, s], dtype=np.float32),
            "velocity": np.array(
                [c * v[0] + s * v[1], -s * v[0] + c * v[1], yaw_rate_rps], dtype=np.float32
            ),
        }
        if self.cfg.include_scan:
            obs["scan"] = self._scan(inp)
        if self.cfg.action_type == "goal":
            obs["goals"] = self._goals(inp, goals_xy_map)
        return obs

    def crop(self, grid: OccupancyGrid, here_xy: np.ndarray, yaw_rad: float) -> np.ndarray:
        """The heading-aligned crop of ``grid`` around ``here_xy`` (see the module docstring)."""
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        ox, oy = self._offsets[:, 0], self._offsets[:, 1]
        pts = np.column_stack((here_xy[0] + c * ox - s * oy, here_xy[1] + s * ox + c * oy))
        rows, cols = grid.world_to_cell(pts)
        inside = grid.in_bounds(rows, cols)
        lo = np.zeros(len(pts), dtype=np.float32)
        lo[inside] = grid.log_odds[rows[inside], cols[inside]]
        occupied = lo >= _logit(grid.config.occupied_threshold)
        free = lo <= _logit(grid.config.free_threshold)
        n, sub = self.cfg.crop_cells, self._sub
        occupied = occupied.reshape(n, sub, n, sub).any(axis=(1, 3))
        free = free.reshape(n, sub, n, sub).any(axis=(1, 3))
        out = np.full((n, n), UNKNOWN, dtype=np.uint8)
        out[free] = FREE
        out[occupied] = OCCUPIED
        return out

    def _scan(self, inp: NavInput) -> np.ndarray:
        out = np.full(self.beams, self.max_range_m, dtype=np.float32)
        if inp.scan is not None and len(inp.scan.ranges_m) == self.beams:
            r = np.asarray(inp.scan.ranges_m, dtype=float)
            out[:] = np.where(np.isfinite(r), np.minimum(r, self.max_range_m), self.max_range_m)
        return out

    def _goals(self, inp: NavInput, goals_xy: np.ndarray | None) -> np.ndarray:
        out = np.zeros((self.cfg.num_goals, 3), dtype=np.float32)
        if goals_xy is None or not len(goals_xy):
            return out
        d = np.asarray(goals_xy, dtype=float)[: self.cfg.num_goals] - [inp.pose.x, inp.pose.y]
        c, s = math.cos(inp.pose.yaw), math.sin(inp.pose.yaw)
        out[: len(d), 0] = c * d[:, 0] + s * d[:, 1]
        out[: len(d), 1] = -s * d[:, 0] + c * d[:, 1]
        out[: len(d), 2] = 1.0
        return out
