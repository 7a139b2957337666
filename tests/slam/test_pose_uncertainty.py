"""The pose sigmas the range checks use: the alignment's until the graph has a marginal."""

from __future__ import annotations

import math

import numpy as np

from slam_uav.slam.pose_uncertainty import PoseUncertainty


def test_fallback_until_a_marginal_then_the_marginal():
    u = PoseUncertainty()
    s = u.sigmas(math.nan, 0.3)  # no alignment heading yet: counts as 0
    assert (s.yaw_rad, s.position_m) == (0.0, 0.3)
    assert u.sigmas(0.01, 0.3).yaw_rad == 0.01

    class Graph:
        def covariance(self, index):
            return np.diag([0.04, 0.01, 1e-4])

    u.on_keyframe(3, Graph())  # not a refresh keyframe
    assert u.index == -1
    u.on_keyframe(5, Graph())
    s = u.sigmas(0.01, 0.3)
    assert math.isclose(s.yaw_rad, 0.01) and math.isclose(s.position_m, 0.2)
    assert u.of(5, Graph()) is u.covariance
