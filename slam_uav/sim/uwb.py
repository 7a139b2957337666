"""UWB two-way ranging from the vehicle's tag to fixed anchors, with NLOS and dropouts."""

from __future__ import annotations

from collections.abc import Sequence
from operator import itemgetter

import numpy as np
import pybullet as p

from slam_uav.config import UwbConfig
from slam_uav.errors import UserError
from slam_uav.sim.collision_groups import SENSOR_RAY_MASK
from slam_uav.types import UwbEpoch, UwbRange

LOS_RAY_SHORTFALL_M = 0.01
"""Line-of-sight rays stop this far short of the anchor so the wall it hangs on is not hit."""

_object_id = itemgetter(0)


class UwbRadio:
    """The vehicle's UWB tag ranging to every anchor once per epoch.

    Per anchor and epoch (``d`` = true 3D tag-anchor distance):

    * line of sight is decided by one ray from the tag to each anchor (ignoring the vehicle
      group, ending ``LOS_RAY_SHORTFALL_M`` short of the anchor);
    * LOS: ``d + N(0, range_noise_std_m)``;
    * NLOS (ray blocked, or multipath on a clear path with probability ``nlos_probability``):
      ``d + U(nlos_bias_min_m, nlos_bias_max_m) + N(0, nlos_noise_std_m)``, ``los=False``;
    * absent when ``d > max_range_m`` or dropped with probability ``dropout_probability``;
    * ranges are clipped at 0.

    Every epoch draws the same five full-length arrays from ``rng`` (multipath uniforms,
    biases, NLOS noise, LOS noise, dropout uniforms, in that order) regardless of geometry,
    so a run is repeatable bit for bit.

    Args:
        client_id: pybullet physics client.
        cfg: radio parameters.
        anchor_ids: one integer id per anchor.
        anchor_positions: (N, 3) anchor positions in the world frame, m.
        rng: the run's generator.
        ray_mask: the collision groups the line-of-sight rays can hit (all but the vehicle's
            own: teammates block the line of sight).
    """

    def __init__(
        self,
        client_id: int,
        cfg: UwbConfig,
        anchor_ids: Sequence[int],
        anchor_positions: np.ndarray,
        rng: np.random.Generator,
        ray_mask: int = SENSOR_RAY_MASK,
    ) -> None:
        pos = np.array(anchor_positions, dtype=float)
        if pos.size == 0:
            pos = pos.reshape(0, 3)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"anchor_positions must be (N, 3), got shape {pos.shape}")
        ids = [int(i) for i in anchor_ids]
        if len(ids) != pos.shape[0]:
            raise ValueError(f"{len(ids)} anchor ids for {pos.shape[0]} anchor positions")
        if len(set(ids)) != len(ids):
            raise ValueError(f"anchor ids must be unique, got {ids}")
        if cfg.nlos_bias_min_m > cfg.nlos_bias_max_m:
            raise UserError(
                f"config value uwb.nlos_bias_min_m ({cfg.nlos_bias_min_m}) exceeds "
                f"uwb.nlos_bias_max_m ({cfg.nlos_bias_max_m})"
            )
        self._client = int(client_id)
        self._cfg = cfg
        self._rng = rng
        self._mask = int(ray_mask)
        pos.setflags(write=False)
        self.anchor_ids: tuple[int, ...] = tuple(ids)
        self.anchor_positions = pos
        # one read-only row per anchor, shared by every message (messages never copy arrays)
        self._rows = tuple(pos[i] for i in range(pos.shape[0]))

    @property
    def config(self) -> UwbConfig:
        return self._cfg

    def line_of_sight(self, tag_position_world: np.ndarray) -> np.ndarray:
        """(N,) bool: True where no obstacle (other than the vehicle) lies between the tag
        at ``tag_position_world`` (3,), m, and the anchor."""
        n = self.anchor_positions.shape[0]
        if n == 0:
            return np.zeros(0, dtype=bool)
        tag = np.asarray(tag_position_world, dtype=float).reshape(3)
        delta = self.anchor_positions - tag
        d = np.linalg.norm(delta, axis=1)
        length = np.maximum(d - LOS_RAY_SHORTFALL_M, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(d[:, None] > 0.0, delta / d[:, None], 0.0)
        res = p.rayTestBatch(
            np.broadcast_to(tag, (n, 3)),
            tag + unit * length[:, None],
            collisionFilterMask=self._mask,
            physicsClientId=self._client,
        )
        if len(res) != n:
            raise RuntimeError(f"rayTestBatch returned {len(res)} results for {n} rays")
        blocked = np.fromiter(map(_object_id, res), dtype=np.int64, count=n) >= 0
        return ~blocked | (length <= 0.0)

    def measure(self, t: float, tag_position_world: np.ndarray) -> UwbEpoch:
        """One ranging epoch at time ``t`` (s) from the tag at ``tag_position_world`` (3,), m,
        world frame. Ranges are in anchor order; absent anchors are left out."""
        cfg = self._cfg
        rng = self._rng
        n = self.anchor_positions.shape[0]
        tag = np.asarray(tag_position_world, dtype=float).reshape(3)
        d = np.linalg.norm(self.anchor_positions - tag, axis=1)
        los_geom = self.line_of_sight(tag)

        multipath_u = rng.random(n)
        bias = rng.uniform(cfg.nlos_bias_min_m, cfg.nlos_bias_max_m, n)
        nlos_noise = rng.normal(0.0, cfg.nlos_noise_std_m, n)
        los_noise = rng.normal(0.0, cfg.range_noise_std_m, n)
        dropout_u = rng.random(n)

        los = los_geom & (multipath_u >= cfg.nlos_probability)
        ranges = np.where(los, d + los_noise, d + bias + nlos_noise)
        np.maximum(ranges, 0.0, out=ranges)
        present = (d <= cfg.max_range_m) & (dropout_u >= cfg.dropout_probability)

        t = float(t)
        out = tuple(
            UwbRange(
                t=t,
                anchor_id=self.anchor_ids[i],
                range_m=float(ranges[i]),
                anchor_position_m=self._rows[i],
                los=bool(los[i]),
            )
            for i in np.flatnonzero(present)
        )
        return UwbEpoch(t=t, ranges=out)
