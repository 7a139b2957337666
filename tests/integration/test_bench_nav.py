"""`slam-uav bench nav` on the small world: every output, one row per mission, real numbers."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path


def test_bench_nav_small(tmp_path: Path):
    out = tmp_path / "bench"
    res = subprocess.run(
        [
            sys.executable, "-m", "slam_uav", "bench", "nav", "--worlds", "small",
            "--navs", "target,wall", "--starts", "0,2", "--jobs", "2", "--out", str(out),
            "--set", "mission.max_time_s=30",
        ],
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert res.returncode == 0, res.stdout + res.stderr
    for name in ("results.csv", "table.md", "runs.json", "small_trajectories.png",
                 "small_stops.png", "small_coverage.png",
                 "small_coverage_distance.png"):  # fmt: skip
        assert (out / name).stat().st_size > 0, name
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert sorted((r["nav"], r["start"]) for r in rows) == [
        ("target", "0"), ("target", "2"), ("wall", "0"), ("wall", "2")
    ]  # fmt: skip
    for r in rows:
        assert int(r["collisions"]) == 0
        assert 0.0 < float(r["distance_m"]) < 200.0
        assert 0.0 < float(r["coverage"]) <= 1.0
    table = (out / "table.md").read_text()
    assert "target-based" in table and "wall following" in table
    runs = json.loads((out / "runs.json").read_text())
    assert all(len(r["path_xy"]) > 10 for r in runs)
