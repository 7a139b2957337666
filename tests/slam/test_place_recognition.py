"""Place recognition (slam/place_recognition.py) on synthetic rooms ray-cast in numpy
(tests/slam/place_rooms.py): the same place seen from up to 1 m away and any yaw is retrieved
with its yaw and translation; rooms that differ are not matched; determinism; degenerate
input; ``max_index`` hides newer keyframes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.slam import se2
from slam_uav.slam.place_recognition import (
    PlaceConfig,
    PlaceIndex,
    PlaceMatch,
    describe,
    local_submap,
)

from .place_rooms import distinct_sizes, make_room, offset_pose, view

KNOWN, NOVEL = distinct_sizes(2.0)  # novel rooms' sides differ from known ones' by >= 1 m
SEEDS = (0, 1)
VIEW_PAIRS = [("360", "360"), ("submap180", "submap180"), ("360", "submap180")]


def _known_rooms():
    return [make_room(100 * s + i, size) for i, size in enumerate(KNOWN) for s in SEEDS]


def _novel_rooms():
    return [make_room(5000 + 100 * s + i, size) for i, size in enumerate(NOVEL) for s in SEEDS]


def _index(rooms, kind: str, rng: np.random.Generator) -> PlaceIndex:
    index = PlaceIndex()
    for i, (segments, ref) in enumerate(rooms):
        assert index.add(i, view(segments, ref, rng, kind))
    return index


@pytest.mark.parametrize(("db_kind", "query_kind"), VIEW_PAIRS)
def test_the_same_place_is_retrieved_with_its_pose(db_kind: str, query_kind: str) -> None:
    """A room seen again from up to 1 m away, at any yaw: retrieved top-1 in at least 95 % of
    the family (30 rooms: 29 of each kind of view at the commit of this test, 30 with 360-degree
    keyframes and submap queries), with its yaw within 3 degrees and its translation within
    0.3 m of the truth."""
    rng = np.random.default_rng(7)
    rooms = _known_rooms()
    index = _index(rooms, db_kind, rng)
    top1 = top3 = good_pose = 0
    for i, (segments, ref) in enumerate(rooms):
        query = offset_pose(ref, rng, 1.0)
        matches = index.query(view(segments, query, rng, query_kind), max_index=10**6, k=3)
        top3 += i in [m.index for m in matches]
        if matches and matches[0].index == i:
            top1 += 1
            truth = se2.between(ref, query)  # the query's pose in the keyframe's frame
            m = matches[0]
            yaw_err = abs(se2.wrap_angle(m.yaw_rad - truth[2]))
            good_pose += (
                yaw_err < math.radians(3.0)
                and math.hypot(*(np.array([m.x_m, m.y_m]) - truth[:2])) < 0.3
            )
    n = len(rooms)
    assert top3 >= 0.95 * n
    assert top1 >= 0.95 * n
    assert good_pose >= 0.95 * n


@pytest.mark.parametrize(("db_kind", "query_kind"), VIEW_PAIRS)
def test_different_rooms_are_not_matched(db_kind: str, query_kind: str) -> None:
    """Rooms of other shapes, sizes (every side >= 1 m off every known room's) and clutter
    never come within ``max_distance`` of a known room."""
    rng = np.random.default_rng(8)
    index = _index(_known_rooms(), db_kind, rng)
    for segments, ref in _novel_rooms():
        query = offset_pose(ref, rng, 1.0)
        assert index.query(view(segments, query, rng, query_kind), max_index=10**6) == []


def test_pure_rotation_and_translation_are_recovered() -> None:
    """The keyframe's own points turned by a known yaw and moved: the match gives exactly the
    query's pose in the keyframe's frame (to 1 degree and 0.15 m)."""
    rng = np.random.default_rng(3)
    segments, ref = make_room(11, (7.0, 5.0))
    points = view(segments, ref, rng, "360")
    index = PlaceIndex()
    index.add(0, points)
    for pose in ([0.0, 0.0, 2.0], [0.6, -0.4, -1.0], [-0.8, 0.5, 3.0]):
        pose = np.array(pose)
        query = se2.transform_points(se2.inverse(pose), points)  # the points seen from `pose`
        (m,) = index.query(query, max_index=0, k=1)
        assert m.index == 0 and m.distance <= 0.02
        assert abs(se2.wrap_angle(m.yaw_rad - pose[2])) < math.radians(1.0)
        assert math.hypot(m.x_m - pose[0], m.y_m - pose[1]) < 0.15


def test_max_index_hides_newer_keyframes() -> None:
    """The same place indexed as keyframe 3 and as keyframe 40 (among 60 others, so both the
    KD-tree and the brute-force tail hold keyframes): ``max_index`` decides which is seen."""
    rng = np.random.default_rng(5)
    segments, ref = make_room(77, (9.0, 6.0))
    index = PlaceIndex()
    index.add(3, view(segments, ref, rng, "360"))  # ends up in the KD-tree
    others = [make_room(900 + i) for i in range(60)]
    for i, (seg, r) in enumerate(others):
        index.add(i if i < 3 else i + 1 if i < 39 else i + 2, view(seg, r, rng, "360"))
    index.add(40, view(segments, offset_pose(ref, rng, 0.5), rng, "360"))  # in the tail
    assert 0 < index._tree_size < len(index)
    query = view(segments, offset_pose(ref, rng, 0.5), rng, "360")
    assert 3 not in [m.index for m in index.query(query, max_index=2, k=5)]
    assert [m.index for m in index.query(query, max_index=39, k=5)][:1] == [3]
    assert {3, 40} <= {m.index for m in index.query(query, max_index=100, k=5)}
    assert all(m.index <= 39 for m in index.query(query, max_index=39, k=5))


def test_kd_tree_and_tail_return_the_brute_force_candidates() -> None:
    """The candidates (KD-tree over the older keys + brute force over the newest) are the
    nearest keys by brute force, for several ``max_index``."""
    rng = np.random.default_rng(6)
    cfg = PlaceConfig(candidates=10)
    index = PlaceIndex(cfg)
    keys = {}
    for i in range(150):
        seg, ref = make_room(300 + i)
        points = view(seg, ref, rng, "360")
        index.add(2 * i, points)
        keys[2 * i] = describe(points, cfg).key.astype(np.float32)
    assert 0 < index._tree_size < len(index)  # both parts in use
    query = describe(view(*make_room(299), rng, "360"), cfg).key
    for max_index in (5, 101, 250, 299, 10**6):
        rows, _ = index._candidate_rows(query, max_index)
        ids = [i for i in keys if i <= max_index]
        dist = [float(np.linalg.norm(keys[i] - query)) for i in ids]
        expected = [ids[j] for j in np.lexsort((ids, dist))[:10]]
        assert [index._ids[r] for r in rows] == expected


def test_same_calls_give_the_same_answers() -> None:
    def run() -> list[list[PlaceMatch]]:
        rng = np.random.default_rng(9)
        rooms = _known_rooms()[:12]
        index = _index(rooms, "submap180", rng)
        return [
            index.query(view(seg, offset_pose(ref, rng), rng, "submap180"), max_index=99)
            for seg, ref in rooms
        ]

    first, second = run(), run()
    assert first == second
    assert all(np.isfinite([m.distance, m.yaw_rad, m.x_m, m.y_m]).all() for q in first for m in q)


@pytest.mark.parametrize(
    "points",
    [
        np.zeros((0, 2)),
        np.array([[1.0, 2.0]]),
        np.full((50, 2), np.nan),
        np.full((50, 2), 3.0),  # 50 copies of one point
        np.column_stack((np.linspace(20, 30, 100), np.zeros(100))),  # all beyond max_radius_m
        np.zeros((0,)),
    ],
)
def test_degenerate_input_is_neither_indexed_nor_matched(points: np.ndarray) -> None:
    index = PlaceIndex()
    assert index.query(points, max_index=10) == []  # empty index
    assert index.add(0, points) is False
    assert len(index) == 0
    rng = np.random.default_rng(1)
    segments, ref = make_room(5, (6.0, 8.0))
    assert index.add(1, view(segments, ref, rng, "360"))
    assert index.query(points, max_index=10) == []
    assert len(index) == 1


def test_an_index_cannot_be_added_twice() -> None:
    index = PlaceIndex()
    rng = np.random.default_rng(2)
    segments, ref = make_room(4)
    index.add(7, view(segments, ref, rng, "360"))
    with pytest.raises(ValueError, match="already"):
        index.add(7, view(segments, ref, rng, "360"))


def test_descriptor_is_small() -> None:
    """Descriptors, not points: under 2 kB a keyframe with the defaults."""
    rng = np.random.default_rng(2)
    index = _index(_known_rooms()[:3], "360", rng)
    assert 0 < index.descriptor_bytes() < 2048


def test_local_submap_puts_a_world_point_where_the_center_sees_it() -> None:
    """A world point seen from two poses lands, composed into the centre's frame, where the
    centre sees it; z of an (N, 3) scan is dropped; empty scans are fine."""
    landmark = np.array([4.0, 1.0])
    center = np.array([1.0, 0.5, 0.3])
    poses = [np.array([0.0, 0.0, 0.0]), np.array([2.0, -1.0, 1.2]), np.array([1.0, 1.0, -2.0])]
    scans = [se2.transform_points(se2.inverse(p), landmark[None]) for p in poses[:2]]
    scans[1] = np.column_stack((scans[1], [0.7]))
    out = local_submap(center, poses, scans + [np.zeros((0, 2))])
    expected = se2.transform_points(se2.inverse(center), landmark[None])[0]
    assert out.shape == (2, 2)
    np.testing.assert_allclose(out, [expected, expected], atol=1e-12)
