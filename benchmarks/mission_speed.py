"""Real-time factor of one whole navigation mission, and where its wall time goes.

Runs one mission (default: map2, target-based, start 0, recording on, as ``slam-uav run``)
and prints its real-time factor (simulated s per wall s) and the commit. With ``--profile``
the mission runs under cProfile (which slows it by ~10-20 %) and the wall time is split into
the parts that matter: LIDAR ray casts (or, with the ray worker, handing them off), the rest
of the simulator step (physics, other sensors, controller), the estimator per scan (KISS-ICP,
graph, grid), UWB handling, the planner, recording, the coverage evaluator.

Usage: ``python benchmarks/mission_speed.py [--world map2] [--nav target] [--start 0]
[--profile]``. Run it on an idle machine: the figure is a wall-clock one.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import tempfile
from pathlib import Path

from slam_uav.config import Config
from slam_uav.mission import git_commit, run_mission

PARTS = {
    "LIDAR ray casts (in this process; 0 with lidar.ray_worker)": ("lidar.py", "cast"),
    "LIDAR hand-off to the ray worker (request)": ("ray_worker.py", "request"),
    "LIDAR hand-off to the ray worker (collect)": ("ray_worker.py", "collect"),
    "simulator step (all)": ("simulator.py", "step"),
    "estimator per scan": ("estimator.py", "on_scan"),
    "  of which KISS-ICP register": ("odometry.py", "register"),
    "  of which keyframes (graph, loop closure)": ("estimator.py", "_on_keyframe"),
    "estimator UWB": ("estimator.py", "on_uwb"),
    "planner step": (None, "step"),
    "recording": ("recorder.py", None),
    "coverage evaluator": ("evaluation.py", "measure"),
    "writing outputs (map, trajectories, results)": ("outputs.py", "write_outputs"),
}


def _cumulative(stats: pstats.Stats, file_part: str | None, func: str | None) -> float:
    """Cumulative seconds of the functions matching (file suffix, name); recursion-safe
    because pstats' cumulative time counts each outermost call once."""
    total = 0.0
    for (filename, _, name), (_, _, _, ct, _) in stats.stats.items():  # type: ignore[attr-defined]
        if file_part is not None and not filename.endswith(file_part):
            continue
        if func is not None and name != func:
            continue
        if file_part is None and "/nav/" not in filename:
            continue
        if file_part == "recorder.py" and not name.startswith("log"):
            continue
        total += ct
    return total


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="map2")
    ap.add_argument("--nav", default="target")
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()
    cfg = Config()
    with tempfile.TemporaryDirectory() as tmp:
        rrd = Path(tmp) / "run.rrd"
        prof = cProfile.Profile() if args.profile else None
        if prof is not None:
            prof.enable()
        outcome = run_mission(args.world, args.nav, args.start, cfg, Path(tmp), rrd)
        if prof is not None:
            prof.disable()
        res = outcome.results
        print(
            f"commit {git_commit()}  {args.world} {args.nav} start {args.start}: "
            f"{res['reason']}, sim {res['sim_time_s']:.1f} s, wall {res['wall_time_s']:.1f} s, "
            f"RTF {res['real_time_factor']:.2f}{' (profiled)' if prof else ''}, "
            f"recording {rrd.stat().st_size / 1e6:.1f} MB"
        )
    if prof is not None:
        stats = pstats.Stats(prof)
        wall = float(res["wall_time_s"])
        for label, (file_part, func) in PARTS.items():
            secs = _cumulative(stats, file_part, func)
            print(f"  {label:<44s} {secs:7.1f} s  {100 * secs / wall:5.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
