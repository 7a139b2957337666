"""Opening-based exploration (the paper's exploration algorithm, Eqs. 1-5).

At a *station* (the vehicle has stopped) the latest scan is searched for openings: a pair of
consecutive beams whose ranges differ by a ratio of at least ``ratio_threshold`` (a beam
without a return counts as the scanner's maximum range). Of all openings the one with the
largest ratio is taken (our reading of Eq. 1, ``r_corner = max r_i / r_{i+1}``, whose printed
form is garbled); ``r_corner`` is the nearer of its two ranges, i.e. the corner's distance,
and ``theta`` that beam's bearing. Eqs. 2-3 give the corner in the map frame,

    x_c = x + r_corner cos(psi + theta),   y_c = y + r_corner sin(psi + theta),

and the target lies at the same distance but 10 degrees further round, on the open side of
the corner (``target_offset_deg``). Openings nearer than ``min_corner_distance_m`` are
ignored (they are the vehicle's own surroundings, not somewhere to go).

Flying to the target, the heading points at it and the forward speed is Eq. 4,
``v = K0 + Kp * cbrt(l)`` with ``l`` the remaining distance; the obstacle-avoidance velocity of
Eq. 5, ``v_i = -K / r_i`` along every beam ``i`` with a return nearer than
``avoid_radius_m``, is added (the sum is taken as an integral over bearing, i.e. each beam
weighted by its angular step over pi, so K does not depend on the beam count: a flat wall at
distance d pushes with about K / (2 d)). The target is reached within
``station_tolerance_m``: the vehicle stops there (a new station) and looks again. A target
not reached within ``stall_timeout_s`` is given up the same way.

The algorithm keeps no memory of where it has been: it can revisit places and circle, which
is its documented weakness in the paper, and is kept. A station that shows no opening, also
after turning round once to look into the scanner's 90-degree blind zone, is often a doorway
(the jambs are nearer than ``min_corner_distance_m``) or a closed room seen from inside (its
corners are concave: no range jumps). The paper does not say what happens there; we fly
toward the scan's most open bearing (the longest return, ``escape_distance_m`` at most, half
of that range) and look again. The run ends itself (``done``, ``"no_openings"``) after
``max_empty_stations`` such stations in a row; otherwise the mission's coverage or time limit
ends it.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import ExploreConfig
from slam_uav.nav.base import (
    NavInput,
    NavVisuals,
    ScanView,
    heading_command,
    transform_xy,
    wrap_angle,
)
from slam_uav.types import VelocityCommand

SETTLE_S = 1.0
"""Hover this long at a station before looking for openings (the vehicle has to stop)."""
MAX_RANGE_M = 30.0
"""What a beam without a return counts as (the scanner's maximum range)."""


def find_opening(
    scan: ScanView, ratio_threshold: float, min_distance_m: float, offset_rad: float
) -> tuple[float, float, float] | None:
    """The opening of Eq. 1 in a scan: ``(r_corner, theta_corner, theta_target)`` (m, rad,
    body frame) or None. See the module docstring."""
    r = np.where(np.isfinite(scan.ranges_m), scan.ranges_m, MAX_RANGE_M)
    if len(r) < 2:
        return None
    a, b = r[:-1], r[1:]
    near = np.minimum(a, b)
    ratio = np.maximum(a, b) / np.maximum(near, 1e-3)
    ok = (ratio >= ratio_threshold) & (near >= min_distance_m)
    if not ok.any():
        return None
    i = int(np.argmax(np.where(ok, ratio, 0.0)))
    corner = i if a[i] < b[i] else i + 1  # the nearer beam is the corner
    far_side = 1.0 if corner == i else -1.0  # the open side lies toward the farther beam
    bearings = scan.bearings_rad
    theta = float(bearings[corner])
    step = float(bearings[i + 1] - bearings[i])
    direction = far_side * (1.0 if step >= 0 else -1.0)
    return float(near[i]), theta, theta + direction * offset_rad


def avoidance_velocity(scan: ScanView, gain: float, radius_m: float) -> np.ndarray:
    """Eq. 5 summed over beams (body frame, m/s): ``-K / r_i`` along each near beam, each beam
    weighted by its angular step / pi."""
    r = scan.ranges_m
    near = np.isfinite(r) & (r < radius_m) & (r > 1e-3)
    if not near.any():
        return np.zeros(2)
    step = abs(float(np.median(np.diff(scan.bearings_rad)))) if len(r) > 1 else math.pi
    b = scan.bearings_rad[near]
    w = gain * (step / math.pi) / r[near]
    return -np.array([np.sum(w * np.cos(b)), np.sum(w * np.sin(b))])


class ExplorePlanner:
    """Opening-based exploration (the paper's Eqs. 1-5), memoryless."""

    name = "explore"
    config_type = ExploreConfig

    def __init__(self, cfg: ExploreConfig, altitude_m: float) -> None:
        self.cfg = cfg
        self.altitude_m = altitude_m
        self.stops = 0
        self.done = False
        self.done_reason: str | None = None
        self.target: np.ndarray | None = None
        self.corner: np.ndarray | None = None
        self.given_up = 0
        self._station_since: float | None = None
        self._target_t = 0.0
        self._looked_back = False
        self._turn_to: float | None = None
        self.empty_stations = 0  # stations in a row without an opening
        self.escapes = 0

    def step(self, inp: NavInput) -> VelocityCommand:
        cfg = self.cfg
        here = np.array([inp.pose.x, inp.pose.y])
        if self.done or inp.scan is None:
            return self._hover()
        if self.target is not None:
            dist = float(np.hypot(*(self.target - here)))
            if dist < cfg.station_tolerance_m:
                self.stops += 1
                self.target, self._station_since = None, inp.t
            elif inp.t - self._target_t > cfg.stall_timeout_s:
                self.given_up += 1
                self.target, self._station_since = None, inp.t
            else:
                return self._fly(inp, here, dist)
        if self._turn_to is not None:  # turning round at a station
            if abs(wrap_angle(self._turn_to - inp.pose.yaw)) < math.radians(5.0):
                self._turn_to, self._station_since = None, inp.t
            else:
                rate = heading_command(inp.pose, self._turn_to, cfg.yaw_gain, cfg.max_yaw_rate_rps)
                return VelocityCommand(0.0, 0.0, self.altitude_m, rate, "world")
        if self._station_since is None:
            self._station_since = inp.t
        if inp.t - self._station_since < SETTLE_S:
            return self._hover()
        opening = find_opening(
            inp.scan,
            cfg.ratio_threshold,
            cfg.min_corner_distance_m,
            math.radians(cfg.target_offset_deg),
        )
        if opening is None:
            if not self._looked_back:  # the scanner's blind zone may hide one: look behind
                self._looked_back = True
                self._turn_to = inp.pose.yaw + math.pi
                return self._hover()
            self._looked_back = False
            self.empty_stations += 1
            if self.empty_stations >= cfg.max_empty_stations:
                self.done, self.done_reason = True, "no_openings"
                return self._hover()
            return self._escape(inp, here)
        self._looked_back = False
        self.empty_stations = 0
        r_corner, theta_c, theta_t = opening
        psi = inp.pose.yaw
        self.corner = here + r_corner * np.array([math.cos(psi + theta_c), math.sin(psi + theta_c)])
        self.target = here + r_corner * np.array([math.cos(psi + theta_t), math.sin(psi + theta_t)])
        self._target_t = inp.t
        self._station_since = None
        return self._hover()

    def _escape(self, inp: NavInput, here: np.ndarray) -> VelocityCommand:
        """No opening here: a target toward the scan's longest return (a beam without one
        counts as the maximum range), half that range and at most ``escape_distance_m``."""
        scan = inp.scan
        assert scan is not None
        r = np.where(np.isfinite(scan.ranges_m), scan.ranges_m, MAX_RANGE_M)
        k = int(np.argmax(r))
        reach = min(0.5 * float(r[k]), self.cfg.escape_distance_m)
        bearing = inp.pose.yaw + float(scan.bearings_rad[k])
        self.escapes += 1
        self.corner = None
        self.target = here + reach * np.array([math.cos(bearing), math.sin(bearing)])
        self._target_t = inp.t
        self._station_since = None
        return self._hover()

    def _fly(self, inp: NavInput, here: np.ndarray, dist: float) -> VelocityCommand:
        cfg = self.cfg
        assert self.target is not None and inp.scan is not None
        d = self.target - here
        heading = math.atan2(d[1], d[0])
        v_forward = cfg.k0_mps + cfg.kp * dist ** (1.0 / 3.0)  # Eq. 4: l = dist
        c, s = math.cos(inp.pose.yaw), math.sin(inp.pose.yaw)
        avoid_body = avoidance_velocity(inp.scan, cfg.avoid_gain, cfg.avoid_radius_m)  # Eq. 5
        avoid = np.array(
            [c * avoid_body[0] - s * avoid_body[1], s * avoid_body[0] + c * avoid_body[1]]
        )
        v = v_forward * d / max(dist, 1e-6) + avoid
        speed = float(np.hypot(*v))
        if speed > cfg.max_speed_mps:
            v *= cfg.max_speed_mps / speed
        rate = heading_command(inp.pose, heading, cfg.yaw_gain, cfg.max_yaw_rate_rps)
        return VelocityCommand(float(v[0]), float(v[1]), self.altitude_m, rate, "world")

    def _hover(self) -> VelocityCommand:
        return VelocityCommand(0.0, 0.0, self.altitude_m, 0.0, "world")

    def reframe(self, old_in_new: np.ndarray) -> None:
        t = np.asarray(old_in_new, dtype=float)
        if self._turn_to is not None:
            self._turn_to += float(t[2])
        if self.target is not None:
            self.target = transform_xy(t, self.target)[0]
        if self.corner is not None:
            self.corner = transform_xy(t, self.corner)[0]

    def visuals(self) -> NavVisuals:
        pts = np.zeros((0, 2)) if self.corner is None else self.corner[None, :]
        return NavVisuals(pts, np.zeros((0, 2)), self.target)

    def stats(self) -> dict[str, int]:
        return {"given_up": self.given_up, "escapes": self.escapes}
