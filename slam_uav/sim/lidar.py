"""Planar scanning LIDAR (Hokuyo UTM-30LX-like) simulated with one pybullet ray batch per scan."""

from __future__ import annotations

import math
from operator import itemgetter

import numpy as np
import pybullet as p

from slam_uav.config import LidarConfig
from slam_uav.sim.collision_groups import SENSOR_RAY_MASK
from slam_uav.types import LidarScan

MAX_RAYS_PER_BATCH = 16383
"""pybullet 3.2.7 silently returns nothing for a batch of 16384 rays or more (DESIGN.md)."""

_hit_fraction = itemgetter(2)
_OVERLAP_M = 0.02


def beam_angles(beams: int, fov_deg: float) -> tuple[float, float]:
    """``(angle_min_rad, angle_increment_rad)`` of a scan, counter-clockwise from sensor +x.

    Beams are symmetric about +x and span the field of view end to end
    (``increment = fov / (beams - 1)``; 270 deg with 1081 beams gives 0.25 deg). A full
    360 deg scan would duplicate its end beam that way, so it uses ``2 pi / beams`` starting
    at ``-pi`` instead.
    """
    fov = math.radians(fov_deg)
    if fov_deg >= 360.0:
        inc = 2.0 * math.pi / beams
        return -math.pi, inc
    inc = fov / (beams - 1)
    return -0.5 * fov, inc


