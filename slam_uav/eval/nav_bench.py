"""Tables for ``slam-uav bench nav`` (the runner is :func:`slam_uav.bench.runs.run_nav`).

One row per mission: world, algorithm, start, seed and what results.json measured, with the
exploration metrics of :mod:`slam_uav.eval.exploration` (T_90, T_95, coverage per metre and per
second, replans and replan time) in the last columns. The Markdown table gives, per world and
algorithm, the completion rate, mean ± sample standard deviation of distance (true path, m) and
time (sim s) over the runs, coverage, collisions, stops and ATE, beside the paper's own Tables
1 and 2 (Oral, Turgut, Arikan 2020: means and standard deviations over ten start positions in
Gazebo), then T_90 and T_95 (mean ± sd over the runs that reached 90 / 95 % coverage, and how
many did), the final coverage per metre flown and per second (in %), replans and the replan
time.

Rows and table text only: the files are written by :mod:`slam_uav.bench.files`.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np

from slam_uav.eval.exploration import EXPLORATION_KEYS, exploration_of_results

NAV_LABELS = {"target": "target-based", "wall": "wall following", "explore": "exploration"}
NAV_ORDER = tuple(NAV_LABELS)
"""Algorithms in table order."""

PAPER: dict[tuple[str, str], dict[str, float]] = {
    ("map1", "explore"): {"d": 38.0, "d_sd": 7.8, "t": 253.0, "t_sd": 52.0},
    ("map1", "target"): {"d": 36.0, "d_sd": 5.9, "t": 247.0, "t_sd": 40.0},
    ("map1", "wall"): {"d": 45.0, "d_sd": 8.2, "t": 312.0, "t_sd": 57.0},
    ("map2", "target"): {"d": 103.0, "d_sd": 14.1, "t": 812.0, "t_sd": 110.0},
    ("map2", "wall"): {"d": 182.0, "d_sd": 6.68, "t": 1393.0, "t_sd": 51.0},
}
"""The paper's Table 1 (Map 1) and Table 2 (Map 2); exploration failed on Map 2 there."""

CSV_FIELDS = [
    "world",
    "nav",
    "start",
    "seed",
    "completed",
    "reason",
    "distance_m",
    "sim_time_s",
    "coverage",
    "collisions",
    "stops",
    "ate_rmse_m",
    "map_precision",
    "map_recall",
    "safety_interventions",
    "min_obstacle_distance_m",
    "plan_ms_median",
    "wall_time_s",
    "real_time_factor",
    *EXPLORATION_KEYS,
    "vehicles",
    "min_separation_m",
    "overlap_rate",
    "comms_bytes_sent",
    "comms_messages_dropped",
]
"""The CSV columns: existing ones keep their place, new ones are appended (readers go by name)."""


def row_of(run: dict[str, Any]) -> dict[str, Any]:
    """The CSV row of one mission."""
    case, res = run["case"], run["results"]
    slam = res.get("slam") or {}
    stats = res.get("nav_stats") or {}
    row = {**case, **{k: res.get(k) for k in CSV_FIELDS if k in res}}
    row["map_precision"] = slam.get("map_precision", res.get("map_precision"))
    row["map_recall"] = slam.get("map_recall", res.get("map_recall"))
    vehicles = int(case.get("vehicles", 1))
    row["vehicles"] = vehicles
    if vehicles > 1:  # a team: its own line in the tables, beside the single vehicle's
        row["nav"] = f"{case['nav']} x{vehicles}"
        comms = res.get("comms") or {}
        row["comms_bytes_sent"] = comms.get("bytes_sent")
        row["comms_messages_dropped"] = comms.get("messages_dropped")
    for key in ("safety_interventions", "min_obstacle_distance_m", "plan_ms_median"):
        row[key] = stats.get(key)
    row.update(exploration_of_results(res))
    return row


