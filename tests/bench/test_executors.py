"""The Ray executor runs the same specs to the same numbers as the local process pool, and
`slam-uav report` rebuilds the table from the store alone."""

from __future__ import annotations

import subprocess
import sys

import pytest

from slam_uav.bench.spec import RunSpec
from slam_uav.bench.store import ResultStore
from slam_uav.bench.sweep import run_sweep

TIMING = ("wall_time_s", "real_time_factor", "replan_ms_median", "replan_ms_p95")
SPECS = [
    RunSpec("nav", "small", nav, 0, 0, ("mission.max_time_s=12",)) for nav in ("target", "wall")
]


def numbers(record: dict) -> dict:
    res = dict(record["result"]["results"])
    for key in TIMING:
        res.pop(key)
    slam = dict(res.pop("slam") or {})
    for key in list(slam):
        if key.endswith("_ms_median") or key.endswith("_ms_p95") or "ms" in key:
            slam.pop(key)
    stats = dict(res.pop("nav_stats") or {})
    stats = {k: v for k, v in stats.items() if "ms" not in k}
    return {**res, "slam": slam, "nav_stats": stats, "path": record["result"]["path_xy"]}


def test_ray_gives_the_same_results_as_local(tmp_path):
    ray = pytest.importorskip("ray")
    local = run_sweep(SPECS, ResultStore(tmp_path / "local"), 2, executor="local")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        on_ray = run_sweep(SPECS, ResultStore(tmp_path / "ray"), 2, executor="ray")
    finally:
        ray.shutdown()
    assert local.ran == on_ray.ran == 2
    assert [r["key"] for r in local.records] == [r["key"] for r in on_ray.records]
    for a, b in zip(local.records, on_ray.records, strict=True):
        assert numbers(a) == numbers(b)


def test_report_rebuilds_the_table_from_the_store(tmp_path):
    out = tmp_path / "bench"
    cmd = [sys.executable, "-m", "slam_uav"]
    sweep = subprocess.run(
        [*cmd, "bench", "nav", "--worlds", "small", "--navs", "target", "--starts", "0",
         "--jobs", "1", "--out", str(out), "--set", "mission.max_time_s=12"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert sweep.returncode == 0, sweep.stdout + sweep.stderr
    table = (out / "table.md").read_text()
    (out / "table.md").unlink()
    (out / "results.parquet").unlink()
    report = subprocess.run([*cmd, "report", str(out)], capture_output=True, text=True, timeout=300)
    assert report.returncode == 0, report.stdout + report.stderr
    assert (out / "table.md").read_text() == table
    import pyarrow.parquet as pq

    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert len(rows) == 1 and rows[0]["nav"] == "target" and rows[0]["world"] == "small"
    again = subprocess.run(
        [*cmd, "bench", "nav", "--worlds", "small", "--navs", "target", "--starts", "0",
         "--jobs", "1", "--out", str(out), "--set", "mission.max_time_s=12"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert again.returncode == 0
    assert (
        "0 ran" in again.stdout + again.stderr and "1 from the store" in again.stdout + again.stderr
    )
