"""Planner cost per replan on a map2-sized grid at 0.05 m: ``target`` and ``tsp``.

``--nav target``: a replan is what :class:`~slam_uav.nav.target.TargetPlanner` does at each
destination: pool the estimated grid to the planning lattice (with clearance),
FindOpenSpaces, pick the nearest candidate, isFlyable, and A* + path shortening when the
straight line is blocked.

``--nav tsp``: a replan is :meth:`~slam_uav.nav.tsp.TspPlanner._replan` (clusters +
viewpoints + cost matrix + tour + refinement, the ``replan_ms`` of results.json). Each sample
times a **cold** replan (a fresh planner on the grid: every cluster extracted, every
viewpoint ray-cast) and then a **warm** one: the same planner after the known radius grew by
``--grow`` m (what one check period of flight reveals), so the incremental clusters and the
gain cache work as in a mission.

The grids are half-explored maps built from the ground-truth raster: cells within a
radius of the start (5-35 m, seeded) are known (free or occupied as in the world), the rest
unknown; the vehicle stands at a random known free cell with clearance. Prints the median /
p95 / max over the samples and the commit.

Usage: ``python benchmarks/plan_speed.py [--nav target|tsp] [--world map2] [--samples 40]
[--seed 0] [--grow 0.5]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy import ndimage

from slam_uav.config import GridConfig, TargetConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.mission import git_commit
from slam_uav.nav.base import NavInput
from slam_uav.nav.target import TargetPlanner
from slam_uav.nav.tsp import TspConfig, TspPlanner
from slam_uav.types import Pose2
from slam_uav.world.truth_map import reachable_free, truth_raster
from slam_uav.world.world_spec import load_world_spec


def explored_grid(raster, reachable, centre_xy, radius_m) -> OccupancyGrid:
    """An estimated grid knowing the world within ``radius_m`` of ``centre_xy``."""
    h, w = raster.shape
    res = raster.resolution_m
    size = max(h, w) * res + 2.0
    mid = (raster.origin_xy_m[0] + 0.5 * w * res, raster.origin_xy_m[1] + 0.5 * h * res)
    grid = OccupancyGrid(GridConfig(initial_size_m=size), center_xy_m=mid)
    rows, cols = np.indices((h, w)).reshape(2, -1)
    xy = raster.cell_to_world(np.stack((rows, cols), axis=-1))
    near = np.hypot(xy[:, 0] - centre_xy[0], xy[:, 1] - centre_xy[1]) < radius_m
    occ = raster.occupied.reshape(-1) & near
    free = reachable.reshape(-1) & near
    store = grid._log_odds  # benchmark fixture: write the store directly
    gr, gc = grid.world_to_cell(xy)
    store[gr[free], gc[free]] = -2.0
    store[gr[occ], gc[occ]] = 3.5
    return grid


def summary(label: str, t_ms: list[float]) -> str:
    t = np.array(t_ms)
    return (
        f"{label}: median {np.median(t):.1f} ms, p95 {np.percentile(t, 95):.1f} ms, "
        f"max {t.max():.1f} ms"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nav", choices=("target", "tsp"), default="target")
    ap.add_argument("--world", default="map2")
    ap.add_argument("--samples", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--grow", type=float, default=0.5, help="tsp: known radius growth, m")
    args = ap.parse_args()
    spec = load_world_spec(args.world)
    raster = truth_raster(spec)
    reachable = reachable_free(raster, spec.starts[0].xy)
    clear = ndimage.distance_transform_edt(~raster.occupied) * raster.resolution_m
    ok = np.argwhere(reachable & (clear > 0.7))
    rng = np.random.default_rng(args.seed)
    times, warm, astar_used, cells = [], [], 0, 0
    for _ in range(args.samples):
        radius = rng.uniform(5.0, 35.0)
        grid = explored_grid(raster, reachable, spec.starts[0].xy, radius)
        known = ok[np.hypot(*(raster.cell_to_world(ok) - spec.starts[0].xy).T) < radius - 1.0]
        here = np.asarray(raster.cell_to_world(known[rng.integers(len(known))]), dtype=float)
        inp = NavInput(0.0, Pose2(float(here[0]), float(here[1]), 0.0), np.eye(3), 1.0, None, grid)
        cells = grid.shape[0] * grid.shape[1]
        if args.nav == "target":
            planner = TargetPlanner(TargetConfig(), 1.0)
            t0 = time.perf_counter()
            planner._select(inp, here)
            times.append((time.perf_counter() - t0) * 1e3)
            astar_used += planner.replans > 0
            continue
        tsp = TspPlanner(TspConfig(), 1.0)
        tsp._replan(tsp._planning_grid(inp), here, 0.0, keep=None)
        grown = explored_grid(raster, reachable, spec.starts[0].xy, radius + args.grow)
        inp = NavInput(1.0, inp.pose, np.eye(3), 1.0, None, grown)
        tsp._replan(tsp._planning_grid(inp), here, 0.0, keep=None)
        times.append(tsp.replan_ms[0])
        warm.append(tsp.replan_ms[1])
    print(
        f"commit {git_commit()}  world {args.world}  nav {args.nav}  grid {cells} cells at "
        f"0.05 m  samples {len(times)}"
        + (f" (A* needed in {astar_used})" if args.nav == "target" else "")
    )
    if args.nav == "target":
        print(summary("replan (pool + FindOpenSpaces + select + A*)", times))
    else:
        print(summary("tsp replan, cold (fresh planner)", times))
        print(summary(f"tsp replan, warm (after +{args.grow} m of known radius)", warm))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
