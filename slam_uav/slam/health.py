"""The estimator's health: ``ok``, ``degraded`` or ``lost``, from what the estimator itself
knows (no truth): how stale each sensor's last message is, how many beams of the latest scan
returned, how consistent the UWB ranges are with the estimate, how uncertain the position is.

* ``lost``: no IMU for ``imu_lost_s`` (nothing to fly on), no scan for ``lidar_lost_s`` (no
  odometry and no keyframes, so the UWB ranges cannot enter the graph either: the position is
  the motion filter's dead reckoning), a position standard deviation above
  ``lost_position_std_m``, or, after a long LIDAR blackout, scans that are back but not
  re-localised yet (``relocalising``) or not within the timeout (``relocalise_failed``;
  :mod:`slam_uav.slam.relocalise`): the pose is still the blackout's.
* ``degraded``: no scan for ``lidar_stale_s``, no sonar for ``sonar_stale_s``, fewer than
  ``min_return_fraction`` of the beams returning, the median normalised innovation squared
  (NIS, :func:`nis_of`) of the last ``nis_window`` accepted ranges above ``max_nis`` (the
  ranges disagree with the estimate beyond their noise), once aligned no UWB epoch with
  ranges for ``uwb_stale_s``, or a position standard deviation above
  ``degraded_position_std_m``.
* Recovery to a better state needs it to hold for ``recover_s`` (hysteresis); a worse state
  is taken at once.

:class:`HealthMonitor` keeps the time spent in each state and the transitions (with the
reasons) for ``results.json``'s ``health`` block. The mission's failsafes read :attr:`state`
(and :attr:`~HealthMonitor.wanted_reasons`: what the latest inputs call for, before the
hysteresis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from slam_uav.config import HealthConfig

STATES = ("ok", "degraded", "lost")
RELOCALISE_REASONS = {"pending": "relocalising", "failed": "relocalise_failed"}
"""The lost reason of each re-localisation status (:attr:`HealthInputs.relocalising`)."""
_RANK = {s: i for i, s in enumerate(STATES)}


@dataclass(frozen=True)
class HealthInputs:
    """What the estimator reports at sim time ``t`` (s): the times of the last messages it
    took (None: never), the latest scan's returning fraction, the recent UWB NIS (None:
    too few ranges), the position standard deviation (m, nan: not known) and whether the
    map is aligned with the anchors; ``relocalising``: after a long LIDAR blackout the scans
    are back but not located yet (``"pending"``) or were not within the timeout
    (``"failed"``; :mod:`slam_uav.slam.relocalise`), None otherwise."""

    t: float
    last_imu_t: float | None
    last_scan_t: float | None
    last_altitude_t: float | None
    last_range_t: float | None
    return_fraction: float
    uwb_nis: float | None
    position_std_m: float
    aligned: bool
    relocalising: str | None = None


def _age(t: float, last: float | None) -> float:
    return math.inf if last is None else t - last


def assess(cfg: HealthConfig, x: HealthInputs) -> tuple[str, list[str]]:
    """The state ``x`` calls for and why (the reasons of the worst state)."""
    lidar_age, uwb_age = _age(x.t, x.last_scan_t), _age(x.t, x.last_range_t)
    lost = []
    if _age(x.t, x.last_imu_t) > cfg.imu_lost_s:
        lost.append("imu_stale")
    if lidar_age > cfg.lidar_lost_s:  # no odometry, no keyframes: ranges cannot enter
        lost.append("lidar_stale" if uwb_age <= cfg.uwb_stale_s else "lidar_and_uwb_stale")
    if math.isfinite(x.position_std_m) and x.position_std_m > cfg.lost_position_std_m:
        lost.append("position_uncertain")
    if x.relocalising is not None:  # no scan is registered: the pose is the blackout's
        lost.append(RELOCALISE_REASONS[x.relocalising])
    if lost:
        return "lost", lost
    degraded = []
    if lidar_age > cfg.lidar_stale_s:
        degraded.append("lidar_stale")
    if _age(x.t, x.last_altitude_t) > cfg.sonar_stale_s:
        degraded.append("sonar_stale")
    if x.last_scan_t is not None and x.return_fraction < cfg.min_return_fraction:
        degraded.append("few_returns")
    if x.uwb_nis is not None and x.uwb_nis > cfg.max_nis:
        degraded.append("uwb_inconsistent")
    if x.aligned and uwb_age > cfg.uwb_stale_s:
        degraded.append("uwb_stale")
    if math.isfinite(x.position_std_m) and x.position_std_m > cfg.degraded_position_std_m:
        degraded.append("position_uncertain")
    return ("degraded", degraded) if degraded else ("ok", [])


class HealthMonitor:
    """The state machine over :func:`assess`; :meth:`update` at the navigation rate."""

    def __init__(self, cfg: HealthConfig) -> None:
        self.cfg = cfg
        self.state = "ok"
        self.reasons: list[str] = []
        self.transitions: list[dict[str, Any]] = []
        self.time_in_s = dict.fromkeys(STATES, 0.0)
        self._last_t: float | None = None
        self._better_since: float | None = None
        #: the state the latest inputs called for and its reasons (None before an update;
        #: the hysteresis may keep a worse :attr:`state` for ``recover_s``, whose
        #: :attr:`reasons` are then the old ones)
        self.wanted: str | None = None
        self.wanted_reasons: list[str] = []

    def update(self, x: HealthInputs) -> str:
        """The state after the inputs at ``x.t``."""
        if self._last_t is not None:
            self.time_in_s[self.state] += max(0.0, x.t - self._last_t)
        self._last_t = x.t
        wanted, why = assess(self.cfg, x)
        self.wanted, self.wanted_reasons = wanted, why
        if _RANK[wanted] > _RANK[self.state]:
            self._move(x.t, wanted, why)
        elif _RANK[wanted] < _RANK[self.state]:
            if self._better_since is None:
                self._better_since = x.t
            if x.t - self._better_since >= self.cfg.recover_s:
                self._move(x.t, wanted, why)
        else:
            self._better_since = None
            self.reasons = why
        return self.state

    def _move(self, t: float, state: str, why: list[str]) -> None:
        self.transitions.append(
            {"t": round(t, 3), "from": self.state, "to": state, "reasons": list(why)}
        )
        self.state, self.reasons, self._better_since = state, why, None

    def summary(self) -> dict[str, Any]:
        """``results.json``'s ``health`` block: seconds in each state and the transitions."""
        return {
            "time_s": {k: round(v, 3) for k, v in self.time_in_s.items()},
            "transitions": self.transitions,
            "final": self.state,
        }


def nis_of(innovations_m: np.ndarray, sigma_m: float) -> float:
    """The median normalised innovation squared of range innovations (m) with noise
    ``sigma_m``: the median, not the mean, because the accepted ranges still hold a few
    non-line-of-sight ones (one-sided gate), which a mean turns into a false alarm (measured:
    window means of 37 on a healthy small-world run, medians of 1.2-2.2; on map2, whose
    people and cubes bias many accepted ranges, medians up to 104, hence ``max_nis`` 150)."""
    z = np.asarray(innovations_m, dtype=float) / sigma_m
    return float(np.median(z * z))
