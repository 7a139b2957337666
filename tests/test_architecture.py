"""The layering of DESIGN.md (import-linter contracts in pyproject.toml) and a clean ruff."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool(name: str) -> list[str]:
    exe = shutil.which(name) or str(Path(sys.executable).parent / name)
    if not Path(exe).exists():
        pytest.fail(f"{name} is not installed; install the test extra: pip install -e '.[test]'")
    return [exe]


def test_import_contracts_hold():
    out = subprocess.run(
        [*_tool("lint-imports"), "--no-cache"], cwd=ROOT, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "broken" not in out.stdout.split("Contracts:")[-1].lower() or "0 broken" in out.stdout


def test_ruff_is_clean():
    out = subprocess.run(
        [*_tool("ruff"), "check", "slam_uav", "tests", "tools", "benchmarks", "examples"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_estimation_and_planning_never_mention_ground_truth():
    """Ground truth reaches eval and the recording only: no slam/nav module names it."""
    offenders = []
    for pkg in ("slam", "nav"):
        for path in (ROOT / "slam_uav" / pkg).rglob("*.py"):
            text = path.read_text()
            for word in ("GroundTruth", "ground_truth", "truth_map", "StepOutput"):
                if word in text:
                    offenders.append(f"{path.relative_to(ROOT)}: {word}")
    assert not offenders, offenders


MAX_FUNCTION_LINES = 60
MAX_LOOP_LINES = 40


def _functions(path: Path):
    import ast

    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield node.name, node.lineno, node.end_lineno - node.lineno + 1


def test_every_function_reads_in_one_screen():
    """No function of the package is longer than 60 lines (docstring included)."""
    too_long = [
        f"{path.relative_to(ROOT)}:{line} {name} ({n} lines)"
        for path in sorted((ROOT / "slam_uav").rglob("*.py"))
        for name, line, n in _functions(path)
        if n > MAX_FUNCTION_LINES
    ]
    assert not too_long, "\n".join(too_long)


def test_the_mission_loop_reads_in_one_screen():
    """The environment loop (sense, evaluate, navigate, control, hooks) stays small: what a
    step does lives in the parts."""
    for module in ("mission.py", "team_mission.py"):
        sizes = {name: n for name, _, n in _functions(ROOT / "slam_uav" / "mission" / module)}
        assert sizes["step"] <= MAX_LOOP_LINES, module  # Episode.step / TeamEpisode.step
