"""Outside slam/ an estimator is used through its public outputs only, never its parts: every
attribute read on an estimator-named value (``est``, ``estimator``, ``x.estimator``) in a
module that uses the Estimator is part of its public interface, and its parts are private."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

from slam_uav.config import Config
from slam_uav.slam.estimator import Estimator

ROOT = Path(__file__).resolve().parents[2] / "slam_uav"
ESTIMATOR_NAMES = {"est", "estimator", "_estimator"}


def _public_interface() -> set[str]:
    est = Estimator(Config(), {}, np.zeros(3), np.zeros(3), np.zeros(3))
    names = {n for n in dir(Estimator) if not n.startswith("_")}
    return names | {n for n in vars(est) if not n.startswith("_")}


def _names_an_estimator(node: ast.expr) -> bool:
    if isinstance(node, ast.Name):
        return node.id in ESTIMATOR_NAMES
    return isinstance(node, ast.Attribute) and node.attr in ESTIMATOR_NAMES


def _estimator_reads(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text())
    return [
        (node.lineno, node.attr)
        for node in ast.walk(tree)
        if isinstance(node, ast.Attribute) and _names_an_estimator(node.value)
    ]


def test_parts_of_the_estimator_are_private():
    public = _public_interface()
    for part in ("graph", "log", "mapper", "odometry", "keyframes", "motion", "attitude"):
        assert part not in public, part


def test_no_module_outside_slam_reaches_into_an_estimator():
    public = _public_interface()
    offenders, checked = [], 0
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT)
        text = path.read_text()
        if rel.parts[0] == "slam" or ("Estimator" not in text and ".estimator" not in text):
            continue
        for line, attr in _estimator_reads(path):
            checked += 1
            if attr not in public:
                offenders.append(f"slam_uav/{rel}:{line}: .{attr}")
    assert checked > 10  # the scan does see the callers (mission, eval, api)
    assert not offenders, offenders