def mean_sd(values: list[float], digits: int = 1) -> str:
    vals = [float(v) for v in values if v is not None and np.isfinite(v)]
    if not vals:
        return "n/a"
    if len(vals) == 1:
        return f"{vals[0]:.{digits}f}"
    return f"{np.mean(vals):.{digits}f} ± {np.std(vals, ddof=1):.{digits}f}"


TABLE_NOTE = (
    "Distance = true path length (m), time = sim s to the end of the run; mean ± sample "
    "std over all runs of that algorithm (completed or not). Paper: Tables 1-2 of Oral et "
    "al. (2020), mean ± std over 10 starts. T_90 / T_95 = sim s until the live map first "
    "covered 90 / 95 % of the reachable free area (sampled every mission.coverage_period_s): "
    "mean ± std over the runs that reached it, (reached/runs) after it. Coverage %/m and "
    "%/s: the final coverage per metre flown and per second of the run, in %. Replans: mean "
    "± std over the runs; replan ms = median over the runs of each run's median / 95th "
    "percentile replan time; – for a planner that does not replan.\n\n"
)


def table_markdown(rows: list[dict[str, Any]], commit: str | None) -> str:
    """Per world: one line per algorithm, ours beside the paper's."""
    out = io.StringIO()
    out.write(f"# Navigation benchmark (commit {commit})\n\n")
    out.write(TABLE_NOTE)
    if len({r["world"] for r in rows}) > 1:
        out.write(summary_markdown(rows))
    for world in sorted({r["world"] for r in rows}):
        wr = [r for r in rows if r["world"] == world]
        starts = sorted({r["start"] for r in wr})
        seeds = sorted({r["seed"] for r in wr})
        out.write(
            f"## {world} (starts {', '.join(map(str, starts))}; "
            f"seeds {', '.join(map(str, seeds))})\n\n"
        )
        out.write(
            "| algorithm | completed | distance m | time s | paper distance m | paper time s |"
            " final coverage | collisions | stops | ATE m | how runs ended | T_90 s | T_95 s |"
            " coverage %/m | coverage %/s | replans | replan ms median / p95 |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
        )
        for nav, nr in _by_algorithm(wr):
            out.write(_algorithm_line(world, nav, nr))
        target = [r["distance_m"] for r in wr if r["nav"] == "target"]
        wall = [r["distance_m"] for r in wr if r["nav"] == "wall"]
        if target and wall:
            out.write(
                f"\nTarget-based / wall-following mean distance: "
                f"{np.mean(target) / np.mean(wall):.2f}\n"
            )
        out.write("\n")
    return out.getvalue()


def _algorithm_line(world: str, nav: str, nr: list[dict[str, Any]]) -> str:
    """The table line of one algorithm's runs ``nr`` on ``world``."""
    paper = PAPER.get((world, nav))
    pd = (
        f"{paper['d']:g} ± {paper['d_sd']:g}"
        if paper
        else "failed"
        if world == "map2" and nav == "explore"
        else "–"
    )
    pt = f"{paper['t']:g} ± {paper['t_sd']:g}" if paper else pd if pd == "failed" else "–"
    done = sum(bool(r["completed"]) for r in nr)
    reasons: dict[str, int] = {}
    for r in nr:
        reasons[str(r["reason"])] = reasons.get(str(r["reason"]), 0) + 1
    ended = ", ".join(f"{k} {v}" for k, v in sorted(reasons.items()))
    return (
        f"| {NAV_LABELS.get(nav, nav)} | {done}/{len(nr)} | "
        f"{mean_sd([r['distance_m'] for r in nr])} | "
        f"{mean_sd([r['sim_time_s'] for r in nr])} | {pd} | {pt} | "
        f"{mean_sd([r['coverage'] for r in nr], 3)} | "
        f"{sum(int(r['collisions'] or 0) for r in nr)} | "
        f"{mean_sd([r['stops'] for r in nr])} | "
        f"{mean_sd([r['ate_rmse_m'] for r in nr], 3)} | {ended} | "
        f"{_reached(nr, 't90_s')} | {_reached(nr, 't95_s')} | "
        f"{_percent(nr, 'coverage_per_m')} | {_percent(nr, 'coverage_per_s')} | "
        f"{_replans(nr)} | {_replan_ms(nr)} |\n"
    )


