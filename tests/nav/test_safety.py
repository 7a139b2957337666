"""The safety layer stops a command into a wall, deflects a glancing one, passes a free one."""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import SafetyConfig
from slam_uav.nav.base import ScanView
from slam_uav.nav.safety import SafetyLayer
from slam_uav.types import LidarScan, Pose2, VelocityCommand


def wall_scan(distance_m: float) -> ScanView:
    """A 270-degree scan facing a wall ``distance_m`` ahead (x = distance), nothing else."""
    n = 1081
    a = np.linspace(-0.75 * math.pi, 0.75 * math.pi, n)
    with np.errstate(divide="ignore"):
        r = np.where(np.cos(a) > 1e-3, distance_m / np.cos(a), np.inf)
    r[r > 30.0] = np.inf
    scan = LidarScan(0.0, r, float(a[0]), float(a[1] - a[0]), 0.1, 30.0)
    return ScanView.from_scan(scan, np.zeros(2))


def test_command_into_a_wall_is_stopped():
    layer = SafetyLayer(SafetyConfig())
    cmd = VelocityCommand(1.0, 0.0, 1.0, 0.0, "world")
    out = layer.filter(cmd, Pose2(0.0, 0.0, 0.0), wall_scan(0.45), None)
    assert out.vx_mps <= 1e-6
    far = layer.filter(cmd, Pose2(0.0, 0.0, 0.0), wall_scan(5.0), None)
    assert far == cmd
    mid = layer.filter(cmd, Pose2(0.0, 0.0, 0.0), wall_scan(0.95), None)
    assert 0.0 < mid.vx_mps < 1.0


def test_glancing_command_is_deflected_along_the_wall():
    layer = SafetyLayer(SafetyConfig())
    cmd = VelocityCommand(0.7, 0.7, 1.0, 0.0, "world")
    out = layer.filter(cmd, Pose2(0.0, 0.0, 0.0), wall_scan(0.5), None)
    assert out.vx_mps < 0.1
    assert out.vy_mps > 0.3 and out.vy_mps > 3 * out.vx_mps  # the part along the wall survives


def test_wall_behind_in_the_map_frame_rotation():
    """The same wall, vehicle turned by 90 deg: the layer works in the map frame."""
    layer = SafetyLayer(SafetyConfig())
    cmd = VelocityCommand(0.0, 1.0, 1.0, 0.0, "world")  # map +y is the body's +x
    out = layer.filter(cmd, Pose2(0.0, 0.0, math.pi / 2), wall_scan(0.45), None)
    assert out.vy_mps <= 1e-6


def test_too_close_pushes_away():
    layer = SafetyLayer(SafetyConfig())
    out = layer.filter(
        VelocityCommand(0.0, 0.0, 1.0, 0.0, "world"), Pose2(0.0, 0.0, 0.0), wall_scan(0.3), None
    )
    assert out.vx_mps < 0.0
