"""The radio link: range and walls, loss, latency, bandwidth queueing, broadcasts, counting."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from slam_uav.config import CommsConfig
from slam_uav.sim.radio import RadioChannel, RayWallCounter
from slam_uav.sim.ray_scene import RayScene


def no_walls(a, b) -> int:
    return 0


def channel(n=2, walls=no_walls, seed=0, **kw) -> RadioChannel:
    cfg = CommsConfig(**{"loss_probability": 0.0, **kw})
    return RadioChannel(cfg, n, walls, seed)


def at(*xs) -> list[np.ndarray]:
    return [np.array([x, 0.0, 1.0]) for x in xs]


@pytest.mark.parametrize("distance", [1.0, 9.9, 10.1, 25.0])
def test_delivered_within_range_after_the_latency_never_beyond(distance):
    ch = channel(range_m=10.0, latency_s=0.05, bandwidth_bps=8000.0)
    assert ch.send(1.0, 0, 1, b"x" * 100)  # 0.1 s on the air
    air_end = 1.0 + 8 * 100 / 8000.0
    for t in np.arange(1.0, 3.0, 0.01):
        ch.step(t, at(0.0, distance))
        got = ch.receive(t, 1)
        if got:
            assert distance <= 10.0
            assert got[0].payload == b"x" * 100 and got[0].src == 0
            assert t >= air_end + 0.05 - 1e-9 and got[0].arrival_t == pytest.approx(air_end + 0.05)
            return
    assert distance > 10.0
    assert ch.stats.dropped_out_of_range == 1 and ch.stats.messages_delivered == 0


def test_walls_shorten_the_range_by_the_link_budget():
    walls = {"n": 0}
    ch = channel(
        range_m=20.0, wall_attenuation=6.0, path_loss_exponent=3.0, walls=lambda a, b: walls["n"]
    )
    for n in range(4):
        walls["n"] = n
        reach = 20.0 * 10 ** (-n * 6.0 / 30.0)
        assert ch.in_range(*at(0.0, reach - 0.01))
        assert not ch.in_range(*at(0.0, reach + 0.01))


def test_lost_messages_are_never_delivered_and_the_rate_is_the_probability():
    ch = channel(loss_probability=0.3, seed=4, bandwidth_bps=1e9)
    for k in range(2000):
        ch.send(k * 0.01, 0, 1, b"abc")
    ch.step(100.0, at(0.0, 1.0))
    got = ch.receive(100.0, 1)
    assert len(got) + ch.stats.dropped_lost == 2000
    assert ch.stats.dropped_lost / 2000 == pytest.approx(0.3, abs=0.04)
    assert len({d.sent_t for d in got}) == len(got)  # each delivered once


def test_bandwidth_queues_messages_one_after_another_and_drops_when_full():
    ch = channel(bandwidth_bps=8000.0, latency_s=0.0, queue_limit_bytes=350)
    sent = [ch.send(0.0, 0, 1, b"m" * 100) for _ in range(5)]  # 0.1 s each on the air
    assert sent == [True, True, True, False, False]  # 100 + 100 + 100 waiting, the 4th overflows
    ch.step(10.0, at(0.0, 1.0))
    arrivals = [d.arrival_t for d in ch.receive(10.0, 1)]
    assert arrivals == pytest.approx([0.1, 0.2, 0.3])
    assert ch.stats.dropped_queue_full == 2 and ch.stats.bytes_sent == 500
    assert ch.send(0.35, 0, 1, b"m" * 100)  # the queue has drained by then


def test_broadcast_reaches_each_teammate_in_range_once():
    ch = channel(n=4, range_m=10.0)
    ch.send(0.0, 1, None, b"hello")
    ch.step(1.0, at(0.0, 5.0, 30.0, 12.0))
    assert [len(ch.receive(1.0, k)) for k in range(4)] == [1, 0, 0, 1]
    assert ch.stats.messages_sent == 1 and ch.stats.messages_delivered == 2
    assert ch.stats.dropped_out_of_range == 1  # vehicle 2 is 25 m away; 3 is 7 m away


def test_same_seed_same_fates():
    runs = []
    for _ in range(2):
        ch = channel(loss_probability=0.5, seed=7, bandwidth_bps=1e9)
        for k in range(200):
            ch.send(k * 0.01, k % 2, 1 - k % 2, bytes([k]))
        ch.step(10.0, at(0.0, 1.0))
        runs.append([d.payload for d in ch.receive(10.0, 0) + ch.receive(10.0, 1)])
    assert runs[0] == runs[1] and 0 < len(runs[0]) < 200


@pytest.mark.parametrize("scene", ["physics", "mesh"])
def test_ray_wall_counter_counts_the_walls_a_link_crosses(scene):
    client = p.connect(p.DIRECT)
    try:
        ids = []
        for x in (2.0, 5.0, 8.0):
            shape = p.createCollisionShape(
                p.GEOM_BOX, halfExtents=[0.05, 3, 1.5], physicsClientId=client
            )
            ids.append(
                p.createMultiBody(0, shape, basePosition=[x, 0, 1.5], physicsClientId=client)
            )
        if scene == "physics":
            count = RayWallCounter(client, faces_per_solid=1)
            cases = _wall_cases(count)
        else:
            with RayScene(client, ids) as rays:
                cases = _wall_cases(RayWallCounter(rays.client, faces_per_solid=2))
        assert cases == [0, 1, 2, 3, 3, 0]
    finally:
        p.disconnect(client)


def _wall_cases(count) -> list[int]:
    z = 1.0
    return [
        count([0, 0, z], [1.5, 0, z]),
        count([0, 0, z], [3.0, 0, z]),
        count([0, 0, z], [6.0, 0, z]),
        count([0, 0, z], [9.0, 0, z]),
        count([9.0, 0.5, z], [0.0, -0.5, z]),
        count([3.0, 0, z], [4.0, math.pi / 10, z]),
    ]
