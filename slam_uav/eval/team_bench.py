"""The speed-up table of ``slam-uav bench nav --vehicles 1,2,...`` (rows of :mod:`slam_uav.
eval.nav_bench`).

Per world and planner, one line per team size N: runs, completed, collisions (every kind),
T_95 (mean ± sd over the runs that reached it), the T_95 ratio to one vehicle's from the same
start (median and range over the starts where both reached 95 %: the goal the issue sets is
on this ratio), the total distance, the smallest separation between two vehicles in any run,
the overlap rate and the megabytes the radio carried.
"""

from __future__ import annotations

import io
from collections import defaultdict
from typing import Any

import numpy as np

from slam_uav.eval.nav_bench import mean_sd

NOTE = (
    "T_95 ratio = a team's T_95 over one vehicle's from the same start and seed, median "
    "[lowest, highest] over the starts where both reached 95 % coverage. A team of N flies "
    "from the start and the N - 1 world starts farthest from it. Separation = the smallest "
    "distance between two vehicles' true centres in any run (m). MB = bytes sent over the "
    "radio, mean per run.\n\n"
)


def _planner(row: dict[str, Any]) -> str:
    return str(row["nav"]).split(" x")[0]


def speedup_ratios(rows: list[dict[str, Any]]) -> dict[tuple[str, str, int], list[float]]:
    """(world, planner, N) -> the per-start T_95 ratios to N = 1."""
    single = {
        (r["world"], _planner(r), r["start"], r["seed"]): r["t95_s"]
        for r in rows
        if r.get("vehicles", 1) == 1 and r.get("t95_s") is not None
    }
    out: dict[tuple[str, str, int], list[float]] = defaultdict(list)
    for r in rows:
        n = int(r.get("vehicles", 1))
        base = single.get((r["world"], _planner(r), r["start"], r["seed"]))
        if base and r.get("t95_s") is not None:
            out[(r["world"], _planner(r), n)].append(float(r["t95_s"]) / float(base))
    return out


def speedup_markdown(rows: list[dict[str, Any]]) -> str:
    """The table, or '' when every run flew one vehicle."""
    if all(int(r.get("vehicles", 1)) == 1 for r in rows):
        return ""
    ratios = speedup_ratios(rows)
    out = io.StringIO()
    out.write("## Teams: speed-up against one vehicle\n\n")
    out.write(NOTE)
    out.write(
        "| world | planner | N | runs | completed | collisions | T_95 s | T_95 ratio |"
        " distance m | min separation m | overlap | MB sent |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    groups: dict[tuple[str, str, int], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        groups[(r["world"], _planner(r), int(r.get("vehicles", 1)))].append(r)
    for (world, planner, n), gr in sorted(groups.items()):
        t95 = [r["t95_s"] for r in gr if r.get("t95_s") is not None]
        rat = ratios.get((world, planner, n), [])
        ratio = f"{np.median(rat):.2f} [{min(rat):.2f}, {max(rat):.2f}]" if rat and n > 1 else "–"
        seps = [r["min_separation_m"] for r in gr if r.get("min_separation_m") is not None]
        mb = [r["comms_bytes_sent"] / 1e6 for r in gr if r.get("comms_bytes_sent") is not None]
        overlap = [r["overlap_rate"] for r in gr if r.get("overlap_rate") is not None]
        sep = f"{min(seps):.2f}" if seps else "–"
        team_cols = f"{mean_sd(overlap, 2)} | {mean_sd(mb, 1)}" if n > 1 else "– | –"
        completed = sum(bool(r["completed"]) for r in gr)
        collisions = sum(int(r.get("collisions") or 0) for r in gr)
        out.write(
            f"| {world} | {planner} | {n} | {len(gr)} | {completed} | {collisions} |"
            f" {mean_sd(t95)} ({len(t95)}/{len(gr)}) | {ratio} |"
            f" {mean_sd([r['distance_m'] for r in gr])} | {sep} | {team_cols} |\n"
        )
    out.write("\n")
    return out.getvalue()
