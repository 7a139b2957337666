"""Gymnasium and PettingZoo environments on top of the mission (:mod:`slam_uav.mission`).

Importing this package registers ``slam_uav/Explore-v0`` (:mod:`slam_uav.gym.explore_env`)
with Gymnasium, so ``gymnasium.make("slam_uav/Explore-v0", world="generated")`` finds it
(installed distributions also register it through the ``gymnasium.envs`` entry point, so
``gymnasium.make`` finds it without the import). The multi-agent
:class:`~slam_uav.gym.team_env.ExploreParallelEnv` is a PettingZoo ``ParallelEnv``.
"""

from __future__ import annotations

from typing import Any

ENV_ID = "slam_uav/Explore-v0"


def register_envs() -> None:
    """Register the environments with Gymnasium (once; the entry point calls it too)."""
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="slam_uav.gym.explore_env:ExploreEnv")


register_envs()


def __getattr__(name: str) -> Any:
    if name == "ExploreEnv":
        from slam_uav.gym.explore_env import ExploreEnv

        return ExploreEnv
    if name == "ExploreParallelEnv":
        from slam_uav.gym.team_env import ExploreParallelEnv

        return ExploreParallelEnv
    raise AttributeError(f"module 'slam_uav.gym' has no attribute {name!r}")
