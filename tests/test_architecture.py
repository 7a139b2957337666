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
