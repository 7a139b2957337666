"""slam_uav: a PyBullet quadrotor, GTSAM SLAM and the exploration planners of Oral et al. (2020).

The scenario API (README: "Scenario scripts") is importable from here: :func:`run_mission`,
:func:`load_world`, :func:`build_world`, :func:`generate_world` and :class:`MissionRun`
(:mod:`slam_uav.api`). They load on first use, so ``import slam_uav`` stays light (no physics
engine, no SLAM stack).
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

__all__ = ["MissionRun", "build_world", "generate_world", "load_world", "run_mission"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        # imported by name at first use: keeps `import slam_uav` (and the pure world package,
        # which imports this one) free of pybullet, and out of the import graph's layers
        return getattr(importlib.import_module("slam_uav.api"), name)
    raise AttributeError(f"module 'slam_uav' has no attribute {name!r}")
