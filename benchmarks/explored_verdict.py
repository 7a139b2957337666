"""The target planner's explored verdict on the open-room family: the paper's rule vs the
checked one (issue 13 A), with the evaluator's own end switched off (coverage_complete = 1)
so that only the planner ends a run.

    python benchmarks/explored_verdict.py [--seeds 0,1,2,3,4,5,7,9] [--jobs 2] [--out FILE.jsonl]

Plans and starts come from tests/integration/open_rooms.py (rectangles 4-8 m by 4-14 m and
L-shapes from seeds; the start nearest a corner, a wall's middle and the centre). Prints one
JSON line per run (rule, reason, end time, distance, written coverage, map precision,
collisions, map frame, the verdict's counters) and the commit.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from tempfile import mkdtemp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "integration"))

from open_rooms import start_of_kind, write_open_room  # noqa: E402


def fly(job: tuple[str, int, str]) -> dict:
    plan, start, rule = job
    from slam_uav.config import load_config
    from slam_uav.mission import Mission
    from slam_uav.world.world_source import resolve_world

    overrides = ["seed=0", "mission.max_time_s=200", "mission.coverage_complete=1.0"]
    cfg = load_config(None, [*overrides, f"nav.target.explored_rule={rule}"])
    r = Mission(resolve_world(plan), "target", start, cfg).run().results
    stats = r["nav_stats"] or {}
    return {
        "plan": Path(plan).stem, "start": start, "rule": rule, "reason": r["reason"],
        "t": r["sim_time_s"], "distance_m": r["distance_m"], "coverage": r["coverage"],
        "precision": r["slam"]["map_precision"], "collisions": r["collisions"],
        "map_frame": r["map_frame"], "commit": r["commit"],
        **{k: stats.get(k) for k in ("look_arounds", "views", "alignment_excursions")},
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2,3,4,5,7,9")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    folder = Path(mkdtemp(prefix="open_rooms_"))
    jobs = []
    for seed in (int(s) for s in args.seeds.split(",")):
        plan = write_open_room(seed, folder)
        for start in sorted({start_of_kind(plan, k) for k in ("corner", "wall", "centre")}):
            jobs += [(str(plan), start, "paper"), (str(plan), start, "checked")]
    out = args.out.open("w") if args.out else None
    with ProcessPoolExecutor(args.jobs) as pool:
        for row in pool.map(fly, jobs):
            line = json.dumps(row)
            print(line, flush=True)
            if out:
                out.write(line + "\n")
    if out:
        out.close()


if __name__ == "__main__":
    main()
