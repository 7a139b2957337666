"""Tables, figures and the columnar file of a sweep, from its results (fresh or stored).

Used by ``slam-uav bench nav|slam`` after a sweep and by ``slam-uav report DIR``, which
rebuilds everything from the result store without running anything.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from slam_uav.io.atomic import atomic_path, atomic_write_text


def commits_of(results: list[dict[str, Any]]) -> str | None:
    """The commit(s) the runs were made at, as one label."""
    commits = sorted({str(r["results"].get("commit")) for r in results if r.get("results")})
    return ", ".join(commits) if commits else None


def write_parquet(rows: list[dict[str, Any]], path: Path) -> None:
    """``rows`` (flat dicts) as one Parquet table, written atomically (pandas/polars read it)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def nav_report(runs: list[dict[str, Any]], out: Path) -> str:
    """results.csv, results.parquet, table.md, runs.json and per-world figures; the table."""
    from slam_uav.eval.nav_bench import row_of, table_markdown, write_csv, write_runs_json
    from slam_uav.viz.figures import plot_nav_coverage, plot_nav_stops, plot_nav_trajectories
    from slam_uav.world.truth_map import truth_raster
    from slam_uav.world.world_source import resolve_world, world_label

    rows = [row_of(r) for r in runs]
    write_csv(rows, out / "results.csv")
    write_parquet(rows, out / "results.parquet")
    write_runs_json(runs, out / "runs.json")
    table = table_markdown(rows, commits_of(runs))
    atomic_write_text(out / "table.md", table)
    for world in sorted({r["case"]["world"] for r in runs}):
        raster = truth_raster(resolve_world(world))
        label = world_label(world)  # a world given as a path names its figures by its stem
        plot_nav_trajectories(
            runs, world, raster.occupied, raster.origin_xy_m, raster.resolution_m,
            out / f"{label}_trajectories.png",
        )  # fmt: skip
        plot_nav_stops(runs, world, out / f"{label}_stops.png")
        plot_nav_coverage(runs, world, out / f"{label}_coverage.png")
    return table


def slam_report(runs: list[dict[str, Any]], out: Path) -> str:
    """results.csv, results.parquet, table.md, runs.json and position_error.png; the table."""
    from slam_uav.eval.slam_bench import rows_of, table_markdown, write_csv, write_runs_json
    from slam_uav.viz.figures import plot_slam_errors

    rows = [row for run in runs for row in rows_of(run)]
    write_csv(rows, out / "results.csv")
    write_parquet(rows, out / "results.parquet")
    write_runs_json(runs, out / "runs.json")
    table = table_markdown(rows, commits_of(runs))
    atomic_write_text(out / "table.md", table)
    plot_slam_errors(runs, out / "position_error.png")
    return table
