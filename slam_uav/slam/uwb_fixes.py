"""Single-epoch UWB fixes of the tag (the paper's localisation baseline), for evaluation.

Each epoch with ranges to at least three known anchors gives one trilaterated tag position
(world frame, m); the estimate itself never uses them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from slam_uav.slam.trilateration import trilaterate
from slam_uav.types import UwbEpoch

SEED_MAX_AGE_S = 0.5
"""A previous fix younger than this seeds the next one."""


class TrilaterationFixes:
    """The fixes so far: ``times_s`` and ``xy`` (tag position, world frame, m)."""

    def __init__(self, anchors: Mapping[int, np.ndarray]) -> None:
        self._anchors = anchors
        self.times_s: list[float] = []
        self.xy: list[np.ndarray] = []

    def add(self, epoch: UwbEpoch, tag_height_m: float) -> None:
        """Trilaterate one epoch (tag at ``tag_height_m`` above the floor) if it can be."""
        if len(epoch.ranges) < 3:
            return
        ids = [r.anchor_id for r in epoch.ranges if r.anchor_id in self._anchors]
        if len(ids) < 3:
            return
        pos = np.array([self._anchors[i] for i in ids])
        rng = np.array([r.range_m for r in epoch.ranges if r.anchor_id in self._anchors])
        # the previous fix seeds the next one (one Gauss-Newton run instead of the
        # multi-start search); a stale or missing one falls back to the search
        last = self.xy[-1] if self.times_s else None
        fresh = last is not None and epoch.t - self.times_s[-1] < SEED_MAX_AGE_S
        xy, _, _ = trilaterate(pos, rng, tag_height_m, initial_xy=last if fresh else None)
        self.times_s.append(epoch.t)
        self.xy.append(xy)
