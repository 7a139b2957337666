"""What an agent observes: the estimate only (never the truth).

Every value is computed from the planner's input (:class:`~slam_uav.nav.base.NavInput`: the
estimated pose, grid and the latest scan, map frame), the estimator's velocity and the gyro.
Keys of the ``Dict`` observation:

* ``map`` (S, S) uint8: the estimated grid around the vehicle, heading-aligned: row 0 is
  farthest ahead, column 0 farthest to the left, the vehicle at the centre; each cell
  ``crop_resolution_m`` wide is 0 unknown, 1 free, 2 occupied: occupied if any grid cell
  under it is, else free if any is, else unknown (thin walls survive a coarse crop). The grid
  is max-pooled to about half the crop's cell and sampled closer than a pooled cell's side
  over the square root of 2, so no cell is missed at any heading; a wall may look up to one
  pooled cell thicker.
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
        # the grid is max-pooled by ``pool`` (codes: occupied > free > unknown), then sampled
        # closer than a pooled cell's side / sqrt(2): a rotated lattice misses no pooled cell
        self._pool = max(1, int(cfg.crop_resolution_m / grid_resolution_m / 2.0))
        pooled_m = self._pool * grid_resolution_m
        ratio = math.sqrt(2.0) * cfg.crop_resolution_m / pooled_m
        sub = self._sub = int(min(SUBSAMPLES_MAX, max(1, math.ceil(ratio))))
        n, res = cfg.crop_cells, cfg.crop_resolution_m
        centres = (np.arange(n) - (n - 1) / 2.0) * res
        fine = (np.arange(sub) - (sub - 1) / 2.0) * (res / sub)
        # body frame: row i -> x from +half (ahead) down, column j -> y from +half (left)
        ax = (-centres)[:, None] + fine[None, :]  # (n, sub)
        x = np.broadcast_to(ax[:, :, None, None], (n, sub, n, sub))
        y = np.broadcast_to(ax[None, None, :, :], (n, sub, n, sub))
        self._offsets = np.column_stack((x.ravel(), y.ravel()))
        self._reach_m = math.sqrt(2.0) * n * res / 2.0 + 2.0 * pooled_m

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
        """The heading-aligned crop of ``grid`` around ``here_xy`` (see the module docstring):
        work proportional to the crop, not to the map."""
        here_xy = np.asarray(here_xy, dtype=float)
        codes, origin_xy, cell_m = self._pooled_window(grid, here_xy)
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        ox, oy = self._offsets[:, 0], self._offsets[:, 1]
        cols = np.floor((here_xy[0] + c * ox - s * oy - origin_xy[0]) / cell_m).astype(np.int64)
        rows = np.floor((here_xy[1] + s * ox + c * oy - origin_xy[1]) / cell_m).astype(np.int64)
        inside = (rows >= 0) & (rows < codes.shape[0]) & (cols >= 0) & (cols < codes.shape[1])
        sampled = np.zeros(len(rows), dtype=np.uint8)
        sampled[inside] = codes[rows[inside], cols[inside]]
        n, sub = self.cfg.crop_cells, self._sub
        return sampled.reshape(n, sub, n, sub).max(axis=(1, 3))

    def _pooled_window(self, grid: OccupancyGrid, here_xy: np.ndarray):
        """Codes (unknown 0, free 1, occupied 2) of the grid around ``here_xy``, max-pooled by
        ``pool`` cells; the world xy of the window's lower-left corner and its cell side, m."""
        res, p = grid.resolution_m, self._pool
        lo_r, lo_c = (int(v[0]) for v in grid.world_to_cell((here_xy - self._reach_m)[None]))
        hi_r, hi_c = (int(v[0]) for v in grid.world_to_cell((here_xy + self._reach_m)[None]))
        n_r = (hi_r - lo_r) // p * p + p
        n_c = (hi_c - lo_c) // p * p + p
        codes = np.zeros((n_r, n_c), dtype=np.uint8)
        rows, cols = grid.shape
        r0, r1 = max(lo_r, 0), min(lo_r + n_r, rows)
        c0, c1 = max(lo_c, 0), min(lo_c + n_c, cols)
        if r0 < r1 and c0 < c1:
            lo = grid.log_odds[r0:r1, c0:c1]
            window = codes[r0 - lo_r : r1 - lo_r, c0 - lo_c : c1 - lo_c]
            window[lo <= _logit(grid.config.free_threshold)] = FREE
            window[lo >= _logit(grid.config.occupied_threshold)] = OCCUPIED
        pooled = codes.reshape(n_r // p, p, n_c // p, p).max(axis=(1, 3))
        origin = grid.cell_to_world(np.array([lo_r]), np.array([lo_c]))[0] - res / 2.0
        return pooled, origin, res * p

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
