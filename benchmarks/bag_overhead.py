"""What a ROS 2 bag costs a run: size and write time of ``slam-uav run --bag`` (issue 17).

    python benchmarks/bag_overhead.py [--world small] [--nav target] [--time 60] [--repeats 2]

Flies the mission ``repeats`` times without a bag and as often with one (alternating, so a
load that changes during the runs hits both), and once more with an uncompressed bag. Prints
the wall times, the hook's own write time (perf_counter around every write, close included),
the bag's size and message counts, the load average and the commit. The hook's write time is
the figure to quote on a loaded machine; the wall-time difference is noisier.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path


def fly(world: str, nav: str, sim_time_s: float, bag: Path | None, compress: bool = True):
    from slam_uav.config import load_config
    from slam_uav.mission import Mission
    from slam_uav.mission.bag_hook import BagHook
    from slam_uav.world.world_source import resolve_world

    cfg = load_config(None, ["seed=0", f"mission.max_time_s={sim_time_s}"])
    mission = Mission(resolve_world(world), nav, 0, cfg)
    hook = None
    if bag is not None:
        hook = BagHook(bag, compress=compress)
        mission.hooks.append(hook)
    t0 = time.perf_counter()
    if hook is None:
        results = mission.run().results
    else:
        with hook:
            results = mission.run().results
    wall = time.perf_counter() - t0
    return results, wall, (hook.write_s if hook else 0.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--world", default="small")
    ap.add_argument("--nav", default="target")
    ap.add_argument("--time", type=float, default=60.0, help="sim seconds")
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    from slam_uav.io.ros2_bag import Ros2BagReader

    tmp = Path(tempfile.mkdtemp())
    rows = []
    for i in range(args.repeats):
        _, plain, _ = fly(args.world, args.nav, args.time, None)
        bag = tmp / f"run{i}.mcap"
        results, wall, write_s = fly(args.world, args.nav, args.time, bag)
        rows.append(
            {
                "wall_plain_s": round(plain, 2),
                "wall_bag_s": round(wall, 2),
                "hook_write_s": round(write_s, 3),
                "bag_bytes": bag.stat().st_size,
            }
        )
    raw = tmp / "raw.mcap"
    _, _, raw_write_s = fly(args.world, args.nav, args.time, raw, compress=False)
    with Ros2BagReader(tmp / "run0.mcap") as r:
        counts = {k: v[1] for k, v in r.topics().items()}
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"],
        capture_output=True,
        text=True,
        cwd=Path(__file__).parent,
    ).stdout.strip()
    print(json.dumps({
        "world": args.world, "nav": args.nav, "sim_time_s": results["sim_time_s"],
        "runs": rows, "uncompressed_bytes": raw.stat().st_size,
        "uncompressed_hook_write_s": round(raw_write_s, 3), "messages": counts,
        "loadavg_1m": os.getloadavg()[0], "cpus": os.cpu_count(), "commit": commit,
    }, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()
