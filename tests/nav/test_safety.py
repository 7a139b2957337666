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


def test_inside_the_clearance_the_push_outruns_a_gust():
    """A vehicle carried 0.1 m inside the clearance is sent back out at push_speed_mps, not at
    the slow zone's few cm/s; deeper in (the wall's oblique returns push too, one pass each),
    not slower; push_speed_mps=0 keeps the gentle slope."""
    cfg = SafetyConfig()
    hover = VelocityCommand(0.0, 0.0, 1.0, 0.0, "world")
    here = Pose2(0.0, 0.0, 0.0)
    out = SafetyLayer(cfg).filter(hover, here, wall_scan(cfg.clearance_m - cfg.push_depth_m), None)
    assert out.vx_mps == np.float64(-cfg.push_speed_mps)
    deeper = SafetyLayer(cfg).filter(hover, here, wall_scan(cfg.clearance_m - 0.2), None)
    assert -2 * cfg.push_speed_mps < deeper.vx_mps <= out.vx_mps
    half = SafetyLayer(cfg).filter(hover, here, wall_scan(cfg.clearance_m - 0.05), None)
    assert math.isclose(half.vx_mps, -0.5 * cfg.push_speed_mps)
    gentle = cfg.model_copy(update={"push_speed_mps": 0.0})
    slope = SafetyLayer(gentle).filter(hover, here, wall_scan(cfg.clearance_m - 0.1), None)
    assert -0.05 < slope.vx_mps < 0.0


def test_outside_the_clearance_the_push_changes_nothing():
    """Beyond the clearance the firm push leaves the slow zone's limit exactly as it was."""
    cmd = VelocityCommand(1.0, 0.3, 1.0, 0.0, "world")
    here = Pose2(0.0, 0.0, 0.2)
    firm = SafetyLayer(SafetyConfig())
    gentle = SafetyLayer(SafetyConfig(push_speed_mps=0.0))
    for d in (0.46, 0.6, 0.95, 1.4):
        assert firm.filter(cmd, here, wall_scan(d), None) == gentle.filter(
            cmd, here, wall_scan(d), None
        )
