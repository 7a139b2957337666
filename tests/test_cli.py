"""Bad input through the real command line: one line on stderr, exit code 2, nothing written."""

from __future__ import annotations

import subprocess
import sys

import pytest


def slam_uav(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "slam_uav", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


BAD_RUNS = [
    (["--world", "atlantis"], "unknown world 'atlantis'"),
    (["--world", "small", "--nav", "teleport"], "unknown nav 'teleport'"),
    (["--world", "small", "--set", "lidar.colour=red"], "unknown config key 'lidar.colour'"),
    (["--world", "small", "--set", "nonsense=1"], "unknown config key 'nonsense'"),
    (["--world", "small", "--set", "lidar.rate_hz=-5"], "lidar.rate_hz"),
    (["--world", "small", "--set", "uwb.dropout_probability=1.5"], "uwb.dropout_probability"),
    (["--world", "small", "--set", "lidar"], "key=value"),
    (["--world", "small", "--start", "10"], "start 10 out of range"),
    (["--world", "small", "--max-time", "-1"], "mission.max_time_s"),
    (["--world", "small", "--bogus-flag"], "bogus-flag"),
    (["--world", "small", "--starts", "0,x"], "comma-separated start indices"),
    (["--world", "small", "--starts", "1,1"], "its own start"),
    (["--world", "small", "--vehicles", "3", "--starts", "0,1"], "--vehicles 3 with 2"),
    (["--world", "small", "--vehicles", "11"], "has 10 starts, 11 vehicles"),
    (["--world", "small", "--vehicles", "2", "--nav", "tour"], "scripted tour flies one"),
]


@pytest.mark.parametrize(("args", "needle"), BAD_RUNS)
def test_bad_run_input_is_one_line_exit_2(tmp_path, args, needle):
    out_dir = tmp_path / "out"
    res = slam_uav("run", *args, "--out", str(out_dir), "--quiet")
    assert res.returncode == 2, res.stderr
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, res.stderr
    assert needle in lines[0]
    assert "Traceback" not in res.stderr
    assert not (out_dir / "results.json").exists()


def test_unwritable_output_directory(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    res = slam_uav("run", "--world", "small", "--out", str(blocker / "out"), "--quiet")
    assert res.returncode == 2
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "not writable" in lines[0]


@pytest.mark.parametrize(
    ("name", "text", "needle"),
    [
        ("bad.toml", "[lidar\nrate_hz = 4", "is not valid"),
        ("bad.yaml", "lidar: {rate_hz: [1, 2}", "is not valid"),
        ("keys.yaml", "lidar:\n  beams: 5000000\n", "lidar.beams"),
        ("top.toml", "[warp]\nfactor = 9\n", "unknown config key 'warp'"),
        ("cfg.ini", "[lidar]\n", "must end in .toml, .yaml or .yml"),
    ],
)
def test_bad_config_file(tmp_path, name, text, needle):
    path = tmp_path / name
    path.write_text(text)
    res = slam_uav("run", "--world", "small", "--config", str(path), "--out", str(tmp_path / "o"))
    assert res.returncode == 2
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and needle in lines[0], res.stderr


def test_missing_config_file(tmp_path):
    res = slam_uav("run", "--world", "small", "--config", str(tmp_path / "nope.toml"))
    assert res.returncode == 2 and "cannot read config file" in res.stderr


def test_worlds_lists_every_world():
    res = slam_uav("worlds")
    assert res.returncode == 0, res.stderr
    for name in ("map1", "map2", "small"):
        assert name in res.stdout


BAD_BENCH_NAV = [
    (["--navs", "teleport"], "unknown algorithm 'teleport'"),
    (["--navs", "tour"], "unknown algorithm 'tour'"),
    (["--worlds", "atlantis"], "unknown world 'atlantis'"),
    (["--worlds", "small", "--starts", "3-1"], "empty range"),
    (["--worlds", "small", "--starts", "0-x"], "not a range"),
    (["--worlds", "small", "--starts", "42"], "start 42 out of range"),
    (["--worlds", "small", "--seeds", "a"], "--seeds"),
    (["--worlds", "small", "--set", "nav.target.speed_mps=-1"], "nav.target.speed_mps"),
]


@pytest.mark.parametrize(("args", "needle"), BAD_BENCH_NAV)
def test_bad_bench_nav_input_is_one_line_exit_2(tmp_path, args, needle):
    out = tmp_path / "bench"
    res = slam_uav("bench", "nav", *args, "--out", str(out))
    assert res.returncode == 2, res.stdout + res.stderr
    lines = [ln for ln in (res.stdout + res.stderr).splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0], lines
    assert not out.exists()
