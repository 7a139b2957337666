"""The scenario scripts of examples/ (README "Scenario scripts") run headless, each in a fresh
interpreter on this tree's package, with a short sim time."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.slow


def run_example(name: str, tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    env["SLAM_UAV_CACHE_DIR"] = str(tmp_path / "cache")
    return subprocess.run(
        [sys.executable, str(ROOT / "examples" / name), *args],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_world_in_code_is_flown_and_prints_its_metrics(tmp_path: Path) -> None:
    out = run_example("world_in_code.py", tmp_path, "--max-time", "20", "--out", "two")
    assert out.returncode == 0, out.stderr
    results = json.loads((tmp_path / "two" / "results.json").read_text())
    assert results["world"] == "two_rooms" and results["nav"] == "target"
    assert 0 < results["sim_time_s"] <= 20.0 and results["collisions"] == 0
    assert f"coverage: {results['coverage']}" in out.stdout
    assert (tmp_path / "cache" / "worlds").is_dir()  # its URDF went to the cache


def test_world_in_code_reports_a_bad_planner_in_one_line(tmp_path: Path) -> None:
    out = run_example("world_in_code.py", tmp_path, "--nav", "nope", "--out", "two")
    assert out.returncode == 2
    assert out.stderr.startswith("error: ") and len(out.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "two").exists()


def test_compare_planners_prints_a_row_per_world_and_planner(tmp_path: Path) -> None:
    out = run_example(
        "compare_planners.py", tmp_path, "--seeds", "0,1", "--max-time", "6", "--out", "cmp"
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].split("|")[1:3] == [" world  ", " planner "]
    rows = [[c.strip() for c in line.split("|")[1:-1]] for line in lines[2:6]]
    assert [r[:2] for r in rows] == [
        ["gen_s0", "target"], ["gen_s0", "explore"], ["gen_s1", "target"], ["gen_s1", "explore"]
    ]  # fmt: skip
    for world, nav, *_, reason in rows:
        results = json.loads((tmp_path / "cmp" / f"{world}-{nav}" / "results.json").read_text())
        assert (results["world"], results["nav"], results["reason"]) == (world, nav, reason)
        assert results["time_limit_s"] == 6.0
    assert lines[6].startswith("target: mean coverage") and lines[7].startswith("explore:")
