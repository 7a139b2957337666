"""Estimator cost over a long mission: is the per-update and per-scan cost bounded?

Generates a large office (``--area`` m², square: 60 m x 60 m by default, floor-plan seed
``--plan-seed``), flies it for ``--duration`` sim seconds with the live estimator on
``benchmarks.patrol:PatrolPlanner`` (``target`` until explored, then a patrol of the
exploration's destinations on the estimated map) and prints, for every tenth of the mission
(by sim time): the iSAM2 update wall time median / p95 / max (ms), the per-scan estimator cost
median / p95 (ms), the keyframes (all, and those still in the graph), the graph's factors and
the process's resident memory (MB, at the tenth's end) and, after the run, the position error
(RMSE, m, against the truth) of the final keyframe trajectory and of the online track (each
keyframe as the planner had it) over the keyframes of that tenth; then the final ATE, the
share of UWB ranges rejected, the growth of the resident memory after the first 10 minutes,
and the commit. ``--json FILE`` also writes the table. Ground truth is used for the errors
only.

Usage (from the repository root)::

    python benchmarks/long_mission.py [--duration 3600] [--area 3600] [--plan-seed 0]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import psutil

from slam_uav.config import load_config
from slam_uav.eval.trajectory_metrics import position_errors
from slam_uav.mission import Mission, git_commit
from slam_uav.world.floorplan import generate_floor_plan
from slam_uav.world.world_source import resolve_world, write_spec

NAV = "benchmarks.patrol:PatrolPlanner"
SETTLE_S = 600.0
"""RSS growth is judged after this much sim time (the goal: <= 10 % after 10 minutes)."""


@dataclass
class Sample:
    """What the hook saw at sim time ``t`` s."""

    t: float
    updates: int  # iSAM2 updates so far
    scans: int  # scans processed so far
    keyframes: int
    graph_keyframes: int
    factors: int
    rss_mb: float


@dataclass
class CostHook:
    """A mission hook: samples the estimator's counters every ``period_s`` of sim time; every
    300 s it prints progress and (with ``partial``) writes the tenths of ``duration_s``
    completed so far to that file, so a run cut short still reports."""

    period_s: float
    duration_s: float
    partial: Path | None = None
    samples: list[Sample] = field(default_factory=list)
    _next_t: float = 0.0

    def start(self, spec, sim) -> None:
        self._proc = psutil.Process()

    def after_step(self, out, vehicle, evaluation) -> None:
        if out.t < self._next_t or vehicle.estimator is None:
            return
        self._next_t = out.t + self.period_s
        sample = _sample(out.t, vehicle.estimator, self._proc)
        self.samples.append(sample)
        if len(self.samples) % max(1, round(300.0 / self.period_s)) == 0:  # progress, stderr
            self._write_partial(vehicle.estimator)
            print(
                f"t {sample.t:.0f} s: {sample.keyframes} keyframes ({sample.graph_keyframes} in "
                f"iSAM2), {sample.factors} factors, RSS {sample.rss_mb:.0f} MB",
                file=sys.stderr,
                flush=True,
            )

    def finish(self, results) -> None:
        pass

    def _write_partial(self, est) -> None:
        if self.partial is None:
            return
        stats = est.stats()
        upd, scan = np.array(stats.isam_update_ms), np.array(stats.scan_ms)
        rows = tenths(self.samples, upd, scan, self.duration_s)
        done = [r for r in rows if r["t_end_s"] >= r["tenth"] * self.duration_s / 10 - 1e-6]
        self.partial.write_text(json.dumps({"t_s": self.samples[-1].t, "rows": done}, indent=1))


def _sample(t: float, est, proc) -> Sample:
    size = est.graph_size()
    return Sample(
        t=t,
        updates=est.isam_update_count,
        scans=est.scan_count,
        keyframes=size.keyframes,
        graph_keyframes=size.graph_keyframes,
        factors=size.factors,
        rss_mb=proc.memory_info().rss / 2**20,
    )


def office_world(area_m2: float, plan_seed: int, folder: Path):
    """The square generated office of ``area_m2`` m², written to ``folder`` and resolved."""
    spec = generate_floor_plan(plan_seed, area_m2, int(area_m2 / 100), aspect=1.0)
    path = folder / f"office_{int(area_m2)}_s{plan_seed}.yaml"
    write_spec(spec, path)
    return resolve_world(path)


def _pct(a: np.ndarray, q: float) -> float:
    return float(np.percentile(a, q)) if len(a) else float("nan")


def tenths(samples: list[Sample], upd: np.ndarray, scan: np.ndarray, duration: float) -> list:
    """One row per tenth of ``duration``: the updates and scans between its boundaries."""
    rows = []
    prev = Sample(0.0, 0, 0, 0, 0, 0, 0.0)
    for k in range(1, 11):
        end = next((s for s in samples if s.t >= k * duration / 10 - 1e-9), samples[-1])
        u, s = upd[prev.updates : end.updates], scan[prev.scans : end.scans]
        rows.append(
            {
                "tenth": k,
                "t_end_s": round(end.t, 1),
                "isam_median_ms": round(float(np.median(u)), 2) if len(u) else None,
                "isam_p95_ms": round(_pct(u, 95), 2),
                "isam_max_ms": round(float(u.max()), 1) if len(u) else None,
                "scan_median_ms": round(float(np.median(s)), 2) if len(s) else None,
                "scan_p95_ms": round(_pct(s, 95), 2),
                "keyframes": end.keyframes,
                "graph_keyframes": end.graph_keyframes,
                "factors": end.factors,
                "rss_mb": round(end.rss_mb, 1),
            }
        )
        prev = end
    return rows


def tenth_rmse(t_est: np.ndarray, xy_est: np.ndarray, truth, duration: float) -> list:
    """RMSE (m) of the estimate's planar position against ``truth`` (a TrajectoryLog) over the
    samples of each tenth of ``duration`` (sim s); None for a tenth without a sample."""
    if len(t_est) == 0:
        return [None] * 10
    err, used = position_errors(t_est, xy_est, truth.t, truth.xyz[:, :2])
    tenth = np.minimum((t_est[used] / (duration / 10)).astype(int), 9)
    return [
        round(float(np.sqrt(np.mean(err[tenth == k] ** 2))), 3) if np.any(tenth == k) else None
        for k in range(10)
    ]


def add_errors(rows: list[dict], outcome, duration: float) -> None:
    """The final trajectory's and the online track's error per tenth, into ``rows``."""
    est, truth = outcome.estimator, outcome.trajectory_gt
    fused, online = [None] * 10, [None] * 10
    if est.initialised:
        kf, track = est.trajectory(), est.online_track()
        fused = tenth_rmse(kf.times_s, kf.poses[:, :2], truth, duration)
        online = tenth_rmse(track.times_s, track.poses[:, :2], truth, duration)
    for row, f, o in zip(rows, fused, online, strict=True):
        row["fused_rmse_m"], row["online_rmse_m"] = f, o


def print_table(rows: list[dict]) -> None:
    cols = list(rows[0])
    print(" | ".join(cols))
    for r in rows:
        print(" | ".join("-" if r[c] is None else str(r[c]) for c in cols))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3600.0, help="sim s")
    ap.add_argument("--area", type=float, default=3600.0, help="m² (square)")
    ap.add_argument("--plan-seed", type=int, default=0)
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sample-s", type=float, default=5.0, help="sim s between samples")
    ap.add_argument("--set", action="append", default=[], help="extra config key=value")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    folder = Path(tempfile.gettempdir()) / "slam_uav_long_mission"
    folder.mkdir(exist_ok=True)
    spec = office_world(args.area, args.plan_seed, folder)
    overrides = [
        f"seed={args.seed}",
        f"mission.max_time_s={args.duration}",
        "mission.coverage_complete=1.0",  # the evaluator must not end the run
        "mission.coverage_period_s=30",
        # a world body of more than about 128 links (this office: ~400 wall boxes) makes
        # pybullet 3.2.7's link-state queries fail (getBasePositionAndOrientation, seen from
        # 1200 m² generated plans up), which the mesh ray scene's mirroring needs: cast the
        # sensor rays in the physics client instead (the ray worker mirrors it too)
        "physics.sensor_rays=physics",
        "lidar.ray_worker=false",
        *args.set,
    ]
    cfg = load_config(None, overrides)
    mission = Mission(spec, NAV, args.start, cfg)
    partial = None if args.json is None else args.json.with_suffix(".partial.json")
    hook = CostHook(args.sample_s, args.duration, partial)
    mission.hooks.append(hook)
    outcome = mission.run()
    stats = outcome.estimator.stats()
    upd, scan = np.array(stats.isam_update_ms), np.array(stats.scan_ms)
    res = outcome.results
    sim_s = res["sim_time_s"]
    hook.samples.append(_sample(sim_s, outcome.estimator, psutil.Process()))
    rows = tenths(hook.samples, upd, scan, sim_s)
    add_errors(rows, outcome, sim_s)
    print(
        f"commit {git_commit()}  world {spec.name} ({spec.description})  start {args.start}  "
        f"seed {args.seed}  sim {res['sim_time_s']:.1f} s  wall {res['wall_time_s']:.1f} s  "
        f"RTF {res['real_time_factor']:.2f}  reason {res['reason']}"
    )
    print_table(rows)
    settled = next((s for s in hook.samples if s.t >= SETTLE_S), None)
    last = hook.samples[-1]
    if settled is not None:
        growth = 100.0 * (last.rss_mb / settled.rss_mb - 1.0)
        print(
            f"RSS {settled.rss_mb:.1f} MB at {settled.t:.0f} s -> {last.rss_mb:.1f} MB "
            f"at {last.t:.0f} s: {growth:+.1f} %"
        )
    slam = res["slam"]
    print(
        f"ATE fused {slam['ate_fused_m']} m, online {slam.get('ate_online_m')} m, odometry "
        f"{slam['ate_odometry_m']} m; loop closures {slam['loop_closures']}; coverage "
        f"{res['coverage']}; collisions {res['collisions']}; distance {res['distance_m']} m; "
        f"nav {res.get('nav_stats')}"
    )
    offered = slam["ranges"] + slam["ranges_rejected_nlos"] + slam["ranges_rejected_gate"]
    print(
        f"UWB ranges: {slam['ranges']} used, {slam['ranges_rejected_nlos']} rejected as NLOS "
        f"({100.0 * slam['ranges_rejected_nlos'] / max(offered, 1):.1f} %), "
        f"{slam['ranges_rejected_gate']} by the gate"
    )
    if args.json is not None:
        args.json.write_text(json.dumps({"rows": rows, "results": res}, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
