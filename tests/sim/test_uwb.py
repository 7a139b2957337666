"""Simulated UWB ranging: LOS noise, NLOS bias, multipath, dropout, range limit, determinism."""

import math

import numpy as np
import pybullet as p
import pytest

from slam_uav.config import UwbConfig
from slam_uav.errors import UserError
from slam_uav.sim.collision_groups import VEHICLE_GROUP, VEHICLE_MASK
from slam_uav.sim.uwb import UwbRadio

TAG = np.array([0.0, 0.0, 1.0])
# anchors on the walls of a 20 m x 20 m room at various heights; all in clear view of TAG
OPEN_ANCHORS = np.array(
    [[10.0, 0.0, 2.5], [0.0, 10.0, 0.5], [-10.0, 3.0, 2.0], [4.0, -10.0, 1.0]], dtype=float
)


@pytest.fixture
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


def box(cid, center, half_extents, mass=0.0):
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half_extents, physicsClientId=cid)
    return p.createMultiBody(mass, shape, basePosition=center, physicsClientId=cid)


def room_walls(cid):
    """Walls whose inner faces carry the open anchors (x = +-10, y = +-10)."""
    for sx in (-1, 1):
        box(cid, [sx * 10.1, 0.0, 1.5], [0.1, 10.2, 1.5])
    for sy in (-1, 1):
        box(cid, [0.0, sy * 10.1, 1.5], [10.2, 0.1, 1.5])


def radio(cid, anchors=OPEN_ANCHORS, seed=0, **kw):
    cfg = UwbConfig(**kw)
    ids = list(range(100, 100 + len(anchors)))
    return UwbRadio(cid, cfg, ids, anchors, np.random.default_rng(seed))


def collect(r, epochs, tag=TAG):
    """errors[i] lists (range - true distance, los) of anchor index i over the epochs."""
    true = {
        aid: np.linalg.norm(pos - tag)
        for aid, pos in zip(r.anchor_ids, r.anchor_positions, strict=True)
    }
    out = {aid: [] for aid in r.anchor_ids}
    for k in range(epochs):
        epoch = r.measure(k * 0.1, tag)
        for m in epoch.ranges:
            out[m.anchor_id].append((m.range_m - true[m.anchor_id], m.los))
    return out


def test_epoch_contents(client):
    room_walls(client)
    r = radio(client, dropout_probability=0.0, nlos_probability=0.0)
    epoch = r.measure(2.5, TAG)
    assert epoch.t == 2.5
    assert [m.anchor_id for m in epoch.ranges] == [100, 101, 102, 103]
    for m, pos in zip(epoch.ranges, OPEN_ANCHORS, strict=True):
        assert m.t == 2.5
        assert m.los
        np.testing.assert_array_equal(m.anchor_position_m, pos)
        d = np.linalg.norm(pos - TAG)  # 3D distance, not the planar one
        assert abs(m.range_m - d) < 5 * 0.1
    planar = np.linalg.norm(OPEN_ANCHORS[0, :2] - TAG[:2])
    assert np.linalg.norm(OPEN_ANCHORS[0] - TAG) - planar > 0.1  # the test can tell them apart


def test_los_noise_is_zero_mean_with_configured_std(client):
    room_walls(client)
    r = radio(client, dropout_probability=0.0, nlos_probability=0.0)
    data = collect(r, 2000)
    err = np.array([e for v in data.values() for e, _ in v])
    los = np.array([flag for v in data.values() for _, flag in v])
    assert err.size == 8000
    assert los.all()
    assert abs(err.mean()) < 3 * 0.1 / math.sqrt(err.size)
    assert err.std() == pytest.approx(0.1, rel=0.05)


def test_anchor_behind_wall_is_nlos_and_biased(client):
    room_walls(client)
    box(client, [3.0, 0.0, 1.5], [0.1, 2.0, 1.5])  # blocks the anchor at (10, 0, 2.5) only
    r = radio(client, dropout_probability=0.0, nlos_probability=0.0)
    data = collect(r, 1000)
    blocked = data[100]
    assert len(blocked) == 1000
    assert not any(flag for _, flag in blocked)
    bias = np.mean([e for e, _ in blocked])
    assert 0.2 <= bias <= 1.5
    assert bias == pytest.approx(0.85, abs=4 * math.sqrt(0.65**2 / 3 + 0.3**2) / math.sqrt(1000))
    # the other anchors stay clear
    for aid in (101, 102, 103):
        assert all(flag for _, flag in data[aid])


