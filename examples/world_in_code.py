"""A world written in code and flown headless (README: "Scenario scripts"). From anywhere::

    python examples/world_in_code.py                  # 60 s of sim, outputs in runs/
    python examples/world_in_code.py --max-time 300 --nav explore --out /tmp/two_rooms

Two 5 m x 4 m rooms side by side, a 1.2 m door in the wall between them and a person standing
in the second room. :func:`slam_uav.build_world` places the 10 start poses and the UWB anchors
as the importers do; :func:`slam_uav.run_mission` flies it as ``slam-uav run`` would.
"""

from __future__ import annotations

import argparse
import sys

import slam_uav
from slam_uav.errors import UserError
from slam_uav.world.world_spec import Door, Obstacle, Wall, WorldSpec


def two_rooms() -> WorldSpec:
    """The world of this example, built from its walls (centre lines, m) and one obstacle."""
    walls = [
        Wall(start=(0.0, 0.0), end=(10.0, 0.0)),
        Wall(start=(10.0, 0.0), end=(10.0, 4.0)),
        Wall(start=(10.0, 4.0), end=(0.0, 4.0)),
        Wall(start=(0.0, 4.0), end=(0.0, 0.0)),
        Wall(start=(5.0, 0.0), end=(5.0, 4.0), doors=[Door(center_m=2.0, width_m=1.2)]),
    ]
    person = Obstacle(name="person_0", kind="person", position=(7.5, 1.0))
    return slam_uav.build_world(
        "two_rooms", walls, [person], description="two rooms and a door, written in code"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nav", default="target", help="planner (default: target)")
    parser.add_argument("--start", type=int, default=0, help="start pose index 0-9")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-time", type=float, default=60.0, help="sim-time limit, s")
    parser.add_argument("--out", default=None, help="output folder [runs/two_rooms-NAV-...]")
    args = parser.parse_args(argv)
    try:
        world = two_rooms()
        print(f"world {world.name}: {len(world.walls)} walls, {len(world.anchors)} anchors")
        run = slam_uav.run_mission(
            world, args.nav, args.start, args.seed, max_time_s=args.max_time, out_dir=args.out
        )
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for key in ("nav", "reason", "completed", "sim_time_s", "coverage", "distance_m",
                "collisions", "ate_rmse_m"):  # fmt: skip
        print(f"{key:>12}: {run[key]}")
    print(f"wrote {run.results_json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
