"""Hostile files through the command line, in this process: one line on stderr, exit code 2,
no traceback, nothing written, and no large allocation before the refusal."""

from __future__ import annotations

import json
import resource
import time
from pathlib import Path

import pytest

from slam_uav.cli import main


@pytest.fixture
def files(tmp_path, monkeypatch) -> Path:
    """A folder of hostile files, the working directory (the URDF cache inside it)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SLAM_UAV_CACHE_DIR", str(tmp_path / "cache"))
    (tmp_path / "bomb.pgm").write_bytes(b"P5 40000 25000 255\n" + b"\0" * 64)
    (tmp_path / "bomb.yaml").write_text("image: bomb.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    square = [[0, 0], [4000, 0], [4000, 4000], [0, 4000]]
    (tmp_path / "wide.json").write_text(json.dumps({"verts": square}))
    far = {"verts": [[0, 0], [1e308, 0], [1e308, 1e308], [0, 1e308]]}
    (tmp_path / "far.json").write_text(json.dumps(far))
    (tmp_path / "deep.json").write_text("[" * 100_000)
    (tmp_path / "latin1.yaml").write_bytes("lidar:\n  beams: 100 # caf\xe9\n".encode("latin-1"))
    (tmp_path / "junk.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\0" * 100)
    return tmp_path


def slam_uav(capsys, *args: str) -> tuple[int, str]:
    code = main(list(args))
    return code, capsys.readouterr().err


def _one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("slam-uav: error: ") and "Traceback" not in err
    return lines[0]


CASES = [
    (["worlds", "--describe", "bomb.yaml"], "40,000,000"),
    (["worlds", "--describe", "wide.json"], "wider than 1000 m"),
    (["worlds", "--describe", "far.json"], "farther than 10000 m"),
    (["worlds", "--describe", "deep.json"], "nests too deeply"),
    (["run", "--world", "bomb.yaml", "--out", "out", "--no-rrd", "-q"], "40,000,000"),
    (["run", "--world", "wide.json", "--out", "out", "--no-rrd", "-q"], "wider than 1000 m"),
    (["run", "--world", "small", "--config", "latin1.yaml", "--out", "out"], "not a text"),
    (["run", "--world", "small", "--set", "lidar.rate_hz=.nan", "--out", "out"], "finite"),
    (["run", "--world", "no\nsuch", "--out", "out", "-q"], "unknown world"),
    (["replay", "bag", "junk.mcap", "--out", "out"], "cannot read bag"),
    (["replay", "plaza", "missing/Prefix", "--out", "out"], "file not found"),
]


@pytest.mark.parametrize(("args", "needle"), CASES, ids=[" ".join(a[:3]) for a, _ in CASES])
def test_hostile_input_is_one_line_exit_2_and_nothing_written(files, capsys, args, needle):
    before = set(files.iterdir())
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    code, err = slam_uav(capsys, *args)
    assert code == 2, err
    assert needle in _one_line(err)
    assert not (files / "out").exists()
    assert set(files.iterdir()) - before <= {files / "cache"}
    assert time.perf_counter() - t0 < 20.0
    # refused before anything large: the peak resident size grew by less than 200 MB
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0 < 200_000