def test_vehicle_body_does_not_block(client):
    room_walls(client)
    vehicle = box(client, TAG.tolist(), [0.3, 0.3, 0.1], mass=1.0)
    p.setCollisionFilterGroupMask(vehicle, -1, VEHICLE_GROUP, VEHICLE_MASK, physicsClientId=client)
    shield = box(client, [1.0, 0.0, 1.0], [0.05, 0.5, 0.5], mass=1.0)
    p.setCollisionFilterGroupMask(shield, -1, VEHICLE_GROUP, VEHICLE_MASK, physicsClientId=client)
    r = radio(client)
    assert r.line_of_sight(TAG).all()


def test_wall_anchor_is_on_its_own_wall_yet_los(client):
    """Anchors sit exactly on the wall face: the ray must stop short of it."""
    room_walls(client)
    r = radio(client)
    assert r.line_of_sight(TAG).all()
    blocker = box(client, [-5.0, 1.5, 1.5], [0.1, 3.0, 1.5])
    assert blocker >= 0
    los = r.line_of_sight(TAG)
    assert los.tolist() == [True, True, False, True]


def test_dropout_rate(client):
    room_walls(client)
    pd = 0.2
    r = radio(client, dropout_probability=pd, nlos_probability=0.0)
    data = collect(r, 2500)
    n = 4 * 2500
    got = sum(len(v) for v in data.values())
    expected = n * (1 - pd)
    assert abs(got - expected) < 4 * math.sqrt(n * pd * (1 - pd))
    assert got < n


def test_anchor_beyond_max_range_is_absent(client):
    anchors = np.array([[5.0, 0.0, 1.0], [50.0, 0.0, 1.0], [0.0, 39.9, 1.0]])
    r = radio(client, anchors=anchors, dropout_probability=0.0, max_range_m=40.0)
    for k in range(200):
        ids = [m.anchor_id for m in r.measure(k, TAG).ranges]
        assert ids == [100, 102]


def test_multipath_probability_on_open_paths(client):
    room_walls(client)
    pn = 0.3
    r = radio(client, dropout_probability=0.0, nlos_probability=pn)
    data = collect(r, 2000)
    samples = [s for v in data.values() for s in v]
    n = len(samples)
    nlos_err = np.array([e for e, flag in samples if not flag])
    los_err = np.array([e for e, flag in samples if flag])
    assert abs(nlos_err.size - n * pn) < 4 * math.sqrt(n * pn * (1 - pn))
    assert 0.7 < nlos_err.mean() < 1.0  # biased by U(0.2, 1.5): mean 0.85
    assert abs(los_err.mean()) < 4 * 0.1 / math.sqrt(los_err.size)


def test_ranges_never_negative(client):
    anchors = np.array([[0.0, 0.0, 1.05], [0.0, 0.0, 1.0]])  # 5 cm away and co-located
    r = radio(client, anchors=anchors, range_noise_std_m=1.0, nlos_probability=0.5)
    values = [m.range_m for k in range(500) for m in r.measure(k, TAG).ranges]
    assert min(values) == 0.0  # large noise really would go negative
    assert all(v >= 0.0 for v in values)


def test_same_seed_same_ranges(client):
    room_walls(client)
    box(client, [3.0, 0.0, 1.5], [0.1, 2.0, 1.5])

    def run(seed):
        r = radio(client, seed=seed)
        return [
            (m.anchor_id, m.range_m, m.los) for k in range(200) for m in r.measure(k, TAG).ranges
        ]

    assert run(3) == run(3)
    assert run(3) != run(4)


def test_draw_count_does_not_depend_on_geometry(client):
    """Moving the tag out of range of every anchor must not shift later random draws."""
    room_walls(client)
    a = radio(client, seed=5)
    b = radio(client, seed=5)
    a.measure(0.0, TAG)
    b.measure(0.0, np.array([500.0, 500.0, 1.0]))  # nothing in range
    ea, eb = a.measure(0.1, TAG), b.measure(0.1, TAG)
    assert [(m.anchor_id, m.range_m, m.los) for m in ea.ranges] == [
        (m.anchor_id, m.range_m, m.los) for m in eb.ranges
    ]


def test_bad_inputs(client):
    with pytest.raises(ValueError):
        UwbRadio(client, UwbConfig(), [1, 2], np.zeros((3, 3)), np.random.default_rng(0))
    with pytest.raises(ValueError):
        UwbRadio(client, UwbConfig(), [1, 1], np.zeros((2, 3)), np.random.default_rng(0))
    with pytest.raises(UserError):
        UwbRadio(
            client,
            UwbConfig(nlos_bias_min_m=2.0, nlos_bias_max_m=1.0),
            [1],
            np.zeros((1, 3)),
            np.random.default_rng(0),
        )


def test_no_anchors(client):
    r = UwbRadio(client, UwbConfig(), [], np.zeros((0, 3)), np.random.default_rng(0))
    assert r.measure(0.0, TAG).ranges == ()
