"""Regenerate every ``worlds/<name>.urdf`` from ``worlds/<name>.yaml``, and the vehicle's
``worlds/quadrotor.urdf`` from ``slam_uav/sim/airframe.py``.

    python tools/build_worlds.py          # write the URDF files
    python tools/build_worlds.py --check  # exit 1 listing stale or missing URDF files
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from slam_uav.errors import UserError
from slam_uav.sim.airframe import quadrotor_urdf_text
from slam_uav.world.world_spec import load_world_spec
from slam_uav.world.world_urdf import world_urdf_files

WORLDS = Path(__file__).resolve().parent.parent / "worlds"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report stale files")
    parser.add_argument("--worlds-dir", type=Path, default=WORLDS)
    args = parser.parse_args(argv)
    stale: list[Path] = []
    targets: list[tuple[Path, str]] = [(args.worlds_dir / "quadrotor.urdf", quadrotor_urdf_text())]
    for spec_path in sorted(args.worlds_dir.glob("*.yaml")):
        try:
            urdf_text, meshes = world_urdf_files(load_world_spec(spec_path))
            # a large world's wall meshes first (none for the shipped worlds), then its URDF
            targets += [(args.worlds_dir / name, obj) for name, obj in meshes.items()]
            targets.append((spec_path.with_suffix(".urdf"), urdf_text))
        except UserError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    for urdf, text in targets:
        if urdf.is_file() and urdf.read_text() == text:
            continue
        if args.check:
            stale.append(urdf)
        else:
            urdf.write_text(text)
            print(f"wrote {urdf}")
    for path in stale:
        print(f"stale: {path}")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
