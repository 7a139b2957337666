"""The wiring of runs: a mission built from parts (vehicles, a schedule, the evaluation, a
termination rule, hooks and a results builder; :mod:`slam_uav.mission.mission`; the ROS 2 bag
hook, :mod:`slam_uav.mission.bag_hook`) and the replay drivers of recorded datasets
(:mod:`slam_uav.mission.replay`, :mod:`slam_uav.mission.bag_replay`).

:class:`Mission` flies one run; :func:`run_mission` also validates the inputs and writes the
outputs. The names below load lazily, so the replays need no physics engine.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "NAVS": "mission",
    "NAV_RATE_HZ": "mission",
    "PLANNERS": "mission",
    "TRAJECTORY_RATE_HZ": "mission",
    "Mission": "mission",
    "MissionOutcome": "mission",
    "tour_waypoints": "mission",
    "prepare_output_dir": "outputs",
    "run_mission": "outputs",
    "write_outputs": "outputs",
    "git_commit": "results",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'slam_uav.mission' has no attribute {name!r}")
    return getattr(importlib.import_module(f"slam_uav.mission.{module}"), name)
