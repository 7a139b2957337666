"""Import speed of a 60 m x 60 m map_server map at 0.1 m (the issue's budget: < 5 s).

The map is a generated floor plan (:func:`slam_uav.sim.floorplan.generate_floor_plan`, 60 m x
60 m, seed ``--seed``, ``--obstacles`` obstacles: rooms, a corridor, doors, islands, persons,
cubes and barriers at any angle) rasterised at the LIDAR plane
at 0.1 m and written as PGM + YAML (map_server conventions), so it looks like a map a ROS user
would bring. Timed: :func:`slam_uav.io.world_source.resolve_world` on the YAML (read, wall
boxes, free space, starts, anchors, URDF into a fresh cache), best and median of ``--repeat``
runs in fresh caches (the per-process import memo is cleared), then one pybullet load of the
world. Also the shared HouseExpo plan when ../shared/datasets is present. Prints the figures
and the commit.

Usage: ``python benchmarks/import_speed.py [--seed 0] [--obstacles 20] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pybullet as p

from slam_uav.eval.truth_map import truth_raster
from slam_uav.io import world_source
from slam_uav.io.map_server import write_map
from slam_uav.mission import git_commit
from slam_uav.sim.floorplan import generate_floor_plan
from slam_uav.sim.world import load_world

HOUSEEXPO = (
    Path(__file__).resolve().parents[2]
    / "shared/datasets/houseexpo/1f99717550c31ae321ca2313edceedcc.json"
)


def timed_resolve(path: Path, repeat: int) -> tuple[list[float], object]:
    times, spec = [], None
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as cache:
            os.environ["SLAM_UAV_CACHE_DIR"] = cache
            world_source._load_cached.cache_clear()
            t0 = time.perf_counter()
            spec = world_source.resolve_world(str(path))
            times.append(time.perf_counter() - t0)
            if spec is not None:
                cid = p.connect(p.DIRECT)
                t1 = time.perf_counter()
                load_world(cid, spec)
                load_s = time.perf_counter() - t1
                p.disconnect(cid)
    return times, (spec, load_s)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--obstacles", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"commit {git_commit()}")
    plan = generate_floor_plan(args.seed, 3600.0, args.obstacles, name="office60", aspect=1.0)
    raster = truth_raster(plan, resolution_m=0.1, margin_m=0.3)
    values = np.where(raster.occupied, 100, 0).astype(np.int8)
    with tempfile.TemporaryDirectory() as folder:
        _, yaml_path = write_map(folder, values, raster.origin_xy_m, 0.1, name="office60")
        rows, cols = values.shape
        times, (spec, load_s) = timed_resolve(yaml_path, args.repeat)
    print(
        f"map_server {cols} x {rows} cells of 0.1 m ({cols * 0.1:.1f} m x {rows * 0.1:.1f} m, "
        f"{plan.description}):"
    )
    print(
        f"  import best {min(times):.2f} s, median {statistics.median(times):.2f} s "
        f"over {len(times)}; {len(spec.walls)} wall bodies, {len(spec.anchors)} anchors, "
        f"{len(spec.starts)} starts; pybullet load {load_s:.2f} s"
    )
    if HOUSEEXPO.is_file():
        times, (spec, load_s) = timed_resolve(HOUSEEXPO, args.repeat)
        print(
            f"HouseExpo {HOUSEEXPO.stem[:12]}: import best {min(times):.3f} s; "
            f"{len(spec.walls)} walls, {len(spec.anchors)} anchors; pybullet load {load_s:.3f} s"
        )


if __name__ == "__main__":
    main()
