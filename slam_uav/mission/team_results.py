"""``results.json`` of a team run: the team's figures and one block per vehicle (``uav``).

Top level, as for one vehicle where the meaning carries over: ``completed`` (the merged
written map's coverage reaches ``coverage_complete``), ``coverage`` (of the merged map),
``distance_m`` (all vehicles' true paths added up), ``collisions`` (every kind, all vehicles:
walls, obstacles, floor after take-off, other airframes), ``stops``, the exploration metrics of
the team's coverage series (``t90_s``, ``t95_s``, ...; replans are per vehicle), and
``ate_rmse_m`` the largest per-vehicle ATE. Team only: ``vehicles``, ``starts``,
``min_separation_m``, ``overlap_rate``, ``map_precision`` / ``map_recall`` of the merged map,
and ``comms`` (what the radio carried: bytes and messages sent, delivered, dropped and why,
and the scans resent for catch-up); ``faults`` as for one vehicle, when faults were configured.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from slam_uav import __version__
from slam_uav.eval.exploration import exploration_metrics
from slam_uav.eval.map_quality import map_precision_recall
from slam_uav.eval.slam_metrics import slam_block
from slam_uav.eval.trajectory import path_length_m
from slam_uav.mission.evaluation import VehicleEvaluation
from slam_uav.mission.results import (
    RunIdentity,
    collision_events,
    fault_results,
    flight_results,
    git_commit,
    health_results,
    nav_stats,
)
from slam_uav.mission.team_evaluation import TeamEvaluation
from slam_uav.mission.vehicle import Vehicle
from slam_uav.sim.radio import RadioChannel
from slam_uav.team.link import TeamLink


@dataclass
class TeamParts:
    """What a finished team run is built from."""

    vehicles: Sequence[Vehicle]
    evaluations: Sequence[VehicleEvaluation]
    team: TeamEvaluation
    radio: RadioChannel
    links: Sequence[TeamLink]


def _round(x: float | None, digits: int = 4) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), digits)


def build_team_results(
    run: RunIdentity,
    starts: Sequence[int],
    parts: TeamParts,
    reason: str,
    sim_time_s: float,
    wall_time_s: float,
) -> dict[str, Any]:
    """Finishes every estimator (end-of-run alignment, settled map), merges the maps at the
    final poses, and measures."""
    team = parts.team
    uav = [
        _vehicle_block(run, i, s, v, e)
        for i, (s, v, e) in enumerate(zip(starts, parts.vehicles, parts.evaluations, strict=True))
    ]
    written, precision, recall = _merged_map_quality(team, parts.vehicles, sim_time_s)
    distance = round(sum(b["distance_m"] for b in uav), 4)
    ates = [b["ate_rmse_m"] for b in uav if b["ate_rmse_m"] is not None]
    own_grids = [v.estimator.grid for v in parts.vehicles if _aligned(v)]
    comms = {
        **parts.radio.stats.as_dict(),
        "messages_in_flight_at_end": parts.radio.in_flight(),
        "scans_resent": sum(link.resent for link in parts.links),
        "scan_duplicates": sum(link.shared.duplicates for link in parts.links),
    }
    return {
        "world": run.world,
        "nav": run.nav,
        "start": run.start,
        "starts": list(starts),
        "vehicles": len(starts),
        "seed": run.seed,
        "completed": written is not None and written >= run.coverage_complete,
        "reason": reason,
        "sim_time_s": round(sim_time_s, 6),
        "distance_m": distance,
        "coverage": _round(written),
        "collisions": sum(b["collisions"] for b in uav),
        "stops": sum(b["stops"] for b in uav),
        **exploration_metrics(team.series, written, distance, round(sim_time_s, 6)),
        "ate_rmse_m": max(ates) if ates else None,
        "min_separation_m": _round(team.min_separation_m),
        "min_separation_t": team.min_separation_t,
        "overlap_rate": team.overlap_rate(own_grids),
        "map_precision": _round(precision),
        "map_recall": _round(recall),
        "comms": comms,
        "wall_time_s": round(wall_time_s, 3),
        "real_time_factor": round(sim_time_s / wall_time_s, 3) if wall_time_s > 0 else None,
        "time_limit_s": run.time_limit_s,
        "coverage_series": team.series,
        "uav": uav,
        **fault_results(parts.vehicles[0].sim),
        "version": __version__,
        "commit": git_commit(),
    }


def _merged_map_quality(
    team: TeamEvaluation, vehicles: Sequence[Vehicle], sim_time_s: float
) -> tuple[float | None, float | None, float | None]:
    """The merged map at the final poses: its coverage (the series' last sample), precision
    and recall; None each when no vehicle was aligned."""
    team.merge(vehicles)
    if not len(team.merged):
        return None, None, None
    team.merged.rebuild()
    grid = team.merged.grid
    written = team.measure(sim_time_s)
    precision, recall = map_precision_recall(
        grid.values(),
        grid.origin_xy_m,
        grid.resolution_m,
        team.raster,
        team.start_xy,
        reachable=team.reachable,
    )
    return written, precision, recall


def _aligned(vehicle: Vehicle) -> bool:
    return vehicle.estimator is not None and vehicle.estimator.initialised


def _vehicle_block(
    run: RunIdentity, index: int, start: int, vehicle: Vehicle, evaluation: VehicleEvaluation
) -> dict[str, Any]:
    """One vehicle's figures (its own map: its own scans only)."""
    est = vehicle.estimator
    assert est is not None  # a team flies planners, which need the estimator
    est.finish()
    slam, own_coverage = slam_block(
        est,
        evaluation.trajectory,
        vehicle.sim.quad.uwb_tag_offset_m,
        evaluation.coverage.raster,
        evaluation.coverage.start_xy,
    )
    label = f"planner '{run.nav}' of vehicle {index}"
    return {
        "index": index,
        "start": start,
        "end_reason": vehicle.end_reason,
        "distance_m": round(path_length_m(evaluation.trajectory.xyz), 4),
        "collisions": evaluation.collisions.count,
        "collision_events": collision_events(evaluation),
        "stops": vehicle.planner.stops,
        "ate_rmse_m": slam["ate_fused_m"],
        "own_map_coverage": own_coverage,
        "map_frame": est.map_frame,
        **flight_results(vehicle),
        "health": health_results(vehicle),
        "nav_stats": None
        if vehicle.safety is None
        else nav_stats(vehicle.planner, vehicle.safety, label),
        "slam": slam,
    }
