"""Runner of ``slam-uav bench slam``: the (world, seed, variant) missions in worker processes.

See :mod:`slam_uav.eval.slam_bench` for the variants and the tables.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from slam_uav.eval.slam_bench import VARIANTS


@dataclass(frozen=True)
class Case:
    world: str
    seed: int
    variant: str


def run_case(case: Case, base_overrides: tuple[str, ...] = ()) -> dict[str, Any]:
    """Fly one case in this process; returns its results and error series."""
    from slam_uav.config import load_config
    from slam_uav.eval.slam_metrics import error_series
    from slam_uav.mission import Mission
    from slam_uav.world.world_source import resolve_world

    cfg = load_config(None, [*base_overrides, f"seed={case.seed}", *VARIANTS[case.variant]])
    spec = resolve_world(case.world)
    mission = Mission(spec, "tour", 0, cfg)
    outcome = mission.run()
    series = {}
    if outcome.estimator is not None:
        series = error_series(outcome.estimator, outcome.trajectory_gt, outcome.tag_offset_m)
    return {"case": case.__dict__, "results": outcome.results, "series": series}
