"""Place recognition (slam/place_recognition.py) at the size of the Intel log: query time with
3000 keyframes indexed, descriptor bytes a keyframe, retrieval rates on synthetic rooms.

The rooms and the ray caster are the tests' (tests/slam/place_rooms.py). The index holds
``--rooms`` random rooms x ``--per-room`` keyframes (poses within 1 m of the room's reference,
any yaw); queries are taken within 1 m of a known room's reference, any yaw (a hit is any
keyframe of that room; the pose error is measured against the matched keyframe) and from
``--novel`` rooms drawn from other seeds (any match is false; random rooms can be near copies
of known ones, which this counts as false too).

    PYTHONPATH=. python benchmarks/place_recognition.py [--rooms 300 --per-room 10] [--kind 360]
    PYTHONPATH=. python benchmarks/place_recognition.py --families
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "slam"))

from place_rooms import distinct_sizes, make_room, offset_pose, room_outline, view  # noqa: E402

from slam_uav.slam import se2  # noqa: E402
from slam_uav.slam.place_recognition import PlaceConfig, PlaceIndex  # noqa: E402


def build(rooms, per_room: int, kind: str, rng, cfg: PlaceConfig):
    """The index, each keyframe's (room, pose) and the time an add takes (ms)."""
    index, where = PlaceIndex(cfg), []
    t0 = time.perf_counter()
    for r, (segments, ref) in enumerate(rooms):
        for _ in range(per_room):
            pose = offset_pose(ref, rng, 1.0)
            index.add(len(where), view(segments, pose, rng, kind))
            where.append((r, pose))
    add_ms = 1000 * (time.perf_counter() - t0) / len(where)
    return index, where, add_ms


def known_queries(index, rooms, where, kind: str, n: int, rng):
    """Top-1 / top-3 hits, pose errors and distances of the top-1 hits, query times (s)."""
    top1 = top3 = 0
    yaw_err, pos_err, hit_d, times = [], [], [], []
    for _ in range(n):
        r = int(rng.integers(len(rooms)))
        segments, ref = rooms[r]
        query = offset_pose(ref, rng, 1.0)
        points = view(segments, query, rng, kind)
        t0 = time.process_time()
        matches = index.query(points, max_index=len(where), k=3)
        times.append(time.process_time() - t0)
        hits = [where[m.index][0] == r for m in matches]
        top3 += any(hits)
        if hits[:1] == [True]:
            top1 += 1
            truth = se2.between(where[matches[0].index][1], query)
            yaw_err.append(abs(math.degrees(se2.wrap_angle(matches[0].yaw_rad - truth[2]))))
            pos_err.append(math.hypot(matches[0].x_m - truth[0], matches[0].y_m - truth[1]))
            hit_d.append(matches[0].distance)
    return top1, top3, np.array(yaw_err), np.array(pos_err), np.array(hit_d), np.array(times)


def novel_queries(index, where, n: int, kind: str, rng):
    """False matches of rooms not in the index: ``(count, near_copies, distances)`` where a
    near copy is a matched room of the same contour kind whose sides are both within 0.5 m of
    the query room's; and the query times (s)."""
    false, near, dists, times = 0, 0, [], []
    for i in range(n):
        segments, ref = make_room(900_000 + i)
        points = view(segments, offset_pose(ref, rng, 1.0), rng, kind)
        t0 = time.process_time()
        matches = index.query(points, len(where))
        times.append(time.process_time() - t0)
        if matches:
            false += 1
            dists.append(matches[0].distance)
            a, b = room_outline(900_000 + i), room_outline(where[matches[0].index][0])
            near += a[0] == b[0] and abs(a[1] - b[1]) < 0.5 and abs(a[2] - b[2]) < 0.5
    return (false, near, np.array(dists)), np.array(times)


