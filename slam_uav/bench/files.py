"""Every file a sweep writes, written atomically (a reader never sees half a file).

The names are an interface (DESIGN.md, "CLI and outputs"): ``results.csv``,
``results.parquet``, ``runs.json``, ``table.md``, the PNG figures and the sweep manifest
``sweep-KIND.json`` beside the result store (which writes its own records,
:mod:`slam_uav.bench.store`). The contents come from :mod:`slam_uav.eval` (rows, table text)
and :mod:`slam_uav.viz.figures` (matplotlib figures), which write nothing themselves.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from slam_uav.io.atomic import atomic_path, atomic_write_csv, atomic_write_text

FIGURE_DPI = 110
"""Resolution of the PNG figures."""


def write_csv(rows: list[dict[str, Any]], fields: list[str], path: Path) -> None:
    """``rows`` as CSV with header ``fields`` (missing keys empty, extra keys dropped)."""
    atomic_write_csv(path, rows, fields)


def write_parquet(rows: list[dict[str, Any]], path: Path) -> None:
    """``rows`` (flat dicts) as one Parquet table (pandas/polars read it)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def write_json(value: Any, path: Path) -> None:
    """``value`` as one line of JSON (no trailing newline: runs.json as it always was)."""
    atomic_write_text(path, json.dumps(value))


def write_text(text: str, path: Path) -> None:
    """``text`` as it is (table.md)."""
    atomic_write_text(path, text)


def save_figure(fig: Any, path: Path) -> None:
    """A matplotlib figure as a PNG, then closed (its memory freed)."""
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=FIGURE_DPI, format="png")
    plt.close(fig)


def manifest_path(folder: Path, kind: str | None) -> Path:
    """Where the manifest of the last sweep of ``kind`` in ``folder`` lives."""
    return Path(folder) / f"sweep-{kind}.json"


def write_manifest(folder: Path, kind: str | None, keys: list[str]) -> None:
    """The store keys of the last sweep of ``kind`` (what ``slam-uav report`` rebuilds from)."""
    atomic_write_text(manifest_path(folder, kind), json.dumps({"kind": kind, "keys": keys}) + "\n")
