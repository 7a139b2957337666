"""The checks every laser-log reader shares (slam_uav/io/laser_log.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.errors import UserError
from slam_uav.io.laser_log import odometry_track, scan_problem, sorted_scans
from slam_uav.types import LidarScan


def _scan(t=1.0, ranges=(1.0, np.inf, 2.0), a0=-1.0, inc=0.5, lo=0.0, hi=10.0) -> LidarScan:
    return LidarScan(t, np.asarray(ranges, dtype=float), a0, inc, lo, hi)


def test_odometry_is_sorted_stably_and_repeated_stamps_dropped():
    t = np.array([3.0, 1.0, 2.0, 1.0, 3.0])
    xy_yaw = np.arange(15.0).reshape(5, 3)
    ot, pose = odometry_track(t, xy_yaw, "log")
    np.testing.assert_array_equal(ot, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(pose[:, 0], [3.0, 6.0, 0.0])  # the first of each stamp
    ot, pose = odometry_track(np.zeros(0), np.zeros((0, 3)), "log")
    assert ot.shape == (0,) and pose.shape == (0, 3)


@pytest.mark.parametrize(
    ("t", "pose", "needle"),
    [(math.nan, (0, 0, 0), "non-finite stamp"), (2e10, (0, 0, 0), "beyond"),
     (1.0, (1e5, 0, 0), "farther than"), (1.0, (0, math.inf, 0), "non-finite coordinate"),
     (1.0, (0, 0, math.nan), "yaw")],
)  # fmt: skip
def test_bad_odometry_is_one_line(t, pose, needle):
    with pytest.raises(UserError, match=needle):
        odometry_track(np.array([0.0, t]), np.array([(0.0, 0.0, 0.0), pose]), "log")


def test_scan_problems():
    assert scan_problem(_scan()) is None
    assert scan_problem(_scan(inc=-0.5)) is None  # a clockwise scan
    assert scan_problem(_scan(ranges=np.ones(361), a0=-math.pi, inc=math.pi / 180)) is None
    assert "turn" in scan_problem(_scan(ranges=np.ones(362), inc=math.pi / 180))
    assert "increment" in scan_problem(_scan(inc=0.0))
    assert "angle_min" in scan_problem(_scan(a0=7.0))
    assert "range bounds" in scan_problem(_scan(hi=math.inf))
    assert "range bounds" in scan_problem(_scan(lo=5.0, hi=5.0))
    assert "negative or farther" in scan_problem(_scan(ranges=(1.0, -1.0)))
    assert "stamp" in scan_problem(_scan(t=math.inf))


def test_scans_are_sorted_stably():
    scans = [_scan(t=2.0), _scan(t=1.0), _scan(t=2.0, a0=-0.5)]
    out = sorted_scans(scans)
    assert [s.t for s in out] == [1.0, 2.0, 2.0] and out[1] is scans[0] and out[2] is scans[2]
