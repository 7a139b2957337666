"""Real-time factor of a team mission against the simulator alone, and where the time goes.

For each team size N: the simulator alone (N airframes hovering with every sensor firing,
no estimation, no planning: what the machine can simulate), then the mission of N vehicles
(map2, target-based, from start 0 and the starts farthest from it, recording off) for
``--seconds`` of sim time, and the ratio mission RTF / simulator-alone RTF (issue 16's machine-
independent figure; goal >= 0.7). With ``--profile`` the mission's wall time is split into
its parts (cProfile, which slows it by ~10-20 %).

Usage: ``python benchmarks/team_speed.py [--vehicles 1,3] [--seconds 60] [--profile]``. Run it
on an idle machine: the figures are wall-clock ones.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time

import numpy as np

from slam_uav.config import load_config
from slam_uav.mission import Mission, git_commit
from slam_uav.mission.team_mission import TeamMission, spread_starts
from slam_uav.sim.simulator import Simulator
from slam_uav.world.world_source import resolve_world

PARTS = {
    "simulator step (physics, sensors, ray hand-off)": ("simulator.py", "step_all"),
    "estimators per scan": ("estimator.py", "on_scan"),
    "  of which KISS-ICP register": ("odometry.py", "register"),
    "estimators UWB": ("estimator.py", "on_uwb"),
    "planners": ("target.py", "step"),
    "team: shared maps (integration, rebuilds)": ("map_sharing.py", None),
    "team: link (publish, receive)": ("link.py", None),
    "radio (ray-tested link budget)": ("radio.py", None),
    "team evaluation (merged map, coverage)": ("team_evaluation.py", "observe"),
}


def simulator_alone(world: str, starts: list[int], seconds: float) -> float:
    """RTF of N hovering airframes with all sensors (no estimator, no planner)."""
    cfg = load_config(None, [])
    with Simulator(resolve_world(world), cfg, starts, 0) as sim:
        prm = sim.quad.params
        hover = np.sqrt(prm.mass_kg * cfg.physics.gravity_mps2 / 4 / prm.thrust_coeff)
        for i in range(sim.vehicle_count):
            sim.command_rotor_speeds(np.full(4, hover), vehicle=i)
        n = int(seconds * cfg.physics.rate_hz)
        t0 = time.perf_counter()
        for _ in range(n):
            sim.step_all()
        return seconds / (time.perf_counter() - t0)


def mission(world: str, starts: list[int], seconds: float, profile: bool):
    cfg = load_config(None, [f"mission.max_time_s={seconds}"])
    spec = resolve_world(world)
    if len(starts) == 1:
        m = Mission(spec, "target", starts[0], cfg)
    else:
        m = TeamMission(spec, "target", starts, cfg)
    prof = cProfile.Profile() if profile else None
    if prof is not None:
        prof.enable()
    outcome = m.run()
    if prof is not None:
        prof.disable()
    return outcome.results, prof


def _cumulative(stats: pstats.Stats, file_part: str, func: str | None) -> float:
    total = 0.0
    for (filename, _, name), (_, _, _, ct, _) in stats.stats.items():  # type: ignore[attr-defined]
        if filename.endswith(file_part) and (func is None or name == func):
            if func is None and name.startswith("_"):
                continue  # a module's public entry points only (their callees are inside)
            total += ct
    return total


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="map2")
    ap.add_argument("--vehicles", default="1,3")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()
    spec = resolve_world(args.world)
    print(f"commit {git_commit()}  {args.world}, target, {args.seconds:.0f} s of sim time")
    for n in [int(v) for v in args.vehicles.split(",")]:
        starts = spread_starts(spec, n, 0)
        sim_rtf = simulator_alone(args.world, starts, min(args.seconds, 20.0))
        res, prof = mission(args.world, starts, args.seconds, args.profile)
        rtf = res["real_time_factor"]
        print(
            f"N={n} starts {starts}: simulator alone RTF {sim_rtf:.2f}, mission RTF {rtf:.2f}"
            f"{' (profiled)' if prof else ''}, ratio {rtf / sim_rtf:.2f}, ended "
            f"{res['reason']} at {res['sim_time_s']:.0f} s"
        )
        if prof is not None:
            stats = pstats.Stats(prof)
            wall = float(res["wall_time_s"])
            for label, (file_part, func) in PARTS.items():
                secs = _cumulative(stats, file_part, func)
                print(f"  {label:<48s} {secs:7.1f} s  {100 * secs / wall:5.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
