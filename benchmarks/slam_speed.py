"""Estimator cost on a whole tour mission: per-scan cost and iSAM2 update time over the mission.

Prints the median / p95 of the estimator's per-scan wall time (odometry + graph + grid, as
measured inside ``Estimator.on_scan``), the iSAM2 update time in the first and the last 10 %
of the keyframes (does it grow with mission length?), the mission's real-time factor, and the
commit.

Usage: ``python benchmarks/slam_speed.py [--world map2]``
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from slam_uav.config import Config
from slam_uav.mission import Mission, git_commit
from slam_uav.world.world_spec import load_world_spec


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="map2")
    args = ap.parse_args()
    outcome = Mission(load_world_spec(args.world), "tour", 0, Config()).run()
    est = outcome.estimator
    res = outcome.results
    stats = est.stats()
    scan = np.array(stats.scan_ms)
    upd = np.array(stats.isam_update_ms)
    tenth = max(len(upd) // 10, 1)
    first, last = upd[:tenth], upd[-tenth:]
    print(
        f"commit {git_commit()}  world {args.world}  sim {res['sim_time_s']:.1f} s  "
        f"wall {res['wall_time_s']:.1f} s  RTF {res['real_time_factor']:.2f}"
    )
    print(
        f"per-scan estimator cost: median {np.median(scan):.2f} ms, p95 "
        f"{np.percentile(scan, 95):.2f} ms over {len(scan)} scans"
    )
    print(
        f"iSAM2 update: {len(upd)} updates; first 10 %: median {np.median(first):.2f} ms, "
        f"p95 {np.percentile(first, 95):.2f} ms; last 10 %: median {np.median(last):.2f} ms, "
        f"p95 {np.percentile(last, 95):.2f} ms"
    )
    slam = res["slam"]
    print(
        f"ATE fused {slam['ate_fused_m']} m, odometry {slam['ate_odometry_m']} m, "
        f"trilateration {slam['ate_trilateration_m']} m, precision {slam['map_precision']}, "
        f"recall {slam['map_recall']}, coverage {res['coverage']}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
