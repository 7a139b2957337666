"""``results.json`` of a mission, built from its parts once the loop has ended."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from slam_uav import __version__
from slam_uav.errors import UserError
from slam_uav.eval.exploration import exploration_metrics
from slam_uav.eval.slam_metrics import slam_block
from slam_uav.eval.trajectory import TrajectoryLog, max_displacement_m, path_length_m
from slam_uav.mission.evaluation import VehicleEvaluation
from slam_uav.mission.vehicle import Vehicle
from slam_uav.nav import registry
from slam_uav.nav.base import Planner
from slam_uav.nav.safety import SafetyLayer
from slam_uav.provenance import git_commit  # re-exported: mission.git_commit
from slam_uav.sim.simulator import Simulator


@dataclass(frozen=True)
class RunIdentity:
    """What was run: the world, the navigation, the start, the seed and the sim-time limit."""

    world: str
    nav: str
    start: int
    seed: int
    time_limit_s: float
    coverage_complete: float
    start_xy: tuple[float, float]
    #: the scripted tour: completed at its last waypoint (no coverage verdict, no nav_stats)
    scripted: bool


def build_results(
    run: RunIdentity,
    vehicle: Vehicle,
    evaluation: VehicleEvaluation,
    reason: str,
    sim_time_s: float,
    wall_time_s: float,
) -> dict[str, Any]:
    """``results.json`` of a finished single-vehicle run. Calls the estimator's
    :meth:`~slam_uav.slam.estimator.Estimator.finish` (the end-of-run alignment and the settled
    map) before anything is measured."""
    est, planner = vehicle.estimator, vehicle.planner
    slam, coverage, completed = map_results(run, vehicle, evaluation, reason, sim_time_s)
    distance_m = round(path_length_m(evaluation.trajectory.xyz), 4)
    label = f"planner '{run.nav}'"
    return {
        "world": run.world,
        "nav": run.nav,
        "start": run.start,
        "seed": run.seed,
        "completed": completed,
        "reason": reason,
        "sim_time_s": round(sim_time_s, 6),
        "distance_m": distance_m,
        "coverage": coverage,
        "collisions": evaluation.collisions.count,
        "stops": planner.stops,
        **exploration_results(planner, evaluation, coverage, distance_m, sim_time_s, label),
        "ate_rmse_m": None if slam is None else slam["ate_fused_m"],
        "wall_time_s": round(wall_time_s, 3),
        "real_time_factor": round(sim_time_s / wall_time_s, 3) if wall_time_s > 0 else None,
        "slam": slam,
        "localisation": vehicle.localisation.name,
        "time_limit_s": run.time_limit_s,
        "coverage_series": evaluation.coverage.series,
        "stop_events": evaluation.stop_events,
        "nav_stats": None if vehicle.safety is None else nav_stats(planner, vehicle.safety, label),
        "map_frame": None if est is None else est.map_frame,
        "health": health_results(vehicle),
        **flight_results(vehicle),
        "collision_events": collision_events(evaluation),
        **fault_results(vehicle.sim, evaluation.trajectory, relocalisations(vehicle)),
        "version": __version__,
        "commit": git_commit(),
    }


def map_results(
    run: RunIdentity,
    vehicle: Vehicle,
    evaluation: VehicleEvaluation,
    reason: str,
    sim_time_s: float,
) -> tuple[dict[str, Any] | None, float | None, bool]:
    """The ``slam`` block, the written map's coverage and the ``completed`` verdict (after the
    estimator finished; the written map's coverage may add a last sample to the series);
    an ``interrupted`` run is never completed."""
    est = vehicle.estimator
    slam, coverage = None, None
    completed = run.scripted and reason == "tour_complete"
    if est is not None:
        est.finish()
        slam, coverage = slam_block(
            est,
            evaluation.trajectory,
            vehicle.sim.quad.uwb_tag_offset_m,
            evaluation.coverage.raster,
            run.start_xy,
        )
        written = evaluation.written_map_coverage(sim_time_s, vehicle)
        if not run.scripted and written is not None:
            completed = written >= run.coverage_complete
    # a run the user stopped is not a completed mission, whatever its map covers (issue 18)
    return slam, coverage, completed and reason != "interrupted"


def exploration_results(
    planner: Planner,
    evaluation: VehicleEvaluation,
    coverage: float | None,
    distance_m: float,
    sim_time_s: float,
    label: str = "planner",
) -> dict[str, Any]:
    """``t90_s``, ``t95_s``, ``coverage_per_m``, ``coverage_per_s``, ``replans``,
    ``replan_ms_median``, ``replan_ms_p95`` (:mod:`slam_uav.eval.exploration`): from the
    coverage series (complete once :func:`map_results` ran), the written map's coverage and the
    planner's :meth:`Planner.stats` (None where it reports no replans)."""
    return exploration_metrics(
        evaluation.coverage.series,
        coverage,
        distance_m,
        round(sim_time_s, 6),
        registry.check_stats(planner.stats(), label),
    )


