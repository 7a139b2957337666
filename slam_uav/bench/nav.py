"""Runner of ``slam-uav bench nav``: (world, algorithm, start, seed) missions in parallel.

See :mod:`slam_uav.eval.nav_bench` for the tables.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

PATH_RATE_HZ = 4.0
"""Rate of the true path kept for the trajectory figures."""


@dataclass(frozen=True)
class NavCase:
    world: str
    nav: str
    start: int
    seed: int


def run_nav_case(case: NavCase, base_overrides: tuple[str, ...] = ()) -> dict[str, Any]:
    """Fly one case in this process (recording off); its results and a decimated true path."""
    from slam_uav.config import load_config
    from slam_uav.mission import TRAJECTORY_RATE_HZ, Mission
    from slam_uav.world.world_source import resolve_world

    cfg = load_config(None, [*base_overrides, f"seed={case.seed}"])
    outcome = Mission(resolve_world(case.world), case.nav, case.start, cfg).run()
    step = max(1, round(TRAJECTORY_RATE_HZ / PATH_RATE_HZ))
    xy = outcome.trajectory_gt.xyz[::step, :2]
    return {
        "case": case.__dict__,
        "results": outcome.results,
        "path_xy": [[round(float(x), 3), round(float(y), 3)] for x, y in xy],
    }
