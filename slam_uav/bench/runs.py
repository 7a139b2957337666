"""What one run of a sweep does, per kind of :class:`~slam_uav.bench.spec.RunSpec`.

* ``nav``: the mission of ``slam-uav bench nav`` (recording off): its results and its true
  path, decimated for the trajectory figures.
* ``slam``: the scripted tour of ``slam-uav bench slam`` with one estimator variant: its
  results and the position-error series of each estimate.

:func:`execute` is the one function every executor calls (module level, so it pickles).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from slam_uav.bench.spec import RunSpec

PATH_RATE_HZ = 4.0
"""Rate of the true path kept for the trajectory figures."""


def _config(spec: RunSpec):

    return spec.config()


def run_nav(spec: RunSpec) -> dict[str, Any]:
    """Fly one mission in this process (recording off); its results and a decimated true path."""
    from slam_uav.mission import TRAJECTORY_RATE_HZ, Mission
    from slam_uav.mission.team_mission import TeamMission, spread_starts
    from slam_uav.world.world_source import resolve_world

    world = resolve_world(spec.world)
    if spec.vehicles > 1:
        starts = spread_starts(world, spec.vehicles, spec.start)
        outcome = TeamMission(world, spec.algorithm, starts, _config(spec)).run()
        logs = [e.trajectory for e in outcome.team.evaluations]
    else:
        outcome = Mission(world, spec.algorithm, spec.start, _config(spec)).run()
        logs = [outcome.trajectory_gt]
    step = max(1, round(TRAJECTORY_RATE_HZ / PATH_RATE_HZ))
    paths = [
        [[round(float(x), 3), round(float(y), 3)] for x, y in log.xyz[::step, :2]] for log in logs
    ]
    run = {"case": spec.case(), "results": outcome.results, "path_xy": paths[0]}
    return run | ({"paths_xy": paths} if spec.vehicles > 1 else {})


def run_slam(spec: RunSpec) -> dict[str, Any]:
    """Fly the tour with the spec's estimator variant in this process; results and error series."""
    from slam_uav.eval.slam_metrics import error_series
    from slam_uav.mission import Mission
    from slam_uav.world.world_source import resolve_world

    outcome = Mission(resolve_world(spec.world), "tour", 0, _config(spec)).run()  # tour: start 0
    series = {}
    if outcome.estimator is not None:
        series = error_series(outcome.estimator, outcome.trajectory_gt, outcome.tag_offset_m)
    return {"case": spec.case(), "results": outcome.results, "series": series}


RUNNERS: dict[str, Callable[[RunSpec], dict[str, Any]]] = {"nav": run_nav, "slam": run_slam}
"""The runner of each kind of run (one per :data:`~slam_uav.bench.spec.RUN_KINDS`)."""


def execute(spec: RunSpec) -> dict[str, Any]:
    """Run one spec in this process. The result carries this process's code version under
    ``"code"`` (the sweep refuses a result made by other code)."""
    from slam_uav.bench.store import code_version

    runner = RUNNERS.get(spec.kind)
    if runner is None:
        raise ValueError(f"unknown run kind {spec.kind!r}")
    return {**runner(spec), "code": code_version()}
