"""Totals of one or more `bench nav` result stores: the soak's figures (issue 18 item 5).

    python benchmarks/soak_totals.py runs/soak_a runs/soak_b [...]

Each argument is a sweep's ``--out`` folder (its ``store/``) or a store itself. Prints, per
folder and over all of them: records, failed runs, collisions, end reasons, the runs that did
not complete, fused ATE (median / p95 / max, m, and the run of the max), sim time and distance
(median / max), the nearest approach to an obstacle (m), and the commits the runs were made at.
Reads what ``slam-uav report`` reads (:func:`~slam_uav.bench.folder.stored_runs`): the
checksummed records of the folder's last sweeps (corrupt files are counted, not read).
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from slam_uav.bench.folder import stored_runs
from slam_uav.bench.report import commits_of
from slam_uav.errors import UserError


def load(folder: Path) -> tuple[list[dict], int, int]:
    """``(results, failed runs, corrupt files)`` of the last sweeps stored in ``folder`` (a
    sweep's ``--out`` folder, or its ``store/``)."""
    if folder.name == "store" and not (folder / "store").is_dir():
        folder = folder.parent
    if not (folder / "store" / "records").is_dir():
        print(f"error: no result store in {folder}", file=sys.stderr)
        raise SystemExit(2)
    try:
        stored = stored_runs(folder)
    except UserError as exc:  # an unreadable sweep manifest
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    runs = [run for kind in stored.by_kind.values() for run in kind]
    return [run["results"] for run in runs], stored.failed, stored.corrupt


def summary(label: str, results: list[dict], failed: int, corrupt: int) -> list[str]:
    """Lines of the totals of ``results`` (each a run's results.json)."""
    starts = dict(sorted(Counter(r["start"] for r in results).items()))
    lines = [
        f"{label}: {len(results) + failed} records, {failed} failed, {corrupt} corrupt, "
        f"{sum(int(r['collisions']) for r in results)} collisions, "
        f"{sum(bool(r['completed']) for r in results)} completed; reasons "
        f"{dict(Counter(r['reason'] for r in results))}; "
        f"{len({r['world'] for r in results})} worlds, starts {starts}"
    ]
    if not results:
        return lines
    for r in results:
        if not r["completed"]:
            lines.append(
                f"  not completed: {r['world']} start {r['start']}: {r['reason']} at "
                f"{r['sim_time_s']:g} s, coverage {r['coverage']:.3f}"
            )
    with_ate = [r for r in results if (r.get("slam") or {}).get("ate_fused_m") is not None]
    if with_ate:
        ate = np.array([r["slam"]["ate_fused_m"] for r in with_ate])
        worst = with_ate[int(ate.argmax())]
        lines.append(
            f"  fused ATE median {np.median(ate):.3f} p95 {np.percentile(ate, 95):.3f} max "
            f"{ate.max():.3f} m ({worst['world']} start {worst['start']})"
        )
    sim = np.array([r["sim_time_s"] for r in results])
    dist = np.array([r["distance_m"] for r in results])
    nearest = min(r["nav_stats"].get("min_obstacle_distance_m", np.inf) for r in results)
    lines.append(
        f"  sim time median {np.median(sim):.0f} max {sim.max():.0f} s; distance median "
        f"{np.median(dist):.1f} max {dist.max():.1f} m; nearest obstacle {nearest:.3f} m; "
        f"commits {commits_of([{'results': r} for r in results])}"
    )
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path, help="sweep --out folders or stores")
    args = ap.parse_args(argv)
    every: tuple[list, int, int] = ([], 0, 0)
    for folder in args.folders:
        results, failed, corrupt = load(folder)
        print("\n".join(summary(str(folder), results, failed, corrupt)))
        every = (every[0] + results, every[1] + failed, every[2] + corrupt)
    if len(args.folders) > 1:
        print("\n".join(summary("all", *every)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
