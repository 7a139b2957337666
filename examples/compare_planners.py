"""Two planners compared on three generated worlds, headless, with a printed table (README:
"Scenario scripts"). From anywhere::

    python examples/compare_planners.py                      # 60 s of sim per run
    python examples/compare_planners.py --max-time 600 --planners target,wall --seeds 3,4,5

The worlds are those of ``slam-uav bench nav --worlds generated:3`` (120 m², 4 obstacles,
seeds 0-2); each planner flies each world from start 0 with the same seed. For many runs,
resumable and in parallel, use ``slam-uav bench nav``; this script shows the Python API.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import slam_uav
from slam_uav.errors import UserError

COLUMNS = ("coverage", "distance_m", "collisions", "ate_rmse_m", "reason")


def fmt(value: object) -> str:
    if value is None:
        return "-"
    return f"{value:.3f}" if isinstance(value, float) else str(value)


def table(rows: list[dict[str, object]]) -> str:
    """A Markdown table of ``rows`` (world, planner and :data:`COLUMNS`)."""
    head = ("world", "planner", *COLUMNS)
    cells = [[fmt(r[k]) for k in head] for r in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(head)]

    def line(xs: list[str] | tuple[str, ...]) -> str:
        return "| " + " | ".join(x.ljust(w) for x, w in zip(xs, widths, strict=True)) + " |"

    return "\n".join([line(head), line(["-" * w for w in widths]), *map(line, cells)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planners", default="target,explore", help="comma-separated navs")
    parser.add_argument("--seeds", default="0,1,2", help="seeds of the generated worlds")
    parser.add_argument("--max-time", type=float, default=60.0, help="sim-time limit per run, s")
    parser.add_argument("--out", type=Path, default=Path("runs/compare_planners"))
    args = parser.parse_args(argv)
    planners = [p.strip() for p in args.planners.split(",") if p.strip()]
    rows: list[dict[str, object]] = []
    try:
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
        for seed in seeds:
            world = slam_uav.generate_world(seed)
            for nav in planners:
                run = slam_uav.run_mission(
                    world, nav, max_time_s=args.max_time, out_dir=args.out / f"{world.name}-{nav}"
                )
                rows.append({"world": world.name, "planner": nav, **run.results})
                print(f"{world.name} {nav}: coverage {fmt(run['coverage'])}", file=sys.stderr)
    except (UserError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(table(rows))
    for nav in planners:
        cov = [r["coverage"] for r in rows if r["planner"] == nav and r["coverage"] is not None]
        mean = sum(cov) / len(cov) if cov else None  # type: ignore[arg-type]
        print(f"{nav}: mean coverage {fmt(mean)} over {len(cov)} worlds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
