"""The report of a sweep: its tables, figures and columnar files, from its runs (fresh or stored).

Used by ``slam-uav bench nav|slam`` after a sweep and by ``slam-uav report DIR``, which
rebuilds everything from the result store without running anything. The rows and the table
text come from :mod:`slam_uav.eval`, the figures from :mod:`slam_uav.viz.figures`; the files
are written here, through :mod:`slam_uav.bench.files`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from slam_uav.bench import files


def commits_of(results: list[dict[str, Any]]) -> str | None:
    """The commit(s) the runs were made at, as one label."""
    commits = sorted({str(r["results"].get("commit")) for r in results if r.get("results")})
    return ", ".join(commits) if commits else None


def _write_tables(rows, fields, runs_json, table: str, out: Path) -> None:
    """results.csv, results.parquet, runs.json and table.md."""
    files.write_csv(rows, fields, out / "results.csv")
    files.write_parquet(rows, out / "results.parquet")
    files.write_json(runs_json, out / "runs.json")
    files.write_text(table, out / "table.md")


def nav_report(runs: list[dict[str, Any]], out: Path) -> str:
    """results.csv, results.parquet, table.md, runs.json and per-world figures; the table."""
    from slam_uav.eval.nav_bench import CSV_FIELDS, row_of, table_markdown
    from slam_uav.eval.team_bench import speedup_markdown

    rows = [row_of(r) for r in runs]
    table = table_markdown(rows, commits_of(runs)) + speedup_markdown(rows)
    _write_tables(rows, CSV_FIELDS, runs, table, out)
    singles = [r for r in runs if int(r["case"].get("vehicles", 1)) == 1]
    for world in sorted({r["case"]["world"] for r in singles}):
        _nav_figures(singles, world, out)
    for world in sorted({r["case"]["world"] for r in runs if r not in singles}):
        _team_figures(runs, world, out)
    return table


def _team_figures(runs: list[dict[str, Any]], world: str, out: Path) -> None:
    """WORLD_team_t95.png (T_95 against the team size, per planner) and per team size
    WORLD_teamN_trajectories.png (each vehicle's path in its colour)."""
    from slam_uav.viz.figures import plot_team_t95, plot_team_trajectories
    from slam_uav.world.truth_map import truth_raster
    from slam_uav.world.world_source import resolve_world, world_label

    label = world_label(world)
    files.save_figure(plot_team_t95(runs, world), out / f"{label}_team_t95.png")
    raster = truth_raster(resolve_world(world))
    sizes = {int(r["case"].get("vehicles", 1)) for r in runs if r["case"]["world"] == world}
    for n in sorted(sizes - {1}):
        fig = plot_team_trajectories(
            runs, world, n, raster.occupied, raster.origin_xy_m, raster.resolution_m
        )
        files.save_figure(fig, out / f"{label}_team{n}_trajectories.png")


def _nav_figures(runs: list[dict[str, Any]], world: str, out: Path) -> None:
    """WORLD_trajectories.png, WORLD_stops.png, WORLD_coverage.png and
    WORLD_coverage_distance.png."""
    from slam_uav.viz.figures import (
        plot_nav_coverage,
        plot_nav_coverage_distance,
        plot_nav_stops,
        plot_nav_trajectories,
    )
    from slam_uav.world.truth_map import truth_raster
    from slam_uav.world.world_source import resolve_world, world_label

    raster = truth_raster(resolve_world(world))
    label = world_label(world)  # a world given as a path names its figures by its stem
    trajectories = plot_nav_trajectories(
        runs, world, raster.occupied, raster.origin_xy_m, raster.resolution_m
    )
    files.save_figure(trajectories, out / f"{label}_trajectories.png")
    files.save_figure(plot_nav_stops(runs, world), out / f"{label}_stops.png")
    files.save_figure(plot_nav_coverage(runs, world), out / f"{label}_coverage.png")
    by_distance = plot_nav_coverage_distance(runs, world)
    files.save_figure(by_distance, out / f"{label}_coverage_distance.png")


def slam_report(runs: list[dict[str, Any]], out: Path) -> str:
    """results.csv, results.parquet, table.md, runs.json and position_error.png; the table."""
    from slam_uav.eval.slam_bench import CSV_FIELDS, rows_of, table_markdown
    from slam_uav.viz.figures import plot_slam_errors

    rows = [row for run in runs for row in rows_of(run)]
    table = table_markdown(rows, commits_of(runs))
    without_series = [{"case": r["case"], "results": r["results"]} for r in runs]
    _write_tables(rows, CSV_FIELDS, without_series, table, out)
    files.save_figure(plot_slam_errors(runs), out / "position_error.png")
    return table


def report_of(kind: str, runs: list[dict[str, Any]], out: Path) -> str:
    """The report of a sweep of ``kind`` ("nav" or "slam") written into ``out``; the table."""
    return nav_report(runs, out) if kind == "nav" else slam_report(runs, out)
