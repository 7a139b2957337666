"""Planner plugins through the command line: the example planner of examples/ flown by import
path and through an entry point of an installed (test) distribution, `slam-uav planners`, and
bad plugins as one line and exit code 2."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = "examples.random_frontier:RandomFrontierPlanner"
SIM_S = "30"


def install_example(site: Path) -> None:
    """What `pip install` of a package holding examples/random_frontier.py leaves behind: the
    module and a dist-info folder registering it in the entry-point group."""
    site.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "examples" / "random_frontier.py", site / "random_frontier.py")
    info = site / "random_frontier_planner-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: random-frontier-planner\nVersion: 0.1\n"
    )
    (info / "entry_points.txt").write_text(
        "[slam_uav.planners]\nrandom_frontier = random_frontier:RandomFrontierPlanner\n"
    )


def slam_uav(*args: str, site: Path | None = None, cwd: Path = ROOT, timeout: float = 300):
    path = [str(site)] if site is not None else []
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([*path, str(ROOT)]), "COLUMNS": "250"}
    return subprocess.run(
        [sys.executable, "-m", "slam_uav", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=timeout,
    )


def fly(nav: str, out: Path, site: Path | None = None, cwd: Path = ROOT) -> dict:
    res = slam_uav(
        "run", "--world", "small", "--nav", nav, "--max-time", SIM_S, "--out", str(out),
        "--no-rrd", "--quiet", "--set", "nav.random_frontier.speed_mps=0.6",
        site=site, cwd=cwd,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    return json.loads((out / "results.json").read_text())


def method_results(r: dict) -> dict:
    drop = {"wall_time_s", "real_time_factor", "commit", "timing", "nav"}
    out = {k: v for k, v in r.items() if k not in drop and "_ms_" not in k}
    for block in ("slam", "nav_stats"):
        out[block] = {k: v for k, v in (r[block] or {}).items() if "_ms_" not in k}
    return out


@pytest.mark.slow
def test_example_planner_by_import_path_and_entry_point(tmp_path):
    by_path = fly(EXAMPLE, tmp_path / "by_path")
    assert by_path["nav"] == EXAMPLE
    assert by_path["localisation"] == "estimate"
    assert by_path["collisions"] == 0
    assert by_path["distance_m"] > 2.0 and by_path["stops"] >= 1
    assert by_path["coverage"] is not None and by_path["coverage"] > 0.5  # it explores
    stats = by_path["nav_stats"]
    assert stats["picks"] >= 1 and set(stats) == {
        "safety_interventions",
        "min_obstacle_distance_m",
        "picks",
        "goals_dropped",
    }
    site = tmp_path / "site"
    install_example(site)
    elsewhere = tmp_path / "elsewhere"  # not the repository: only the entry point finds it
    elsewhere.mkdir()
    by_entry_point = fly("random_frontier", tmp_path / "by_ep", site=site, cwd=elsewhere)
    assert by_entry_point["nav"] == "random_frontier"
    assert method_results(by_entry_point) == method_results(by_path)


def test_planners_lists_builtins_and_installed_plugins(tmp_path):
    res = slam_uav("planners")
    assert res.returncode == 0, res.stderr
    for name in ("target", "wall", "explore"):
        assert f"nav.{name}" in res.stdout
    assert "random_frontier" not in res.stdout
    site = tmp_path / "site"
    install_example(site)
    res = slam_uav("planners", site=site)
    assert res.returncode == 0, res.stderr
    row = next(line for line in res.stdout.splitlines() if "random_frontier" in line)
    assert "nav.random_frontier" in row
    assert "entry point of random-frontier-planner 0.1" in row


BROKEN = """
    import no_such_dependency_xyz

    class Planner:
        pass
"""
HALF = """
    class Half:
        name = "half"

        def step(self, inp): ...
"""


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--nav", "no_such_module_xyz:Planner"], "no module named 'no_such_module_xyz'"),
        (["--nav", "examples.random_frontier:Nope"], "has no attribute 'Nope'"),
        (["--nav", "broken_plugin:Planner"], "importing 'broken_plugin' failed"),
        (["--nav", "half_plugin:Half"], "Half is not a planner: it has no reframe, visuals"),
        (
            ["--nav", EXAMPLE, "--set", "nav.random_frontier.speedy=1"],
            "unknown config key 'nav.random_frontier.speedy'",
        ),
        (
            ["--nav", EXAMPLE, "--set", "nav.random_frontier.speed_mps=9"],
            "config value nav.random_frontier.speed_mps",
        ),
        (["--set", "nav.nobody.speed_mps=1"], "'nav.nobody' names no known planner"),
        (["--nav", "random_frontier"], "unknown nav 'random_frontier'"),
    ],
)
def test_bad_plugins_are_one_line_exit_2(tmp_path, args, needle):
    plugins = tmp_path / "plugins"
    plugins.mkdir()
    (plugins / "broken_plugin.py").write_text(textwrap.dedent(BROKEN))
    (plugins / "half_plugin.py").write_text(textwrap.dedent(HALF))
    out = tmp_path / "out"
    res = slam_uav("run", "--world", "small", *args, "--out", str(out), "--quiet", site=plugins)
    assert res.returncode == 2, res.stderr
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, res.stderr
    assert needle in lines[0]
    assert "Traceback" not in res.stderr
    assert not out.exists()
