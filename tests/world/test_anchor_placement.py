"""Anchor placement: exact LOS (checked against pybullet rays), sites, committed layouts."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from slam_uav.sim.world import load_world
from slam_uav.world.anchor_placement import (
    ANCHOR_HEIGHT_RANGE_M,
    TAG_HEIGHT_M,
    candidate_sites,
    coverage,
    free_samples,
    free_space,
    hdop,
    los_counts,
    los_matrix,
    place_anchors,
    segments_blocked,
)
from slam_uav.world.truth_map import reachable_free, truth_raster
from slam_uav.world.world_spec import (
    ANCHOR_WALL_OFFSET_M,
    Box,
    Cylinder,
    WorldSpec,
    load_world_spec,
    worlds_dir,
)

RAY_SHORTFALL_M = 0.01  # as the UWB radio: rays stop 1 cm short of the anchor


@pytest.fixture(scope="module")
def map2() -> WorldSpec:
    return load_world_spec("map2")


def _pybullet_los(spec: WorldSpec, tags: np.ndarray, anchors: np.ndarray) -> np.ndarray:
    """(N, K) LOS from pybullet rays tag -> anchor (the radio's test), in batches."""
    cid = p.connect(p.DIRECT)
    try:
        load_world(cid, spec)
        a = np.repeat(tags, len(anchors), axis=0)
        b = np.tile(anchors, (len(tags), 1))
        d = np.linalg.norm(b - a, axis=1, keepdims=True)
        b = a + (b - a) * (d - RAY_SHORTFALL_M) / d
        hits = []
        for i in range(0, len(a), 16000):
            res = p.rayTestBatch(a[i : i + 16000], b[i : i + 16000], physicsClientId=cid)
            hits.append(np.array([r[0] for r in res]) >= 0)
        return ~np.concatenate(hits).reshape(len(tags), len(anchors))
    finally:
        p.disconnect(cid)


def _outside_solids(spec: WorldSpec, xy: np.ndarray, z: float) -> np.ndarray:
    """The points at least 1 cm clear of every solid at height ``z`` (a ray starting inside
    a solid reports no hit in pybullet, while the exact test calls it blocked)."""
    solids = [s for s in spec.solids() if s.spans_z(z)]
    gap = np.min([s.distance_xy(xy[:, 0], xy[:, 1]) for s in solids], axis=0)
    return xy[gap >= 0.01]


# ------------------------------------------------------------------ exact geometry


def test_segment_over_a_cube_is_clear_and_through_it_blocked() -> None:
    cube = Box("cube", (0.0, 0.0, 0.5), (0.5, 0.5, 0.5), yaw_rad=0.3)
    p0 = np.array([[-2.0, 0.0, 1.05], [-2.0, 0.0, 0.9], [-2.0, 0.0, 1.05], [-2.0, 3.0, 0.5]])
    p1 = np.array([[2.0, 0.0, 1.05], [2.0, 0.0, 0.9], [2.0, 0.0, 0.6], [2.0, 3.0, 0.5]])
    assert segments_blocked(p0, p1, [cube]).tolist() == [False, True, True, False]


def test_segment_past_a_person_respects_its_height() -> None:
    person = Cylinder("person", (0.0, 0.0, 0.9), 0.25, 1.8)
    p0 = np.array([[-3.0, 0.0, 1.05], [-3.0, 0.0, 1.05], [-3.0, 0.3, 1.05], [-0.1, 0.0, 1.0]])
    p1 = np.array([[3.0, 0.0, 2.3], [0.5, 0.0, 2.3], [3.0, 0.3, 1.05], [0.1, 0.0, 1.2]])
    # 1: rises to 1.47 m over the person's axis; 2: clears 1.8 m only well past it;
    # 3: passes 5 cm beside it; 4: starts inside it
    assert segments_blocked(p0, p1, [person]).tolist() == [True, False, False, True]


def test_los_matches_pybullet_rays(map2: WorldSpec) -> None:
    rng = np.random.default_rng(7)
    free = free_samples(map2, spacing_m=0.25)
    sites = candidate_sites(map2, spacing_m=0.5)
    committed = np.array([a.position for a in map2.anchors])
    anchors = np.vstack((sites[rng.choice(len(sites), 60, replace=False)], committed))
    agree, total, los_seen = 0, 0, 0
    for tag_z in (TAG_HEIGHT_M, 0.6, 1.5):
        xy = free[rng.choice(len(free), 400, replace=False)]
        xy = _outside_solids(map2, xy + rng.uniform(-0.1, 0.1, xy.shape), tag_z)
        ours = los_matrix(map2, anchors, xy, tag_z, max_range_m=np.inf)
        tags = np.column_stack((xy, np.full(len(xy), tag_z)))
        ref = _pybullet_los(map2, tags, anchors)
        agree += int((ours == ref).sum())
        total += ours.size
        los_seen += int(ref.sum())
    assert agree / total >= 0.99
    assert 0.02 < los_seen / total < 0.98  # both outcomes are well represented


def test_los_matches_pybullet_around_obstacles(map2: WorldSpec) -> None:
    """Pairs in the hall and R9, where persons, cubes and barriers cut some segments."""
    rng = np.random.default_rng(3)
    free = free_samples(map2, spacing_m=0.25)
    hall = free[(free[:, 0] > 21.5) & (free[:, 1] > 0.5)]
    xy = hall[rng.choice(len(hall), 300, replace=False)]
    anchors = np.column_stack(
        (hall[rng.choice(len(hall), 80, replace=False)], rng.uniform(0.3, 2.4, 80))
    )
    ours = los_matrix(map2, anchors, xy, TAG_HEIGHT_M, max_range_m=np.inf)
    ref = _pybullet_los(map2, np.column_stack((xy, np.full(len(xy), TAG_HEIGHT_M))), anchors)
    assert np.mean(ours == ref) >= 0.99
    # the obstacles matter: ignoring them would disagree on many pairs
    walls_only = WorldSpec.model_validate({**map2.model_dump(), "obstacles": []})
    bare = los_matrix(walls_only, anchors, xy, TAG_HEIGHT_M, max_range_m=np.inf)
    assert np.mean(bare != ref) > 0.02


def test_max_range_drops_far_anchors() -> None:
    spec = load_world_spec("small")
    anchors = np.array([[7.875, 4.0, 0.6]])
    xy = np.array([[4.9, 4.1], [7.1, 4.1]])
    assert los_counts(spec, anchors, xy).tolist() == [1, 1]
    assert los_counts(spec, anchors, xy, max_range_m=1.5).tolist() == [0, 1]


def test_hdop_known_answers() -> None:
    square = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [-1.0, 0.0, 1.0], [0.0, -1.0, 1.0]])
    xy = np.zeros((1, 2))
    assert hdop(square, xy, np.ones((1, 4), bool), tag_z=1.0) == pytest.approx([1.0])
    # raising every anchor by 1 m leaves 1/sqrt(2) of each unit vector horizontal
    raised = square + [0.0, 0.0, 1.0]
    assert hdop(raised, xy, np.ones((1, 4), bool), tag_z=1.0) == pytest.approx([np.sqrt(2.0)])
    collinear = np.array([[1.0, 0.0, 1.0], [2.0, 0.0, 1.5], [-1.0, 0.0, 0.5]])
    assert np.isinf(hdop(collinear, xy, np.ones((1, 3), bool), tag_z=1.0)[0])
    assert np.isinf(hdop(square, xy, np.array([[True, False, False, False]]), tag_z=1.0)[0])