def families(step_m: float, reps: int) -> None:
    """The tests' families, one keyframe per room at its reference: known rooms (sizes on a
    ``step_m`` grid, ``reps`` seeds each) queried from 1 m away at any yaw, and novel rooms
    (every side ``step_m / 2`` off) that must not match; per pair of view kinds."""
    known, novel = distinct_sizes(step_m)
    kr = [make_room(100 * r + i, s) for i, s in enumerate(known) for r in range(reps)]
    nr = [make_room(5000 + 100 * r + i, s) for i, s in enumerate(novel) for r in range(reps)]
    pairs = [("360", "360"), ("submap180", "submap180"), ("360", "submap180"), ("submap180", "180")]
    for db_kind, query_kind in pairs:
        rng = np.random.default_rng(0)
        index = PlaceIndex()
        for i, (segments, ref) in enumerate(kr):
            index.add(i, view(segments, ref, rng, db_kind))
        top1 = top3 = good = false = 0
        for i, (segments, ref) in enumerate(kr + nr):
            query = offset_pose(ref, rng, 1.0)
            matches = index.query(view(segments, query, rng, query_kind), 10**6, k=3)
            if i >= len(kr):
                false += bool(matches)
                continue
            top3 += i in [m.index for m in matches]
            if matches and matches[0].index == i:
                top1 += 1
                t, m = se2.between(ref, query), matches[0]
                good += (
                    abs(se2.wrap_angle(m.yaw_rad - t[2])) < math.radians(3.0)
                    and math.hypot(m.x_m - t[0], m.y_m - t[1]) < 0.3
                )
        print(
            f"family step {step_m} m x {reps} seeds, {db_kind} keyframes / {query_kind} queries:"
            f" top-1 {top1}/{len(kr)}, top-3 {top3}/{len(kr)}, top-1 within 3 deg and 0.3 m"
            f" {good}, novel rooms matched {false}/{len(nr)}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rooms", type=int, default=300)
    parser.add_argument("--per-room", type=int, default=10)
    parser.add_argument("--queries", type=int, default=200)
    parser.add_argument("--novel", type=int, default=200)
    parser.add_argument("--kind", default="submap180", choices=["360", "submap180"])
    parser.add_argument("--max-distance", type=float, default=PlaceConfig().max_distance)
    parser.add_argument("--verify", type=int, default=PlaceConfig().verify)
    parser.add_argument("--families", action="store_true", help="the tests' room families")
    args = parser.parse_args()
    if args.families:
        families(2.0, 3)
        families(1.0, 1)
        return
    rng = np.random.default_rng(0)
    rooms = [make_room(i) for i in range(args.rooms)]
    cfg = PlaceConfig(max_distance=args.max_distance, verify=args.verify)
    index, where, add_ms = build(rooms, args.per_room, args.kind, rng, cfg)
    top1, top3, yaw_err, pos_err, hit_d, t_known = known_queries(
        index, rooms, where, args.kind, args.queries, rng
    )
    (false, near, dists), t_novel = novel_queries(index, where, args.novel, args.kind, rng)
    t = 1000 * np.concatenate((t_known, t_novel))
    print(
        f"max_distance {cfg.max_distance}, verify {cfg.verify}; views {args.kind};"
        f" {len(index)} keyframes"
        f" ({args.rooms} rooms x {args.per_room})"
    )
    print(f"descriptor {index.descriptor_bytes()} B a keyframe; add {add_ms:.1f} ms a keyframe")
    print(
        f"query CPU ms median {np.median(t):.1f}, p95 {np.percentile(t, 95):.1f}, max {t.max():.1f}"
    )
    print(f"top-1 distance: median {np.median(hit_d):.3f}, p95 {np.percentile(hit_d, 95):.3f}")
    print(f"known rooms: top-1 {top1}/{args.queries}, top-3 {top3}/{args.queries}")
    print(
        f"top-1 pose error: yaw median {np.median(yaw_err):.2f} deg, p95 "
        f"{np.percentile(yaw_err, 95):.2f}, > 3 deg {int((yaw_err > 3).sum())}; translation "
        f"median {np.median(pos_err):.3f} m, p95 {np.percentile(pos_err, 95):.3f}"
    )
    print(
        f"novel rooms matched (false): {false}/{args.novel}, of which {near} near copies (same"
        f" contour kind, both sides within 0.5 m); their distances {np.round(np.sort(dists), 3)}"
    )
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
