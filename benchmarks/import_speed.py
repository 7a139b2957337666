"""Import speed of a 60 m x 60 m map_server map at 0.1 m (the issue's budget: < 5 s).

The map is a generated floor plan (:func:`slam_uav.world.floorplan.generate_floor_plan`, 60 m x
60 m, seed ``--seed``, ``--obstacles`` obstacles: rooms, a corridor, doors, islands, persons,
cubes and barriers at any angle) rasterised at the LIDAR plane
at 0.1 m and written as PGM + YAML (map_server conventions), so it looks like a map a ROS user
would bring. Timed: :func:`slam_uav.world.world_source.resolve_world` on the YAML (read, wall
boxes, free space, starts, anchors, URDF into a fresh cache), best and median of ``--repeat``
runs in fresh caches (the per-process import memo is cleared), then one pybullet load of the
world. Also the shared HouseExpo plan when ../shared/datasets is present. Prints the figures
and the commit.

``--slam-like`` times instead a synthetic SLAM-made map (:mod:`slam_uav.world.slam_like_map`:
54 m x 59 m at 0.1 m, ragged walls, speckle, glimpsed rooms, unknown outside; seed
``--seed``), the kind of map that crashed pybullet (issue 13 D): import, pybullet load (wall
meshes), the ray scene built from it, and with ``--mission S`` one
``slam-uav run --world MAP.yaml --nav target --max-time S --no-rrd`` in a subprocess (its
wall time and real-time factor from results.json).

Usage: ``python benchmarks/import_speed.py [--seed 0] [--obstacles 20] [--repeat 3]``
       ``python benchmarks/import_speed.py --slam-like [--seed 0] [--repeat 1] [--mission 120]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pybullet as p

from slam_uav.io.map_server import write_map
from slam_uav.mission import git_commit
from slam_uav.sim.ray_scene import RayScene
from slam_uav.sim.world import load_world
from slam_uav.world import world_source
from slam_uav.world.floorplan import generate_floor_plan
from slam_uav.world.slam_like_map import slam_like_map
from slam_uav.world.truth_map import truth_raster
from slam_uav.world.world_urdf import wall_meshes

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


def slam_like(seed: int, repeat: int, mission_s: float) -> None:
    """Import, load and (optionally) fly the synthetic SLAM-made map; prints the figures."""
    m = slam_like_map(seed)
    rows, cols = m.values.shape
    with tempfile.TemporaryDirectory() as folder:
        _, yaml_path = write_map(folder, m.values, (0.0, 0.0), m.resolution_m, name="slam_like")
        times = []
        for i in range(repeat):  # each in a fresh cache, kept for the load below
            os.environ["SLAM_UAV_CACHE_DIR"] = str(Path(folder) / f"cache{i}")
            world_source._load_cached.cache_clear()
            t0 = time.perf_counter()
            spec = world_source.resolve_world(str(yaml_path))
            times.append(time.perf_counter() - t0)
        boxes = spec.wall_boxes()
        meshes = wall_meshes(spec, boxes)
        cid = p.connect(p.DIRECT)
        t0 = time.perf_counter()
        world = load_world(cid, spec)
        load_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        scene = RayScene(cid, [world.body_id])
        scene_s = time.perf_counter() - t0
        triangles = scene.triangle_count
        scene.close()
        p.disconnect(cid)
        print(
            f"SLAM-like map_server {cols} x {rows} cells of {m.resolution_m:g} m "
            f"({cols * m.resolution_m:.0f} m x {rows * m.resolution_m:.0f} m, {m.rooms} rooms, "
            f"{m.glimpsed_rooms} glimpsed, {(m.values < 0).mean():.0%} unknown; seed {seed}):"
        )
        print(
            f"  import best {min(times):.1f} s, median {statistics.median(times):.1f} s over "
            f"{len(times)}; {len(boxes)} wall boxes in {len(meshes)} mesh links, "
            f"{len(spec.anchors)} anchors; pybullet load {load_s:.2f} s; ray scene "
            f"{scene_s:.2f} s ({triangles} triangles)"
        )
        if mission_s > 0:
            out = Path(folder) / "run"
            cmd = [
                sys.executable, "-m", "slam_uav", "run", "--world", str(yaml_path),
                "--nav", "target", "--max-time", f"{mission_s:g}", "--no-rrd", "--out", str(out),
            ]  # fmt: skip
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True)
            total_s = time.perf_counter() - t0
            if proc.returncode != 0:
                print(f"  mission failed (exit {proc.returncode}): {proc.stderr.strip()[-500:]}")
                return
            r = json.loads((out / "results.json").read_text())
            print(
                f"  mission (slam-uav run --nav target --max-time {mission_s:g} --no-rrd): "
                f"exit 0 after {total_s:.0f} s; sim {r['sim_time_s']} s, wall "
                f"{r['wall_time_s']} s, real-time factor {r['real_time_factor']}, reason "
                f"{r['reason']}, distance {r['distance_m']} m, coverage {r['coverage']}, "
                f"collisions {r['collisions']}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--obstacles", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=None, help="default 3 (1 --slam-like)")
    parser.add_argument("--slam-like", action="store_true", help="the synthetic SLAM map")
    parser.add_argument("--mission", type=float, default=0.0, help="--slam-like: fly S s")
    args = parser.parse_args()
    print(f"commit {git_commit()}")
    if args.slam_like:
        slam_like(args.seed, args.repeat or 1, args.mission)
        return
    args.repeat = args.repeat or 3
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