def collision_events(evaluation: VehicleEvaluation) -> list[dict[str, Any]]:
    """The vehicle's collisions as results.json lists them: time and what it touched."""
    return [{"t": round(te, 4), "link": name} for te, name in evaluation.collisions.events]


def fault_results(
    sim: Simulator,
    truth: TrajectoryLog | None = None,
    relocalised: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """``faults``: the configured faults (kind, ``t`` and ``t_end`` in sim s, the kind's
    arguments, ``fired``, ``applied``; :mod:`slam_uav.sim.faults`); no key in a clean run.
    With the vehicle's true trajectory ``truth`` (evaluation only) each also says how far the
    vehicle went from where it was when the fault began, while it lasted:
    ``max_displacement_m`` (None for a fault without an end). A LIDAR blackout after which
    the estimator re-localised (its ``relocalised`` records, :meth:`Estimator.relocalisations`)
    also says ``relocalised`` (True / False / None: still trying) and ``relocalise_s``."""
    if sim.faults is None:
        return {}
    records = sim.faults.records()
    for rec in records:
        if truth is not None:
            moved = max_displacement_m(truth, rec["t"], rec["t_end"])
            rec["max_displacement_m"] = None if moved is None else round(moved, 4)
        if rec["kind"] == "lidar_blackout" and rec.get("t_end") is not None:
            # the first scan after it (taken before its delivery: the scanner's latency)
            after = [r for r in relocalised or [] if abs(r["t"] - rec["t_end"]) < 1.0]
            if after:
                rec["relocalised"] = after[0]["relocalised"]
                rec["relocalise_s"] = after[0]["relocalise_s"]
    return {"faults": records}


def relocalisations(vehicle: Vehicle) -> list[dict[str, Any]]:
    """The estimator's re-localisation records (none without an estimator)."""
    return [] if vehicle.estimator is None else vehicle.estimator.relocalisations()


def flight_results(vehicle: Vehicle) -> dict[str, Any]:
    """Take-off time and what the rotors were asked for."""
    rotors = vehicle.rotors
    takeoff = vehicle.takeoff_time_s
    return {
        "takeoff_time_s": None if takeoff is None else round(takeoff, 4),
        "max_rotor_speed_rads": round(rotors.max_speed_rads, 3),
        "rotor_saturation_fraction": round(rotors.saturation_fraction, 6),
    }


def nav_stats(planner: Planner, safety: SafetyLayer, label: str = "planner") -> dict[str, Any]:
    """Safety-layer counters and the planner's own (:meth:`Planner.stats`) for results.json."""
    stats: dict[str, Any] = {
        "safety_interventions": safety.interventions,
        "min_obstacle_distance_m": (
            round(safety.min_obstacle_m, 4) if math.isfinite(safety.min_obstacle_m) else None
        ),
    }
    own = registry.check_stats(planner.stats(), label)
    taken = sorted(stats.keys() & own.keys())
    if taken:
        raise UserError(f"{label}: stats() names the safety layer's {', '.join(taken)}")
    stats.update(own)
    return stats


def health_results(vehicle: Vehicle) -> dict[str, Any] | None:
    """The ``health`` block: seconds in ok / degraded / lost, the transitions with their
    reasons, the final state, holds and whether the vehicle landed (and why), and, after a
    long LIDAR blackout, ``relocalisations`` (:meth:`Estimator.relocalisations`; no key
    without one). None: no monitor."""
    if vehicle.failsafe is None:
        return None
    out = vehicle.failsafe.summary()
    records = relocalisations(vehicle)
    if records:
        out["relocalisations"] = records
    return out
