"""The mission's parts on their own: schedule, termination rule, the tour as a planner."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.grid import OccupancyGrid
from slam_uav.mission.schedule import Schedule
from slam_uav.mission.termination import Termination
from slam_uav.nav.base import NavInput
from slam_uav.nav.tour import TourPlanner
from slam_uav.types import Pose2, PositionCommand


def test_schedule_fires_on_integer_periods_and_never_when_off():
    s = Schedule(240.0, {"nav": 20.0, "control": 50.0, "grid": 0.0, "lidar": None})
    assert [k for k in range(30) if s.due("nav", k)] == [0, 12, 24]
    assert s.rate_hz("control") == pytest.approx(48.0)  # every 5th step of 240 Hz
    assert not any(s.due("grid", k) or s.due("lidar", k) for k in range(500))
    with pytest.raises(ValueError):
        s.rate_hz("grid")
    with pytest.raises(KeyError):
        s.due("nope", 0)


class _Eval:
    def __init__(self, complete: bool) -> None:
        self.map_complete = complete


class _Vehicle:
    def __init__(self, reason: str | None) -> None:
        self.end_reason = reason


def test_termination_gives_each_stage_its_reason():
    end = Termination(time_limit_s=10.0)
    assert end.after_evaluation([_Eval(False)]) is None
    assert end.after_evaluation([_Eval(False), _Eval(True)]) == "coverage"
    assert end.after_navigation([_Vehicle(None)]) is None
    assert end.after_navigation([_Vehicle(None), _Vehicle("explored")]) == "explored"
    assert end.after_step(9.999) is None
    assert end.after_step(10.0) == "timeout"


def _at(t: float, x: float, y: float) -> NavInput:
    return NavInput(t, Pose2(x, y, 0.0), np.zeros((3, 3)), 1.0, None, OccupancyGrid())


def test_the_tour_is_a_planner_that_ends_at_its_last_waypoint():
    tour = TourPlanner(np.array([[0.0, 0.0], [2.0, 0.0]]), 1.0, speed_mps=1.0, tolerance_m=0.2)
    cmd = tour.step(_at(0.0, 0.0, 0.0))
    assert isinstance(cmd, PositionCommand) and not tour.done
    t, x = 0.0, 0.0
    while not tour.done and t < 10.0:  # a vehicle that keeps up with the carrot
        t += 0.05
        cmd = tour.step(_at(t, x, 0.0))
        x = cmd.x_m
    assert tour.done and tour.done_reason == "tour_complete"
    assert tour.stops == 2 and tour.stats() == {"waypoints_reached": 2}
    assert 1.9 <= t <= 2.6  # 2 m at 1 m/s
