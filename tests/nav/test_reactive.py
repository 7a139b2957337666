"""Scan geometry of the reactive planners: the wall fit, the wall ahead, openings (Eq. 1-3),
obstacle avoidance (Eq. 5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.nav.base import ScanView, wrap_angle
from slam_uav.nav.explore import avoidance_velocity, find_opening
from slam_uav.nav.wall_follow import front_distance, side_wall
from slam_uav.types import LidarScan

ANGLES = np.linspace(-0.75 * math.pi, 0.75 * math.pi, 1081)


def scan_of(ranges: np.ndarray) -> ScanView:
    scan = LidarScan(0.0, ranges, float(ANGLES[0]), float(ANGLES[1] - ANGLES[0]), 0.1, 30.0)
    return ScanView.from_scan(scan, np.zeros(2))


def wall_ranges(normal_angle: float, distance: float) -> np.ndarray:
    """Ranges to an infinite wall whose normal (from the sensor) points at ``normal_angle``."""
    c = np.cos(ANGLES - normal_angle)
    with np.errstate(divide="ignore"):
        r = np.where(c > 1e-3, distance / c, np.inf)
    r[r > 30.0] = np.inf
    return r


@pytest.mark.parametrize("tilt_deg", [-15.0, 0.0, 10.0])
def test_side_wall_angle_and_distance(tilt_deg):
    tilt = math.radians(tilt_deg)
    view = scan_of(wall_ranges(-math.pi / 2 + tilt, 1.3))  # a wall on the right
    angle, distance = side_wall(view, -1.0, 4.0)
    assert distance == pytest.approx(1.3, abs=0.02)
    assert angle == pytest.approx(tilt, abs=0.02)
    assert side_wall(view, +1.0, 4.0) is None  # nothing on the left


def test_front_distance_sees_only_the_swept_width():
    view = scan_of(wall_ranges(0.0, 2.0))
    assert front_distance(view) == pytest.approx(2.0, abs=0.01)
    side = scan_of(wall_ranges(math.pi / 2, 1.0))  # a wall to the left is not ahead
    assert math.isinf(front_distance(side))


def test_opening_at_a_corner():
    """A wall on the left that ends at 30 deg: the corner is where the range jumps."""
    r = np.full(ANGLES.shape, np.inf)
    left = np.radians(30.0) < ANGLES
    r[left] = 3.0 / np.sin(ANGLES[left])  # wall y = 3
    opening = find_opening(scan_of(r), 1.5, 1.0, math.radians(10.0))
    assert opening is not None
    r_corner, theta_c, theta_t = opening
    assert theta_c == pytest.approx(math.radians(30), abs=math.radians(0.5))
    assert r_corner == pytest.approx(3.0 / math.sin(math.radians(30)), rel=0.02)
    assert theta_t == pytest.approx(theta_c - math.radians(10.0), abs=1e-9)  # the open side


def test_no_opening_in_a_closed_round_room():
    assert find_opening(scan_of(np.full(ANGLES.shape, 4.0)), 1.5, 1.0, 0.17) is None


def test_avoidance_pushes_away_from_a_near_wall():
    v = avoidance_velocity(scan_of(wall_ranges(0.0, 0.5)), 0.4, 1.5)
    assert v[0] < -0.2 and abs(v[1]) < 0.05
    sym = avoidance_velocity(
        scan_of(np.minimum(wall_ranges(math.pi / 2, 1.0), wall_ranges(-math.pi / 2, 1.0))),
        0.4,
        1.5,
    )
    assert np.hypot(*sym) < 0.02  # a corridor's two walls cancel


def test_explore_escapes_a_station_without_openings_then_gives_up():
    """A closed room (no range jumps) longest toward +45 deg: after looking behind, the
    planner flies half that range (capped) that way; ``max_empty_stations`` such stations in
    a row end the run."""
    from slam_uav.config import ExploreConfig
    from slam_uav.grid import OccupancyGrid
    from slam_uav.nav.base import NavInput
    from slam_uav.nav.explore import ExplorePlanner
    from slam_uav.types import Pose2

    r = 3.0 + 1.0 * np.cos(ANGLES - math.radians(45.0))  # smooth: no opening anywhere
    view = scan_of(r)
    assert find_opening(view, 1.5, 1.0, 0.17) is None
    cfg = ExploreConfig(max_empty_stations=2)
    planner = ExplorePlanner(cfg, 1.0)
    grid = OccupancyGrid()

    def at(t: float, x: float, y: float, yaw: float) -> None:
        planner.step(NavInput(t, Pose2(x, y, yaw), np.eye(3), 1.0, view, grid))

    t = 0.0
    for _ in range(30):  # settle at the station, then the look behind starts
        at(t, 0.0, 0.0, 0.0)
        t += 0.1
    at(t, 0.0, 0.0, math.pi)  # turned round
    for _ in range(30):
        t += 0.1
        at(t, 0.0, 0.0, math.pi)
    assert planner.target is not None and planner.escapes == 1 and not planner.done
    heading = math.atan2(planner.target[1], planner.target[0])
    assert heading == pytest.approx(math.pi + math.radians(45.0) - 2 * math.pi, abs=0.02)
    assert float(np.hypot(*planner.target)) == pytest.approx(min(0.5 * 4.0, 3.0), abs=0.01)
    # reach it: the next empty station (after its own look behind) ends the run
    x, y = planner.target
    for yaw in (math.pi, 0.0):
        for _ in range(30):
            t += 0.1
            at(t, x, y, yaw)
    assert planner.done and planner.done_reason == "no_openings"


def test_wall_follower_held_in_place_turns_away_from_the_wall():
    """Following a wall on the right but not moving (the safety layer holds the vehicle):
    after the stall window it turns 90 degrees left, as for a wall ahead."""
    from slam_uav.config import WallConfig
    from slam_uav.grid import OccupancyGrid
    from slam_uav.nav.base import NavInput
    from slam_uav.nav.wall_follow import STALL_WINDOW_S, WallFollower
    from slam_uav.types import Pose2

    view = scan_of(wall_ranges(-math.pi / 2, 1.0))
    follower = WallFollower(WallConfig(), 1.0)
    follower.mode = "follow"
    grid = OccupancyGrid()
    t = 0.0
    while t < STALL_WINDOW_S - 0.5:
        cmd = follower.step(NavInput(t, Pose2(0.0, 0.0, 0.0), np.eye(3), 1.0, view, grid))
        t += 0.1
    assert follower.mode == "follow" and cmd.vx_mps > 0.0  # still trying to go forward
    for _ in range(10):
        follower.step(NavInput(t, Pose2(0.0, 0.0, 0.0), np.eye(3), 1.0, view, grid))
        t += 0.1
    assert follower.mode == "turn" and follower.unstuck == 1
    assert follower._yaw_goal == pytest.approx(math.pi / 2)


def _fly_circuit(follower, turns: float, radius: float = 2.0, laps: int = 3) -> list[str]:
    """Feed the follower poses on a circle (centre (0, radius) or (0, -radius)), its heading
    along the path, with a wall 1 m to its right in every scan: ``turns`` +1 goes round
    counter-clockwise (the inside of a room), -1 clockwise (round an island)."""
    from slam_uav.grid import OccupancyGrid
    from slam_uav.nav.base import NavInput
    from slam_uav.types import Pose2

    view = scan_of(wall_ranges(-math.pi / 2, 1.0))
    grid = OccupancyGrid()
    modes = []
    n = 400
    for k in range(laps * n + 1):
        a = turns * 2 * math.pi * k / n
        x, y = radius * math.sin(abs(a)), turns * radius * (1 - math.cos(a))
        pose = Pose2(x, y, a)
        follower.step(NavInput(0.1 * k, pose, np.eye(3), 1.0, view, grid))
        modes.append(follower.mode)
        if follower.done or follower.escapes:
            break
    return modes


@pytest.mark.parametrize("escapes", [3, 0])
def test_wall_follower_leaves_an_island_but_ends_round_a_room(escapes):
    """Keeping the wall on the right, a clockwise circuit went round an island (the wall side
    inside the loop): it turns 90 degrees left and seeks a new wall; a counter-clockwise one
    went round the inside of the building: the run ends. island_escapes = 0: the pure rule."""
    from slam_uav.config import WallConfig
    from slam_uav.nav.wall_follow import WallFollower

    cfg = WallConfig(island_escapes=escapes)
    room = WallFollower(cfg, 1.0)
    room.mode = "follow"
    _fly_circuit(room, +1.0)
    assert room.done and room.done_reason == "circuit_closed" and room.escapes == 0

    island = WallFollower(cfg, 1.0)
    island.mode = "follow"
    modes = _fly_circuit(island, -1.0)
    if escapes:
        assert not island.done and island.escapes == 1
        assert modes[-1] == "turn" and island._after_turn == "seek"
        assert wrap_angle(island._yaw_goal - island._last_yaw) == pytest.approx(math.pi / 2)
    else:
        assert island.done and island.done_reason == "circuit_closed"
