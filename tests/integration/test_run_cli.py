"""A short real mission through the command line, and bit-for-bit determinism."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from slam_uav.io.tum import read_tum

RESULT_KEYS = {
    "world",
    "nav",
    "start",
    "seed",
    "completed",
    "reason",
    "sim_time_s",
    "distance_m",
    "coverage",
    "collisions",
    "stops",
    "ate_rmse_m",
    "wall_time_s",
    "real_time_factor",
    "slam",
}


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "slam_uav", "run", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )


def rerun_verify(path: Path) -> subprocess.CompletedProcess:
    exe = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")
    return subprocess.run([exe, "rrd", "verify", str(path)], capture_output=True, text=True)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("small")
    res = run_cli("--world", "small", "--nav", "tour", "--out", str(out), "--quiet")
    assert res.returncode == 0, res.stderr
    assert "completed" in res.stdout
    return out


def test_outputs_exist_and_results_have_every_key(small_run: Path):
    results = json.loads((small_run / "results.json").read_text())
    assert set(results) >= RESULT_KEYS
    assert results["world"] == "small" and results["nav"] == "tour"
    assert results["completed"] is True and results["reason"] == "tour_complete"
    assert results["collisions"] == 0
    assert results["distance_m"] > 8.0
    assert results["sim_time_s"] > 5.0
    assert results["real_time_factor"] > 0
    assert [p.name for p in small_run.glob("*.tmp")] == []


def test_trajectory_is_a_valid_tum_file(small_run: Path):
    t, xyz, q = read_tum(small_run / "trajectory_gt.tum")
    assert len(t) > 100 and np.all(np.diff(t) > 0)
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-6)
    cruise = xyz[len(xyz) // 2, 2]
    assert 0.9 < cruise < 1.1


def test_recording_verifies(small_run: Path):
    res = rerun_verify(small_run / "run.rrd")
    assert res.returncode == 0, res.stdout + res.stderr


def test_same_seed_same_run_other_seed_other_run(tmp_path: Path):
    outs = []
    for name, seed in (("a", "3"), ("b", "3"), ("c", "4")):
        out = tmp_path / name
        res = run_cli(
            "--world",
            "small",
            "--seed",
            seed,
            "--no-rrd",
            "--out",
            str(out),
            "-q",
            "--max-time",
            "25",
        )
        assert res.returncode == 0, res.stderr
        outs.append(out)
    a, b, c = (json.loads((o / "results.json").read_text()) for o in outs)
    for r in (a, b, c):
        assert all(np.isfinite(r[k]) for k in ("sim_time_s", "distance_m"))

    def stable(r: dict) -> dict:
        """Everything but wall-clock timings."""
        out = {
            k: v
            for k, v in r.items()
            if k not in {"wall_time_s", "real_time_factor"} and "_ms_" not in k
        }
        out["slam"] = {k: v for k, v in r["slam"].items() if "_ms_" not in k}
        if r.get("nav_stats"):
            out["nav_stats"] = {k: v for k, v in r["nav_stats"].items() if "_ms_" not in k}
        return out

    assert stable(a) == stable(b)
    assert a["slam"]["keyframes"] > 10 and np.isfinite(a["slam"]["ate_fused_m"])
    ta = (outs[0] / "trajectory_gt.tum").read_bytes()
    assert ta == (outs[1] / "trajectory_gt.tum").read_bytes()
    assert ta != (outs[2] / "trajectory_gt.tum").read_bytes()  # sensor noise differs