# ------------------------------------------------------------------ sites and placement


@pytest.mark.parametrize("name", ["small", "map1", "map2"])
def test_candidate_sites_sit_on_a_wall_face(name: str) -> None:
    spec = load_world_spec(name)
    sites = candidate_sites(spec)
    assert len(sites) > 0
    walls = spec.wall_boxes()
    gaps = np.array([w.distance_xy(sites[:, 0], sites[:, 1]) for w in walls])
    np.testing.assert_allclose(gaps.min(axis=0), ANCHOR_WALL_OFFSET_M, atol=1e-6)
    for o in spec.obstacle_solids():
        assert (o.distance_xy(sites[:, 0], sites[:, 1]) > 0.1).all(), o.name


def test_placement_is_deterministic_and_reaches_its_target() -> None:
    spec = load_world_spec("small")
    existing = [a.position for a in spec.anchors[:2]]
    a = place_anchors(spec, existing=existing)
    assert a == place_anchors(spec, existing=existing)
    assert a[: len(existing)] == [tuple(map(float, e)) for e in existing]
    c = coverage(spec, np.array(a))
    assert c.frac_ge4 >= 0.95
    heights = [z for _, _, z in a]
    assert len(set(heights)) == len(heights)
    new = np.array(a[len(existing) :])
    lo, hi = ANCHOR_HEIGHT_RANGE_M
    assert ((new[:, 2] >= lo) & (new[:, 2] <= hi)).all()


def test_placement_respects_max_anchors() -> None:
    spec = load_world_spec("small")
    existing = [a.position for a in spec.anchors[:2]]
    assert len(place_anchors(spec, max_anchors=3, existing=existing)) == 3


@pytest.mark.parametrize("name", ["map1", "map2"])
def test_committed_layout_covers_the_free_space(name: str) -> None:
    spec = load_world_spec(name)
    anchors = np.array([a.position for a in spec.anchors])
    counts = los_counts(spec, anchors, free_samples(spec), TAG_HEIGHT_M)
    assert np.mean(counts >= 4) >= 0.90
    assert np.mean(counts >= 3) >= 0.98
    c = coverage(spec, anchors)
    assert c.hdop_p95 < 3.0
    assert [a.id for a in spec.anchors] == list(range(len(spec.anchors)))


def test_tool_replaces_only_the_anchors_block() -> None:
    path = Path(__file__).resolve().parents[2] / "tools" / "place_anchors.py"
    mod_spec = importlib.util.spec_from_file_location("place_anchors_tool", path)
    tool = importlib.util.module_from_spec(mod_spec)
    mod_spec.loader.exec_module(tool)
    text = (worlds_dir() / "map2.yaml").read_text()
    new = tool.replace_anchors_block(text, [(0.125, 4.0, 2.3), (10.5, 0.125, 0.55)])
    head, tail = text.split("anchors:\n")
    tail = tail[tail.index("starts:") :]
    assert new == (
        head + "anchors:\n  - {id: 0, position: [0.125, 4.0, 2.3]}\n"
        "  - {id: 1, position: [10.5, 0.125, 0.55]}\n" + tail
    )


@pytest.mark.parametrize("name", ["small", "map2"])
def test_free_space_is_the_truth_rasters_reachable_space(name: str) -> None:
    spec = load_world_spec(name)
    raster = truth_raster(spec)
    free = free_space(spec)
    assert free.origin_xy_m == raster.origin_xy_m
    np.testing.assert_array_equal(free.reachable, reachable_free(raster, spec.starts[0].xy))
