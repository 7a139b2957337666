"""World files through the command line: describe, write-spec, generate, and every bad input
(one line, exit code 2, nothing written) for ``worlds --describe``, ``run`` and ``bench``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from slam_uav.cli import main
from slam_uav.io.map_server import write_map

TWO_ROOMS = {
    "verts": [[0, 0], [4, 0], [4, 1.2], [4.12, 1.2], [4.12, 0], [8.12, 0], [8.12, 4],
              [4.12, 4], [4.12, 2.5], [4, 2.5], [4, 4], [0, 4]],
    "id": "two",
}  # fmt: skip


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SLAM_UAV_CACHE_DIR", str(tmp_path / "cache"))


def bad_inputs(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """name -> (world file, words its one-line error must hold)."""
    (tmp_path / "broken.json").write_text('{"verts": [[0, 0], [1, 0]')
    (tmp_path / "open.json").write_text(json.dumps({"verts": [[0, 0], [6, 0], [0, 3], [3, 5]]}))
    write_map(tmp_path, np.full((20, 20), 100, dtype=np.int8), (0.0, 0.0), 0.1, name="full")
    write_map(tmp_path, np.zeros((20, 30), dtype=np.int8), (0.0, 0.0), 0.1, name="sized")
    sized = tmp_path / "sized.yaml"
    sized.write_text(sized.read_text() + "width: 31\nheight: 20\n")
    write_map(tmp_path, np.zeros((20, 30), dtype=np.int8), (0.0, 0.0), 0.1, name="short")
    pgm = tmp_path / "short.pgm"
    pgm.write_bytes(pgm.read_bytes()[:-50])
    return {
        "malformed json": (tmp_path / "broken.json", "not valid JSON"),
        "contour does not close": (tmp_path / "open.json", "does not close"),
        "no free space": (tmp_path / "full.yaml", "no free space"),
        "size disagrees with yaml": (sized, "image is 30 x 20 pixels but the YAML says width 31"),
        "truncated pgm": (tmp_path / "short.yaml", "cannot be read"),
        "missing path": (tmp_path / "nope" / "plan.json", "does not exist"),
    }


KINDS = [
    "malformed json",
    "contour does not close",
    "no free space",
    "size disagrees with yaml",
    "truncated pgm",
    "missing path",
]
COMMANDS = {
    "describe": lambda w, out: ["worlds", "--describe", w, "--write-spec", str(out / "w.yaml")],
    "run": lambda w, out: ["run", "--world", w, "--out", str(out), "--quiet", "--no-rrd"],
    "bench nav": lambda w, out: ["bench", "nav", "--worlds", f"small,{w}", "--out", str(out)],
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("kind", KINDS)
def test_bad_world_input_is_one_line_exit_2(tmp_path, capsys, command, kind):
    world, needle = bad_inputs(tmp_path)[kind]
    out = tmp_path / "out"
    if command == "describe":
        out.mkdir()
    code = main(COMMANDS[command](str(world), out))
    captured = capsys.readouterr()
    lines = [ln for ln in (captured.out + captured.err).splitlines() if ln.strip()]
    assert code == 2, lines
    assert len(lines) == 1 and needle in lines[0] and lines[0].startswith("slam-uav: error:")
    assert not out.exists() or list(out.iterdir()) == []


def test_describe_writes_a_spec_that_loads_back(tmp_path, capsys):
    plan = tmp_path / "two.json"
    plan.write_text(json.dumps(TWO_ROOMS))
    spec_file = tmp_path / "two.yaml"
    assert main(["worlds", "--describe", str(plan), "--write-spec", str(spec_file)]) == 0
    text = capsys.readouterr().out
    for word in ("free area m²", "walls (bodies)", "anchors", "starts", "12 (12 boxes)"):
        assert word in text
    assert main(["worlds", "--describe", str(tmp_path / "two.yaml")]) == 0
    again = capsys.readouterr().out
    assert "world two" in again and "12 (12 boxes)" in again
    assert [p.name for p in tmp_path.glob("*.tmp")] == []


def test_generate_then_describe(tmp_path, capsys):
    out = tmp_path / "gen_a.yaml"
    assert main(["worlds", "generate", "--seed", "4", "--area", "90", "--obstacles", "3",
                 "--out", str(out)]) == 0  # fmt: skip
    assert "wrote" in capsys.readouterr().out
    assert main(["worlds", "--describe", str(out)]) == 0
    text = capsys.readouterr().out
    assert "generated floor plan: seed 4" in text and "world gen_a" in text
    assert main(["worlds", "generate", "--area", "5", "--out", str(tmp_path / "x.yaml")]) == 2
    assert main(["worlds", "generate", "--out", str(tmp_path / "Bad-Name.yaml")]) == 2
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == ["gen_a.yaml"]


def test_a_tour_on_a_world_without_one_is_refused(tmp_path, capsys):
    plan = tmp_path / "two.json"
    plan.write_text(json.dumps(TWO_ROOMS))
    code = main(["run", "--world", str(plan), "--nav", "tour", "--out", str(tmp_path / "o")])
    assert code == 2 and "no scripted tour" in capsys.readouterr().err
    assert main(["bench", "slam", "--worlds", "generated:1", "--out", str(tmp_path / "b")]) == 2
    assert not (tmp_path / "o").exists() and not (tmp_path / "b").exists()


def test_the_process_exit_code_is_2(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "slam_uav", "worlds", "--describe", str(tmp_path / "no.json")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0 and "does not exist" in res.stderr
