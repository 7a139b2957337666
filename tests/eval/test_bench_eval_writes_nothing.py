"""eval/ returns numbers, rows and table text and writes nothing; viz/figures returns figures.

Every file a sweep writes is bench/'s (slam_uav.bench.files): these checks fail the moment a
module of slam_uav/eval/ (or viz/figures.py) learns to write a file.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest

import slam_uav

PACKAGE = Path(slam_uav.__file__).parent
EVAL_MODULES = sorted((PACKAGE / "eval").glob("*.py"))
NO_WRITE_MODULES = [*EVAL_MODULES, PACKAGE / "viz" / "figures.py"]

WRITING_MODULES = ("slam_uav.io", "shutil", "tempfile", "pickle", "csv")
"""Imports that exist to write files (slam_uav.io is the project's file formats and atomic
writes; the stdlib ``io`` of StringIO is fine)."""
WRITING_CALLS = {
    "open", "write_text", "write_bytes", "savefig", "imsave", "to_csv", "to_parquet",
    "write_table", "save", "savez", "savez_compressed", "savetxt", "tofile", "dump",
    "mkdir", "makedirs", "touch", "unlink", "rename", "atomic_path",
    "atomic_write_text", "atomic_write_bytes", "atomic_write_csv",
}  # fmt: skip
"""Names of calls that write (or move, or delete) files: ``open(...)``, ``path.write_text``,
``fig.savefig``, ``df.to_csv``, ``np.save``, ``json.dump`` (``json.dumps`` is fine)."""


def writing_parts(path: Path) -> list[str]:
    """What in ``path``'s source imports a writing module or calls a writing function."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
        else:
            names = []
        found += [
            f"line {node.lineno}: import {n}"
            for n in names
            if any(n == m or n.startswith(m + ".") for m in WRITING_MODULES)
        ]
        if isinstance(node, ast.Call):
            func = node.func
            name = func.id if isinstance(func, ast.Name) else getattr(func, "attr", None)
            if name in WRITING_CALLS:
                found.append(f"line {node.lineno}: call {name}()")
    return found


def test_the_check_sees_a_writer(tmp_path):
    sample = tmp_path / "writer.py"
    sample.write_text(
        "import json\nfrom slam_uav.io.atomic import atomic_write_text\n"
        "def f(fig, p, rows):\n    fig.savefig(p)\n    open(p, 'w')\n    json.dump(rows, p)\n"
        "    return json.dumps(rows)\n"
    )
    assert len(writing_parts(sample)) == 4


@pytest.mark.parametrize("path", NO_WRITE_MODULES, ids=lambda p: p.name)
def test_module_writes_no_file(path):
    assert writing_parts(path) == [], f"{path.relative_to(PACKAGE)} writes files"


def nav_run(start: int, nav: str) -> dict:
    """A finished mission as bench's nav runner returns it (numbers made up)."""
    return {
        "case": {"world": "small", "nav": nav, "start": start, "seed": 0},
        "results": {
            "completed": start == 0, "reason": "coverage" if start == 0 else "timeout",
            "distance_m": 5.0 + start, "sim_time_s": 20.0, "coverage": 0.9, "collisions": 0,
            "stops": 2, "ate_rmse_m": 0.02, "commit": "abc",
            "stop_events": [{"t": 3.0, "distance_m": 1.0}, {"t": 9.0, "distance_m": 4.0}],
            "coverage_series": [[0.0, 0.1], [10.0, 0.6], [20.0, 0.9]],
            "slam": {"map_precision": 0.99, "map_recall": 0.97}, "nav_stats": {},
        },
        "path_xy": [[0.0, 0.0], [1.0, 0.5], [2.0, 1.0]],
    }  # fmt: skip


def test_rows_tables_and_figures_write_nothing(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from slam_uav.eval import nav_bench
    from slam_uav.viz import figures

    monkeypatch.chdir(tmp_path)
    runs = [nav_run(s, n) for n in ("target", "wall") for s in (0, 1)]
    rows = [nav_bench.row_of(r) for r in runs]
    assert [r["start"] for r in rows] == [0, 1, 0, 1]
    table = nav_bench.table_markdown(rows, "abc")
    assert "| target-based | 1/2 |" in table and "| wall following | 1/2 |" in table
    stops = figures.plot_nav_stops(runs, "small")
    coverage = figures.plot_nav_coverage(runs, "small")
    assert isinstance(stops, Figure) and isinstance(coverage, Figure)
    assert os.listdir(tmp_path) == []
