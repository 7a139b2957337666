"""The settings of the exploration environments (:mod:`slam_uav.gym.explore_env`).

Every field has a default; ``gymnasium.make("slam_uav/Explore-v0", **fields)`` overrides any
of them. The mission itself (airframe, sensors, estimator, safety layer, the built-in
planners' geometry) is configured as for ``slam-uav run``: ``config`` is a TOML/YAML file and
``overrides`` a list of ``key=value`` strings (``--set``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from slam_uav.config import validation_message
from slam_uav.errors import UserError


class RewardConfig(BaseModel):
    """``reward = area_weight * newly known free area (m²) - time_penalty * dt (s)
    - collision_penalty * (a new collision this step)``.

    The free area is counted on the *estimated* grid (cells with ``p <= free_threshold``), so
    the reward is what the vehicle itself could compute; coverage of the true floor is in
    ``info`` only."""

    model_config = ConfigDict(extra="forbid")

    area_weight: float = Field(1.0, ge=0.0, description="per m² of newly known free space")
    time_penalty: float = Field(0.1, ge=0.0, description="per simulated second")
    collision_penalty: float = Field(100.0, ge=0.0, description="once, at the collision")


class ExploreEnvConfig(BaseModel):
    """One UAV (or a team) exploring a world on its live SLAM estimate."""

    model_config = ConfigDict(extra="forbid")

    world: str = Field(
        "small",
        description="a shipped world name, a world file (spec YAML, HouseExpo JSON, "
        "map_server YAML) or 'generated' (a fresh generated floor plan per reset seed)",
    )
    start: int | None = Field(
        None, ge=0, le=9, description="start pose index; None: drawn per reset from the seed"
    )
    action_type: Literal["velocity", "goal"] = "velocity"
    frame_skip: int = Field(
        1, ge=1, le=400, description="navigation periods (1/20 s each) per env step"
    )
    crop_cells: int = Field(64, ge=8, le=512, description="side of the map crop, cells")
    crop_resolution_m: float = Field(0.2, ge=0.05, le=2.0, description="crop cell side, m")
    include_scan: bool = Field(False, description="add the LIDAR ranges to the observation")
    num_goals: int = Field(8, ge=1, le=64, description="K: goal candidates (action_type goal)")
    max_speed_mps: float = Field(0.8, gt=0.0, le=3.0, description="velocity action scale")
    max_yaw_rate_rps: float = Field(1.0, gt=0.0, le=5.0, description="yaw rate action scale")
    max_time_s: float = Field(300.0, gt=0.0, le=36000.0, description="truncation, sim s")
    coverage_complete: float = Field(0.95, gt=0.0, le=1.0, description="terminate at this")
    generated_area_m2: float = Field(60.0, ge=20.0, le=2000.0, description="world 'generated'")
    generated_obstacles: int = Field(2, ge=0, le=50)
    reward: RewardConfig = Field(default_factory=RewardConfig)
    config: Path | None = Field(None, description="a TOML/YAML mission config file")
    overrides: list[str] = Field(default_factory=list, description="key=value (--set)")
    faults: list[str] = Field(
        default_factory=list, description="KIND@T[:ARGS] (--fault), injected in every episode"
    )


def env_config(**kwargs) -> ExploreEnvConfig:
    """The environment's settings from keyword arguments; one-line :class:`UserError` on a
    bad value."""
    try:
        return ExploreEnvConfig.model_validate(kwargs)
    except ValidationError as exc:
        raise UserError(validation_message(exc, "env")) from None
