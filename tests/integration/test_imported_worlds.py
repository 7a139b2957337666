"""Short real missions on an imported and a generated world, through the command line."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

TWO_ROOMS = {
    "verts": [[0, 0], [4, 0], [4, 1.2], [4.12, 1.2], [4.12, 0], [8.12, 0], [8.12, 4],
              [4.12, 4], [4.12, 2.5], [4, 2.5], [4, 4], [0, 4]],
    "id": "two",
}  # fmt: skip


def slam_uav(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "SLAM_UAV_CACHE_DIR": str(tmp_path / "cache")}
    return subprocess.run(
        [sys.executable, "-m", "slam_uav", *args],
        capture_output=True, text=True, timeout=600, env=env,
    )  # fmt: skip


def test_run_on_a_houseexpo_plan(tmp_path: Path):
    plan = tmp_path / "two.json"
    plan.write_text(json.dumps(TWO_ROOMS))
    out = tmp_path / "run"
    res = slam_uav(
        tmp_path, "run", "--world", str(plan), "--nav", "target", "--start", "3",
        "--max-time", "6", "--no-rrd", "--quiet", "--out", str(out),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    results = json.loads((out / "results.json").read_text())
    assert results["world"] == "houseexpo_two" and results["start"] == 3
    assert results["collisions"] == 0 and results["sim_time_s"] > 3.0
    # 6 s are too short for the UWB alignment to pin the heading: the map and the estimated
    # trajectory are written in the odometry frame, which the evaluator cannot judge
    assert results["map_frame"] == "odometry"
    assert results["coverage"] is None and results["completed"] is False
    assert results["slam"]["map_precision"] is None
    assert (out / "map.pgm").stat().st_size > 0
    assert (out / "trajectory_est.tum").stat().st_size > 0


def test_bench_nav_on_a_generated_world(tmp_path: Path):
    out = tmp_path / "bench"
    res = slam_uav(
        tmp_path, "bench", "nav", "--worlds", "generated:1:2", "--navs", "target",
        "--starts", "0", "--jobs", "1", "--out", str(out), "--set", "mission.max_time_s=6",
    )  # fmt: skip
    assert res.returncode == 0, res.stdout + res.stderr
    assert (out / "worlds" / "gen_s2.yaml").is_file()
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(r["world"], r["nav"], r["start"]) for r in rows] == [("gen_s2", "target", "0")]
    assert int(rows[0]["collisions"]) == 0 and float(rows[0]["distance_m"]) > 0.0
    assert (out / "gen_s2_trajectories.png").stat().st_size > 0
