"""Place UWB anchors so (nearly) every reachable point sees >= 4 of them in line of sight.

    python tools/place_anchors.py map1 map2           # print coverage before / after
    python tools/place_anchors.py map1 map2 --write   # also rewrite the specs' anchors: block

For each world, the spec's current anchors are kept (ids unchanged) and wall-mounted anchors are
added greedily by :func:`slam_uav.world.anchor_placement.place_anchors` on a 0.5 m grid of the
free space reachable from start 0, tag at 1.05 m. ``--write`` replaces only the ``anchors:``
block of ``worlds/<name>.yaml`` (ids 0..K-1); every other byte of the file stays as it is.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from slam_uav.errors import UserError
from slam_uav.world.anchor_placement import Coverage, coverage, place_anchors
from slam_uav.world.world_spec import load_world_spec

WORLDS = Path(__file__).resolve().parent.parent / "worlds"


def _fmt(v: float, ndigits: int) -> str:
    return repr(float(round(v, ndigits)))


def anchors_block(anchors: Sequence[Sequence[float]]) -> list[str]:
    """YAML lines of an ``anchors:`` block: ids 0..K-1, x and y to the mm, z to the cm."""
    lines = ["anchors:\n"]
    for i, (x, y, z) in enumerate(anchors):
        pos = f"[{_fmt(x, 3)}, {_fmt(y, 3)}, {_fmt(z, 2)}]"
        lines.append(f"  - {{id: {i}, position: {pos}}}\n")
    return lines


def replace_anchors_block(text: str, anchors: Sequence[Sequence[float]]) -> str:
    """``text`` (a world spec) with its top-level ``anchors:`` block replaced, nothing else.

    The block runs from the ``anchors:`` line over the following indented, blank or comment
    lines up to the next top-level key; trailing blank and comment lines stay where they are.
    """
    lines = text.splitlines(keepends=True)
    starts = [i for i, ln in enumerate(lines) if ln.startswith("anchors:")]
    if len(starts) != 1:
        raise UserError("spec must hold exactly one top-level 'anchors:' line")
    i0 = starts[0]
    end = i0 + 1
    last = i0 + 1
    while end < len(lines) and (lines[end][:1] in (" ", "\t", "\n", "#") or not lines[end]):
        if lines[end].strip() and not lines[end].lstrip().startswith("#"):
            last = end + 1
        end += 1
    return "".join([*lines[:i0], *anchors_block(anchors), *lines[last:]])


def _row(name: str, label: str, c: Coverage) -> str:
    return (
        f"{name:<6} {label:<6} {c.anchors:>7} {c.samples:>7} {c.frac_ge3:>8.1%} "
        f"{c.frac_ge4:>8.1%} {c.hdop_median:>8.2f} {c.hdop_p95:>8.2f}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("worlds", nargs="+", help="world names, e.g. map1 map2")
    parser.add_argument("--write", action="store_true", help="rewrite worlds/<name>.yaml")
    parser.add_argument("--worlds-dir", type=Path, default=WORLDS)
    parser.add_argument("--min-los", type=int, default=4)
    parser.add_argument("--target-fraction", type=float, default=0.95)
    parser.add_argument("--max-anchors", type=int, default=50)
    args = parser.parse_args(argv)
    print(
        f"{'world':<6} {'':<6} {'anchors':>7} {'samples':>7} {'>=3 LOS':>8} {'>=4 LOS':>8} "
        f"{'HDOP med':>8} {'HDOP p95':>8}"
    )
    for name in args.worlds:
        path = args.worlds_dir / f"{name}.yaml"
        try:
            spec = load_world_spec(path)
        except UserError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        before = [a.position for a in sorted(spec.anchors, key=lambda a: a.id)]
        print(_row(name, "before", coverage(spec, np.array(before))))
        after = place_anchors(
            spec,
            min_los=args.min_los,
            target_fraction=args.target_fraction,
            existing=before,
            max_anchors=args.max_anchors,
        )
        if args.write:
            path.write_text(replace_anchors_block(path.read_text(), after))
            spec = load_world_spec(path)
            after = [a.position for a in spec.anchors]
        print(_row(name, "after", coverage(spec, np.array(after))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
