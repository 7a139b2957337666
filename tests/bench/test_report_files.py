"""bench/ writes every file of a sweep: the report of nav and SLAM runs writes exactly the
files DESIGN.md names (atomically: no temporary file left), and `report` reads back the runs
of the last sweep of each kind."""

from __future__ import annotations

import json

import pytest

from slam_uav.bench import files
from slam_uav.bench.folder import run_stored_sweep, stored_runs
from slam_uav.bench.report import report_of
from slam_uav.bench.spec import RunSpec
from slam_uav.errors import UserError


def nav_run(start: int, nav: str) -> dict:
    """A finished mission as the nav runner returns it (numbers made up)."""
    return {
        "case": RunSpec.nav("small", nav, start, 0).case(),
        "results": {
            "completed": start == 0, "reason": "coverage" if start == 0 else "timeout",
            "distance_m": 5.0 + start, "sim_time_s": 20.0, "coverage": 0.9, "collisions": 0,
            "stops": 2, "ate_rmse_m": 0.02, "commit": "abc",
            "stop_events": [{"t": 3.0, "distance_m": 1.0}],
            "coverage_series": [[0.0, 0.1], [20.0, 0.9]],
        },
        "path_xy": [[0.0, 0.0], [1.0, 0.5]],
    }  # fmt: skip


def team_run(start: int, vehicles: int, t95: float) -> dict:
    """A finished team mission as the nav runner returns it (numbers made up)."""
    run = nav_run(start, "target")
    run["case"] = RunSpec.nav("small", "target", start, 0, vehicles=vehicles).case()
    run["results"] |= {
        "t95_s": t95, "vehicles": vehicles, "starts": list(range(vehicles)),
        "min_separation_m": 1.5, "overlap_rate": 0.2,
        "comms": {"bytes_sent": 2_000_000, "messages_dropped": 3},
    }  # fmt: skip
    run["paths_xy"] = [[[0.0, 0.0], [1.0, 0.5 * i]] for i in range(vehicles)]
    return run


def slam_run(variant: str) -> dict:
    """A finished tour as the SLAM runner returns it (numbers made up)."""
    slam = {"ate_odometry_m": 0.1, "ate_trilateration_m": 0.5, "ate_fused_m": 0.02}
    return {
        "case": RunSpec.slam("small", variant, 0).case(),
        "results": {"commit": "abc", "collisions": 0, "sim_time_s": 15.0, "slam": slam},
        "series": {"fused": [[0.0, 1.0, 2.0], [0.01, 0.02, 0.03]]},
    }


def test_nav_report_writes_the_named_files(tmp_path):
    runs = [nav_run(s, n) for n in ("target", "wall") for s in (0, 1)]
    table = report_of("nav", runs, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "results.csv", "results.parquet", "runs.json", "small_coverage.png",
        "small_coverage_distance.png", "small_stops.png", "small_trajectories.png", "table.md",
    ]  # fmt: skip
    assert (tmp_path / "table.md").read_text() == table
    assert json.loads((tmp_path / "runs.json").read_text()) == runs
    assert (tmp_path / "results.csv").read_text().splitlines()[0].startswith("world,nav,start")
    assert (tmp_path / "small_stops.png").read_bytes()[:4] == b"\x89PNG"


def test_a_team_sweep_adds_the_speedup_table_and_the_team_figures(tmp_path):
    singles = [nav_run(s, "target") for s in (0, 1)]
    for r, t95 in zip(singles, (100.0, 80.0), strict=True):
        r["results"]["t95_s"] = t95
    runs = singles + [team_run(0, 2, 55.0), team_run(1, 2, 60.0)]
    table = report_of("nav", runs, tmp_path)
    assert "## Teams: speed-up against one vehicle" in table
    assert "| small | target | 2 | 2 | 1 | 0 | 57.5 ± 3.5 (2/2) | 0.65 [0.55, 0.75] |" in table
    names = {p.name for p in tmp_path.iterdir()}
    assert {"small_team_t95.png", "small_team2_trajectories.png"} <= names
    assert "small_trajectories.png" in names  # the single runs' own figures stay
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    assert header[-5:] == [
        "vehicles", "min_separation_m", "overlap_rate", "comms_bytes_sent",
        "comms_messages_dropped",
    ]  # fmt: skip


def test_slam_report_writes_the_named_files_without_the_series(tmp_path):
    runs = [slam_run(v) for v in ("fused", "fused+lc", "faults")]
    table = report_of("slam", runs, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "position_error.png", "results.csv", "results.parquet", "runs.json", "table.md",
    ]  # fmt: skip
    assert "| fused | 0.020 |" in table
    stored = json.loads((tmp_path / "runs.json").read_text())
    assert stored == [{"case": r["case"], "results": r["results"]} for r in runs]


def fake_run(spec: RunSpec) -> dict:
    return {"case": spec.case(), "results": {"value": spec.start}}


def test_stored_runs_are_the_last_sweeps(tmp_path, monkeypatch):
    import slam_uav.bench.folder as folder

    def sweep_with_fake_runs(specs, store, jobs, executor, address, retry_failed, on_done):
        from slam_uav.bench.sweep import run_sweep

        return run_sweep(specs, store, jobs, executor, address, retry_failed, on_done, fake_run)

    monkeypatch.setattr(folder, "run_sweep", sweep_with_fake_runs)
    first = [RunSpec.nav("small", "target", s, 0, ("mission.max_time_s=5",)) for s in (2, 0)]
    report, runs = run_stored_sweep(first, tmp_path, 1, "local", None, False)
    assert report.ran == 2 and [r["results"]["value"] for r in runs] == [2, 0]
    assert json.loads(files.manifest_path(tmp_path, "nav").read_text())["kind"] == "nav"
    run_stored_sweep(first[1:], tmp_path, 1, "local", None, False)  # the last sweep: start 0
    stored = stored_runs(tmp_path)
    assert stored.from_manifests and stored.corrupt == 0
    assert [r["results"]["value"] for r in stored.by_kind["nav"]] == [0]
    files.manifest_path(tmp_path, "nav").unlink()
    assert [r["results"]["value"] for r in stored_runs(tmp_path).by_kind["nav"]] == [0, 2]


def test_bad_executor_and_missing_store_are_user_errors(tmp_path):
    with pytest.raises(UserError, match="unknown executor"):
        run_stored_sweep([], tmp_path, 1, "slurm", None, False)
    with pytest.raises(UserError, match="--address is for --executor ray"):
        run_stored_sweep([], tmp_path, 1, "local", "auto", False)
    with pytest.raises(UserError, match="holds no result store"):
        stored_runs(tmp_path)
