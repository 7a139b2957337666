"""The estimate's current pose uncertainty: the graph's latest keyframe marginal.

Marginals are not free, so the covariance is refreshed every ``COVARIANCE_EVERY`` keyframes
and when :meth:`Estimator.estimate` asks for a newer one. Until the graph has one, the world
alignment's sigmas stand in. Frames: world; metres, radians.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.slam.alignment import horizontal_sigma
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.range_association import PoseSigmas

COVARIANCE_EVERY = 5
"""Keyframes between marginal covariance refreshes (for the range gate and the planner)."""


class PoseUncertainty:
    """The newest marginal covariance (3, 3) of ``(x, y, yaw)`` and the keyframe it is of."""

    def __init__(self) -> None:
        self.index = -1
        self.covariance = np.full((3, 3), np.nan)

    def refresh(self, index: int, graph: PoseGraph) -> None:
        """Take keyframe ``index``'s marginal from the graph."""
        self.index, self.covariance = index, graph.covariance(index)

    def on_keyframe(self, index: int, graph: PoseGraph) -> None:
        """The periodic refresh after keyframe ``index``'s update."""
        if index % COVARIANCE_EVERY == 0:
            self.refresh(index, graph)

    def of(self, index: int, graph: PoseGraph) -> np.ndarray:
        """Keyframe ``index``'s marginal (refreshed from the graph if the cache is older)."""
        if self.index != index:
            self.refresh(index, graph)
        return self.covariance

    def sigmas(self, fallback_yaw_rad: float, fallback_position_m: float) -> PoseSigmas:
        """Yaw and horizontal position sigmas of the last marginal, or the fallbacks (the
        initial alignment's; a nan yaw counts as 0) until there is one."""
        cov = self.covariance
        if not np.all(np.isfinite(cov)):
            yaw = fallback_yaw_rad if math.isfinite(fallback_yaw_rad) else 0.0
            return PoseSigmas(yaw, fallback_position_m)
        return PoseSigmas(float(np.sqrt(max(cov[2, 2], 0.0))), horizontal_sigma(cov))
