"""Scans are delivered lidar.latency_s after they are taken; casting their rays in the worker
process gives the same scans as casting them in the simulator's process."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.config import load_config
from slam_uav.sim.simulator import Simulator
from slam_uav.world.world_source import resolve_world


def _scans(*overrides: str, steps: int = 150):
    cfg = load_config(None, list(overrides))
    with Simulator(resolve_world("map1"), cfg, 2, seed=4) as sim:
        uses_worker = sim.ray_worker is not None
        out = []
        for _ in range(steps):
            sim.command_rotor_speeds(np.full(4, 500.0))  # lift off: the pose changes
            o = sim.step()
            if o.scan is not None:
                out.append((o.t, o.scan, o.lidar_origin_m))
    return uses_worker, out


def test_worker_and_inline_casts_give_the_same_scans():
    worker, a = _scans("lidar.ray_worker=true")
    inline, b = _scans("lidar.ray_worker=false")
    assert worker and not inline
    assert len(a) == len(b) > 20
    for (ta, sa, oa), (tb, sb, ob) in zip(a, b, strict=True):
        assert ta == tb and sa.t == sb.t
        np.testing.assert_array_equal(sa.ranges_m, sb.ranges_m)
        np.testing.assert_array_equal(oa, ob)


def test_a_scan_arrives_latency_after_it_was_taken():
    _, late = _scans()
    _, on_time = _scans("lidar.latency_s=0")
    for t, scan, _ in late:
        assert t - scan.t == pytest.approx(0.025, abs=1e-9)
    assert all(t == scan.t for t, scan, _ in on_time)
    # the same scans, only later: taken at the same times with the same noise
    by_time = {scan.t: scan for _, scan, _ in on_time}
    for _, scan, _ in late:
        np.testing.assert_array_equal(scan.ranges_m, by_time[scan.t].ranges_m)


def test_no_worker_without_latency():
    uses_worker, _ = _scans("lidar.latency_s=0", steps=1)
    assert not uses_worker
