"""A newcomer's path through the command line: readable summaries, ``--version``, an example
in every command's help (fast: no config, no pydantic), and a progress bar that shows the
coverage and what the vehicles are doing."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
import typer

from slam_uav import cli
from slam_uav.mission.recording import MissionStatus, ProgressHook, vehicles_state
from slam_uav.provenance import package_version


def slam_uav(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "slam_uav", *args], capture_output=True, text=True, timeout=300
    )


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        ("small", "small"),
        (None, "—"),
        (True, "yes"),
        (False, "no"),
        (0, "0"),
        (12, "12"),
        (0.0, "0"),
        (-0.0, "0"),
        (120.0, "120"),
        (45.678, "45.68"),
        (0.95664, "0.9566"),
        (0.0532, "0.0532"),
        (3.14159e-6, "3.142e-06"),
        (12345.6, "12346"),
        (math.nan, "nan"),
        (math.inf, "inf"),
        ([0, 8], "0, 8"),
        ([], "none"),
        ({}, "none"),
        ({"bytes_sent": 1200, "messages_dropped": 0}, "bytes_sent: 1200, messages_dropped: 0"),
        ({"a": [1, 2.5], "b": {"c": None}}, "a: [1, 2.5], b: {c: —}"),
        ([{"kind": "uwb_off", "t": 5.0}], "{kind: uwb_off, t: 5}"),
    ],
)
def test_format_value_shows_results_without_json_quoting(value, shown):
    assert cli.format_value(value) == shown


def test_a_vehicle_line_reads_plainly():
    u = {"index": 1, "start": 8, "distance_m": 12.3456, "collisions": 0, "ate_rmse_m": None}
    line = cli.vehicle_line({**u, "end_reason": None})
    assert line == "uav1 start 8: 12.35 m, 0 collisions, ATE —, planner ended: no"
    line = cli.vehicle_line({**u, "ate_rmse_m": 0.04321, "end_reason": "explored"})
    assert line.endswith("ATE 0.04321 m, planner ended: explored")


def test_status_fields_of_the_progress_bar():
    assert cli.status_fields(None) == {"coverage": "", "state": "", "rtf": ""}
    fields = cli.status_fields(MissionStatus(12.0, 3.456, 0.4567, "navigating, 2 stops"))
    assert fields == {
        "coverage": "coverage 46%",
        "state": "navigating, 2 stops",
        "rtf": "3.5x real time",
    }
    assert cli.status_fields(MissionStatus(1.0, 1.0, None, "takeoff"))["coverage"] == (
        "no coverage yet"
    )


def fake_vehicle(phase: str, stops: int = 0, end_reason: str | None = None) -> SimpleNamespace:
    return SimpleNamespace(
        airborne=phase == "navigate", end_reason=end_reason, planner=SimpleNamespace(stops=stops)
    )


def test_vehicles_state_names_the_phase_and_counts_stops():
    assert vehicles_state([]) == ""
    assert vehicles_state([fake_vehicle("takeoff")]) == "takeoff"
    assert vehicles_state([fake_vehicle("navigate", 1)]) == "navigating, 1 stop"
    done = fake_vehicle("navigate", 4, end_reason="explored")
    assert vehicles_state([done]) == "done: explored, 4 stops"
    failed = fake_vehicle("takeoff", end_reason="takeoff_failed")
    assert vehicles_state([failed]) == "done: takeoff_failed"
    team = [fake_vehicle("navigate", 2), fake_vehicle("takeoff"), fake_vehicle("navigate", 3)]
    assert vehicles_state(team) == "2 navigating, 1 takeoff, 5 stops"


def test_progress_hook_reports_once_per_sim_second_with_the_latest_coverage():
    seen: list[MissionStatus] = []
    coverage = SimpleNamespace(series=[])
    hook = ProgressHook(seen.append, 100.0, 0.0, [fake_vehicle("navigate", 2)], coverage)
    for step in range(1, 301):
        if step == 150:
            coverage.series.append([1.5, 0.25])
        hook.after_step(SimpleNamespace(step=step, t=step / 100.0), clock=lambda: 0.5)
    assert [s.t_s for s in seen] == [1.0, 2.0, 3.0]
    assert [s.coverage for s in seen] == [None, 0.25, 0.25]
    assert seen[0].real_time_factor == pytest.approx(2.0) and seen[0].state == "navigating, 2 stops"


def test_version_prints_the_version_and_commit():
    res = slam_uav("--version")
    assert res.returncode == 0, res.stderr
    line = res.stdout.strip()
    assert re.fullmatch(
        rf"slam-uav {re.escape(package_version())}( \(git [0-9a-f]+(\+dirty)?\))?", line
    )


def command_paths(command=None, path=()):
    """Every command of the app, as the words that name it (the app itself: ())."""
    command = command if command is not None else typer.main.get_command(cli.app)
    yield path
    for name, sub in getattr(command, "commands", {}).items():
        yield from command_paths(sub, (*path, name))


ALL_COMMANDS = list(command_paths())


def test_every_command_is_found():
    names = {" ".join(p) for p in ALL_COMMANDS}
    assert {"", "run", "worlds", "worlds generate", "bench nav", "replay plaza"} <= names


@pytest.mark.parametrize("path", ALL_COMMANDS, ids=lambda p: " ".join(p) or "slam-uav")
def test_every_help_has_an_example_and_matches_typers_own(path, capsys, monkeypatch):
    assert cli.main([*path, "--help"]) == 0
    fast = capsys.readouterr().out
    assert "Example" in fast and "slam-uav " in fast.split("Example")[-1]
    assert f"Usage: slam-uav {' '.join(path)}".rstrip() in fast
    monkeypatch.setattr(cli, "_print_help_directly", lambda command, args: False)
    assert cli.main([*path, "--help"]) == 0
    assert capsys.readouterr().out == fast  # what typer prints when it parses the line itself


def test_help_imports_no_config_and_no_pydantic():
    code = (
        "import sys; from slam_uav.cli import main; main(['bench', 'nav', '--help']); "
        "print(sorted(m for m in ('pydantic', 'numpy', 'slam_uav.config', 'slam_uav.mission') "
        "if m in sys.modules), file=sys.stderr)"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0 and res.stderr.strip() == "[]", res.stderr


def test_run_prints_a_plain_summary(tmp_path: Path):
    out = tmp_path / "out"
    res = slam_uav(
        "run", "--world", "small", "--nav", "tour", "--max-time", "4", "--no-rrd", "-q",
        "--out", str(out),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    rows = {}
    for line in res.stdout.splitlines():
        cells = [c.strip() for c in line.strip("│ ").split("│")]
        if len(cells) == 2:
            rows[cells[0]] = cells[1]
    assert rows["world"] == "small" and rows["nav"] == "tour" and rows["completed"] == "no"
    assert rows["reason"] == "timeout" and rows["sim_time_s"] == "4"
    assert '"' not in res.stdout and "null" not in res.stdout


@pytest.mark.slow
def test_a_mission_reports_its_state_and_then_its_coverage():
    """On the small world the map is aligned with the anchors after ~24 s: the progress
    reports take-off, then navigating, then the evaluator's coverage once it measures one."""
    from slam_uav.config import load_config
    from slam_uav.mission.mission import Mission
    from slam_uav.world.world_spec import load_world_spec

    cfg = load_config(None, ["seed=0", "mission.max_time_s=27", "mission.coverage_complete=1.0"])
    seen: list[MissionStatus] = []
    outcome = Mission(load_world_spec("small"), "target", 0, cfg, progress=seen.append).run()
    assert [s.t_s for s in seen] == [float(t) for t in range(1, 28)]
    assert seen[0].state == "takeoff" and seen[-1].state.startswith("navigating")
    assert all(s.real_time_factor > 0 for s in seen)
    measured = [s.coverage for s in seen if s.coverage is not None]
    series = {round(c, 5) for _, c in outcome.results["coverage_series"]}
    assert measured and set(measured) <= series and all(0 < c <= 1 for c in measured)


def test_the_api_keeps_its_progress_of_time_and_real_time_factor(tmp_path: Path):
    import slam_uav

    calls: list[tuple[float, float]] = []
    slam_uav.run_mission(
        "small",
        "tour",
        out_dir=tmp_path,
        max_time_s=3,
        progress=lambda t, rtf: calls.append((t, rtf)),
    )
    assert [t for t, _ in calls] == [1.0, 2.0, 3.0] and all(r > 0 for _, r in calls)
