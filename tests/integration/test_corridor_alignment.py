"""The first world alignment where most ranges are NLOS: map2's corridor (start 0).

Wall following from start 0 flies ~10 m straight down the corridor before it meets a wall;
83-88 % of the ranges buffered there go through walls. The alignment once came out 9.4 deg
off (ATE 3.9 m after 70 s) because a symmetric robust fit followed the long readings and the
LIDAR NLOS test then threw away the corridor's own anchors (seen at grazing angles). Ground
truth is read here only to judge the estimate."""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import load_config
from slam_uav.mission import Mission
from slam_uav.world.world_spec import load_world_spec


def test_corridor_start_aligns_heading_and_position():
    cfg = load_config(None, ["mission.max_time_s=24"])
    outcome = Mission(load_world_spec("map2"), "wall", 0, cfg).run()
    est = outcome.estimator
    assert est is not None and est.initialised
    # the odometry frame starts at the first scan's pose; the truth's start heading is the
    # spec's, so the alignment's yaw must match it
    start_yaw = math.radians(load_world_spec("map2").starts[0].yaw_deg)
    turn = est.world_from_odometry[2] - start_yaw
    yaw_error = math.degrees(abs(math.remainder(turn, 2 * math.pi)))
    assert yaw_error < 2.0, f"initial heading {yaw_error:.1f} deg off"
    assert outcome.results["ate_rmse_m"] < 0.15
    truth_end = outcome.trajectory_gt.xyz[-1, :2]
    assert float(np.hypot(*(est.current_pose()[:2] - truth_end))) < 0.2