def _reached(rows: list[dict[str, Any]], key: str) -> str:
    """Mean ± sd of ``key`` (a time to coverage) over the runs that reached it, and how many."""
    times = [r.get(key) for r in rows if r.get(key) is not None]
    text = mean_sd(times) if times else "–"
    return f"{text} ({len(times)}/{len(rows)})"


def _percent(rows: list[dict[str, Any]], key: str) -> str:
    """Mean ± sd of a coverage rate ``key`` (fraction per m or per s) in percent."""
    values = [100.0 * r[key] for r in rows if r.get(key) is not None]
    return mean_sd(values, 2) if values else "–"


def _replans(rows: list[dict[str, Any]]) -> str:
    """Mean ± sd of the replans over the runs; – when no run reports them."""
    counts = [r.get("replans") for r in rows if r.get("replans") is not None]
    return mean_sd(counts) if counts else "–"


def _replan_ms(rows: list[dict[str, Any]]) -> str:
    """Median over the runs of each run's median and of each run's 95th-percentile replan time."""
    parts = []
    for key in ("replan_ms_median", "replan_ms_p95"):
        vals = [float(r[key]) for r in rows if r.get(key) is not None]
        parts.append(f"{np.median(vals):.1f}" if vals else "–")
    return "–" if parts == ["–", "–"] else " / ".join(parts)


def _by_algorithm(rows: list[dict[str, Any]]) -> list[tuple[str, list[dict[str, Any]]]]:
    """The rows grouped by algorithm, in the tables' order (algorithms without rows left out);
    planners the paper does not have (``tsp``, ``explore_lite``, plug-ins) follow by name."""
    others = sorted({str(r["nav"]) for r in rows} - set(NAV_ORDER))
    groups = [(nav, [r for r in rows if r["nav"] == nav]) for nav in (*NAV_ORDER, *others)]
    return [(nav, nr) for nav, nr in groups if nr]


def _spread(values: list[float], digits: int = 0) -> str:
    vals = [float(v) for v in values if v is not None and np.isfinite(v)]
    if not vals:
        return "n/a"
    p10, med, p90 = np.percentile(vals, [10, 50, 90])
    return f"{med:.{digits}f} [{p10:.{digits}f}, {p90:.{digits}f}]"


def summary_markdown(rows: list[dict[str, Any]]) -> str:
    """Across all worlds, per algorithm: completion rate, collisions, and the distance, time
    and coverage distributions (median [10th, 90th percentile]) over the runs."""
    worlds = sorted({r["world"] for r in rows})
    out = io.StringIO()
    out.write(f"## All {len(worlds)} worlds\n\n")
    out.write(
        "| algorithm | worlds | runs | completed | runs with collisions | collisions |"
        " distance m | time s | final coverage |\n|---|---|---|---|---|---|---|---|---|\n"
    )
    for nav, nr in _by_algorithm(rows):
        done = sum(bool(r["completed"]) for r in nr)
        hit = sum(int(r["collisions"] or 0) > 0 for r in nr)
        out.write(
            f"| {NAV_LABELS.get(nav, nav)} | {len({r['world'] for r in nr})} | {len(nr)} | "
            f"{done}/{len(nr)} ({100.0 * done / len(nr):.0f} %) | {hit} | "
            f"{sum(int(r['collisions'] or 0) for r in nr)} | "
            f"{_spread([r['distance_m'] for r in nr])} | "
            f"{_spread([r['sim_time_s'] for r in nr])} | "
            f"{_spread([r['coverage'] for r in nr], 3)} |\n"
        )
    out.write("\nDistributions: median [10th, 90th percentile] over the runs.\n\n")
    return out.getvalue()
