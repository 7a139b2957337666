"""The world of each episode: a fixed one, or a fresh generated floor plan per reset."""

from __future__ import annotations

import numpy as np

from slam_uav.gym.config import ExploreEnvConfig
from slam_uav.world.floorplan import generate_floor_plan
from slam_uav.world.world_source import own_urdf, resolve_world
from slam_uav.world.world_spec import WorldSpec

GENERATED = "generated"


class EpisodeWorlds:
    """``next(rng)`` gives the world of the next episode (its choices drawn from ``rng``)."""

    def __init__(self, cfg: ExploreEnvConfig) -> None:
        self.cfg = cfg
        # a fixed world is resolved (and checked) once, at construction
        self._fixed = None if cfg.world == GENERATED else resolve_world(cfg.world)

    def next(self, rng: np.random.Generator) -> WorldSpec:
        if self._fixed is not None:
            return self._fixed
        seed = int(rng.integers(2**31 - 1))
        spec = generate_floor_plan(
            seed, self.cfg.generated_area_m2, self.cfg.generated_obstacles, name=f"gen_s{seed}"
        )
        own_urdf(spec)
        return spec

    def start_of(self, spec: WorldSpec, rng: np.random.Generator) -> int:
        """The configured start, or one of the world's starts drawn from ``rng``."""
        if self.cfg.start is not None:
            spec.check_start(self.cfg.start)
            return self.cfg.start
        return int(rng.integers(len(spec.starts)))