class Lidar:
    """Simulated 2D LIDAR.

    Beam directions are fixed unit vectors in the sensor's x-y plane (z = 0), rotated each
    scan by the sensor's full 3D orientation, so a tilted vehicle gets tilted beams that can
    hit the floor or ceiling. Rays run from ``origin + range_min * dir`` to
    ``origin + range_max * dir`` and ignore the vehicle's own collision group (``ray_mask``,
    default :data:`SENSOR_RAY_MASK`: vehicle 0's). Ranges get Gaussian noise and are clipped to
    ``[range_min, range_max]``; beams without a return are ``inf`` (noise never creates or
    removes a return). An obstacle closer than ``range_min`` is not seen (like the real
    scanner, which flags such beams invalid).

    Args:
        client_id: pybullet physics client.
        cfg: scanner parameters.
        rng: the run's generator; exactly ``cfg.beams`` normal draws are taken per scan.
    """

    def __init__(
        self,
        client_id: int,
        cfg: LidarConfig,
        rng: np.random.Generator,
        ray_mask: int = SENSOR_RAY_MASK,
    ) -> None:
        if not 1 <= cfg.beams <= MAX_RAYS_PER_BATCH:
            raise ValueError(
                f"lidar beams must be in [1, {MAX_RAYS_PER_BATCH}] (one pybullet ray batch), "
                f"got {cfg.beams}"
            )
        if not cfg.range_max_m > cfg.range_min_m:
            raise ValueError(
                f"lidar range_max_m ({cfg.range_max_m}) must exceed range_min_m ({cfg.range_min_m})"
            )
        self._client = int(client_id)
        self._cfg = cfg
        self._rng = rng
        self.angle_min_rad, self.angle_increment_rad = beam_angles(cfg.beams, cfg.fov_deg)
        a = self.angle_min_rad + self.angle_increment_rad * np.arange(cfg.beams)
        self.angles_rad = a
        self.angles_rad.setflags(write=False)
        #: (beams, 3) unit beam directions in the sensor frame.
        self.directions_sensor = np.column_stack((np.cos(a), np.sin(a), np.zeros_like(a)))
        self.directions_sensor.setflags(write=False)
        self._rmin = float(cfg.range_min_m)
        self._rmax = float(cfg.range_max_m)
        # (near, far, hit-fraction cutoff). Bullet reports surfaces within a few mm beyond a
        # ray's end as hits at its end, so hits in the last OVERLAP_M of the first segment are
        # left to the second, which starts 2 * OVERLAP_M before the boundary.
        first = float(cfg.first_segment_m)
        if self._rmin + 4 * _OVERLAP_M < first < self._rmax:
            length = first - self._rmin
            self._segments = (
                (self._rmin, first, 1.0 - _OVERLAP_M / length),
                (first - 2 * _OVERLAP_M, self._rmax, 1.0),
            )
        else:
            self._segments = ((self._rmin, self._rmax, 1.0),)
        self._threads = int(cfg.ray_threads)
        self.ray_mask = int(ray_mask)

    @property
    def config(self) -> LidarConfig:
        return self._cfg

    def cast(
        self,
        origin_world: np.ndarray,
        rotation_world_from_sensor: np.ndarray,
        ray_mask: int | None = None,
    ) -> np.ndarray:
        """Noise-free ranges, m, for a sensor at ``origin_world`` (3,) with orientation
        ``rotation_world_from_sensor`` (3x3); ``inf`` where nothing is within range. The rays
        ignore the collision groups outside ``ray_mask`` (default: this scanner's own)."""
        mask = self.ray_mask if ray_mask is None else int(ray_mask)
        o = np.asarray(origin_world, dtype=float).reshape(3)
        rot = np.asarray(rotation_world_from_sensor, dtype=float).reshape(3, 3)
        d = self.directions_sensor @ rot.T  # (beams, 3) in the world frame
        r = np.full(self._cfg.beams, np.inf)
        todo: np.ndarray | None = None  # beams still without a return (None: all of them)
        # Cast a short segment first and re-cast only the beams that found nothing: Bullet's
        # broadphase tests every AABB along a ray, so a 30 m ray through a building costs far
        # more than one that ends at the first wall. A beam that enters a solid before a
        # segment boundary is hit in that segment, so the ranges equal one full-length cast.
        for near, far, cutoff in self._segments:
            dirs = d if todo is None else d[todo]
            res = p.rayTestBatch(
                o + near * dirs,
                o + far * dirs,
                numThreads=self._threads,
                collisionFilterMask=mask,
                physicsClientId=self._client,
            )
            n = len(dirs)
            if len(res) != n:  # pybullet returns an empty tuple when a batch is too large
                raise RuntimeError(f"rayTestBatch returned {len(res)} results for {n} rays")
            # a miss reports fraction 1.0 (and object -1); reading one field halves the work
            frac = np.fromiter(map(_hit_fraction, res), dtype=np.float64, count=n)
            hit = frac < cutoff
            idx = np.flatnonzero(hit) if todo is None else todo[hit]
            r[idx] = near + frac[hit] * (far - near)
            todo = np.flatnonzero(~hit) if todo is None else todo[~hit]
            if todo.size == 0:
                break
        return r

    def scan(
        self, t: float, origin_world: np.ndarray, rotation_world_from_sensor: np.ndarray
    ) -> LidarScan:
        """One scan at time ``t`` (s) from ``origin_world`` (3,), m, with the sensor's
        orientation ``rotation_world_from_sensor`` (3x3, columns are the sensor axes in the
        world frame). The returned ``ranges_m`` array is read-only."""
        return self.make_scan(t, self.cast(origin_world, rotation_world_from_sensor))

    def make_scan(self, t: float, ranges_m: np.ndarray) -> LidarScan:
        """The scan taken at time ``t`` (s) from noise-free ranges (:meth:`cast`, here or in
        a ray worker): range noise drawn now (``cfg.beams`` draws), clipped to the limits."""
        r = np.array(ranges_m, dtype=float)
        noise = self._rng.standard_normal(self._cfg.beams)  # always drawn: fixed draw count
        r += self._cfg.range_noise_std_m * noise  # inf stays inf
        np.maximum(r, self._rmin, out=r)
        r[(r > self._rmax) & (r < np.inf)] = self._rmax
        r.setflags(write=False)
        return LidarScan(
            t=float(t),
            ranges_m=r,
            angle_min_rad=self.angle_min_rad,
            angle_increment_rad=self.angle_increment_rad,
            range_min_m=self._rmin,
            range_max_m=self._rmax,
        )
