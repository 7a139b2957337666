"""A mission built from parts: vehicles, a schedule, the evaluation, a termination rule,
hooks and a results builder. :class:`Mission` flies one run; :func:`run_mission` also
validates the inputs and writes the outputs. See :mod:`slam_uav.mission.mission`."""

from slam_uav.mission.mission import (
    NAV_RATE_HZ,
    NAVS,
    PLANNERS,
    TRAJECTORY_RATE_HZ,
    Mission,
    MissionOutcome,
    tour_waypoints,
)
from slam_uav.mission.outputs import prepare_output_dir, run_mission, write_outputs
from slam_uav.mission.results import git_commit

__all__ = [
    "NAVS",
    "NAV_RATE_HZ",
    "PLANNERS",
    "TRAJECTORY_RATE_HZ",
    "Mission",
    "MissionOutcome",
    "git_commit",
    "prepare_output_dir",
    "run_mission",
    "tour_waypoints",
    "write_outputs",
]
