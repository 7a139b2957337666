"""Downward sonar altimeter: one ray along the body's -z axis."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from slam_uav.config import SonarConfig
from slam_uav.sim.collision_groups import SENSOR_RAY_MASK
from slam_uav.types import Altitude


class Sonar:
    """Simulated sonar altimeter looking along body -z.

    The ray starts at the sensor itself (so a vehicle sitting on the floor still reads
    ``range_min``, as a real sonar does when too close) and ends ``range_max_m`` away; it
    ignores the vehicle's collision group. A return gets ``N(0, range_noise_std_m)`` and is
    clipped to ``[range_min_m, range_max_m]``; no return within ``range_max_m`` is ``inf``.
    One normal draw is taken per reading.

    Args:
        client_id: pybullet physics client.
        cfg: sonar parameters.
        rng: the run's generator.
        ray_mask: the collision groups the ray can hit (all but the vehicle's own).
    """

    def __init__(
        self,
        client_id: int,
        cfg: SonarConfig,
        rng: np.random.Generator,
        ray_mask: int = SENSOR_RAY_MASK,
    ) -> None:
        if not cfg.range_max_m > cfg.range_min_m:
            raise ValueError(
                f"sonar range_max_m ({cfg.range_max_m}) must exceed range_min_m ({cfg.range_min_m})"
            )
        self._client = int(client_id)
        self._cfg = cfg
        self._rng = rng
        self._mask = int(ray_mask)

    @property
    def config(self) -> SonarConfig:
        return self._cfg

    def measure(
        self, t: float, origin_world: np.ndarray, rotation_world_from_body: np.ndarray
    ) -> Altitude:
        """Reading at time ``t`` (s) for a sensor at ``origin_world`` (3,), m, on a body with
        orientation ``rotation_world_from_body`` (3x3). The range is along the tilted ray
        (not the vertical height)."""
        cfg = self._cfg
        o = np.asarray(origin_world, dtype=float).reshape(3)
        rot = np.asarray(rotation_world_from_body, dtype=float).reshape(3, 3)
        down = -rot[:, 2]
        (hit,) = p.rayTest(
            o.tolist(),
            (o + cfg.range_max_m * down).tolist(),
            collisionFilterMask=self._mask,
            physicsClientId=self._client,
        )
        noise = float(self._rng.standard_normal())  # always drawn: fixed draw count
        if hit[0] < 0:
            return Altitude(t=float(t), range_m=math.inf)
        r = hit[2] * cfg.range_max_m + cfg.range_noise_std_m * noise
        return Altitude(t=float(t), range_m=min(max(r, cfg.range_min_m), cfg.range_max_m))
