"""Several vehicles in one world (issue 16): their LIDARs see each other at their true poses,
in every ray mode; teammates block UWB lines of sight; a contact between airframes is named;
vehicle 0 of a team draws what a single vehicle draws."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from slam_uav.config import load_config
from slam_uav.errors import UserError
from slam_uav.sim.simulator import Simulator
from slam_uav.world.world_source import resolve_world

MODES = {
    "mesh+worker": ["physics.sensor_rays=mesh", "lidar.ray_worker=true"],
    "mesh inline": ["physics.sensor_rays=mesh", "lidar.ray_worker=false"],
    "physics": ["physics.sensor_rays=physics", "lidar.ray_worker=false"],
}


def _first_scans(starts, overrides, lift_steps=0, seed=3):
    """Vehicle outputs up to the first delivered scan; rotors spun up for ``lift_steps``."""
    cfg = load_config(None, overrides)
    with Simulator(resolve_world("small"), cfg, starts, seed=seed) as sim:
        for k in range(400):
            if k < lift_steps:
                for i in range(sim.vehicle_count):
                    sim.command_rotor_speeds(np.full(4, 560.0 + 3.0 * i), vehicle=i)
            outs = sim.step_all()
            if outs[0].scan is not None and k >= lift_steps:
                boxes = [_aabb(sim, r.quad.body_id) for r in sim.rigs]
                return outs, boxes
    raise AssertionError("no scan")


def _aabb(sim, body):
    cid = sim.client
    lo, hi = np.array(p.getAABB(body, -1, physicsClientId=cid))
    for link in range(p.getNumJoints(body, physicsClientId=cid)):
        a, b = np.array(p.getAABB(body, link, physicsClientId=cid))
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    return lo, hi


def _hits(out):
    scan = out.scan
    r = np.asarray(scan.ranges_m)
    rot = out.rotation  # the LIDAR frame is the body's (levelled mount)
    dirs = np.column_stack((np.cos(scan.angles_rad), np.sin(scan.angles_rad), 0 * r)) @ rot.T
    return out.lidar_origin_m + np.where(np.isfinite(r), r, 0.0)[:, None] * dirs, np.isfinite(r)


@pytest.mark.parametrize("mode", sorted(MODES))
def test_lidars_see_each_other_at_their_true_poses(mode):
    # start 0 (1.5, 2.5) and start 2 (3.0, 1.0): each in the other's field of view; hovering
    # a little apart in height and moved since the start (the copies follow the bodies)
    alone, _ = _first_scans([0], MODES[mode], lift_steps=120)
    team, boxes = _first_scans([0, 2], MODES[mode], lift_steps=120)
    solo = alone[0].scan.ranges_m
    mine = team[0].scan.ranges_m
    changed = ~np.isclose(solo, mine, atol=0.02)
    assert 3 <= changed.sum() <= 200  # a few dozen beams (the airframe, ~0.5 m at ~2 m)
    pts, _ = _hits(team[0])
    lo, hi = boxes[1]
    near = pts[changed]
    assert np.all((near >= lo - 0.02) & (near <= hi + 0.02)), "hits off the teammate's airframe"
    assert np.all(mine[changed] < solo[changed])  # the teammate is in front of the wall
    # and the other way round
    other_pts, ok = _hits(team[1])
    lo0, hi0 = boxes[0]
    inside = np.all((other_pts >= lo0 - 0.02) & (other_pts <= hi0 + 0.02), axis=1) & ok
    assert inside.sum() >= 3


def _streams(sim, i):
    rig = sim.rigs[i]
    return [s._rng.bit_generator.state for s in (rig.lidar, rig.uwb, rig.sonar, rig.imu)]


def test_vehicle_zero_of_a_team_draws_what_a_single_vehicle_draws():
    cfg = load_config(None, [])
    spec = resolve_world("small")
    with Simulator(spec, cfg, 0, seed=5) as alone, Simulator(spec, cfg, [0, 8], seed=5) as team:
        assert _streams(alone, 0) == _streams(team, 0)
        assert _streams(team, 1) != _streams(team, 0)
        first_alone, first_team = alone.step(), team.step_all()[0]
        # the same body at the same start; a second body in the world changes the contact
        # solver's work on the floor by micrometres at most
        np.testing.assert_allclose(
            first_alone.truth.position_m, first_team.truth.position_m, atol=1e-4
        )


def test_a_teammate_blocks_uwb_line_of_sight():
    cfg = load_config(None, ["physics.sensor_rays=mesh"])
    with Simulator(resolve_world("small"), cfg, [0, 5], seed=1) as sim:
        sim.step_all()
        rig0 = sim.rigs[0]
        tag = sim.rigs[0].state.position_m + rig0.rotation @ rig0.quad.uwb_tag_offset_m
        other = sim.rigs[1].state.position_m
        # a fake anchor straight behind the teammate, seen through its body
        anchor = other + (other - tag) / np.linalg.norm(other - tag) * 1.0
        anchor[2] = tag[2] + (other[2] - tag[2]) * 2.0
        uwb = rig0.uwb
        saved = uwb.anchor_positions
        uwb.anchor_positions = np.array([anchor])
        try:
            sim._pose_airframes({"uwb": True, "sonar": False, "lidar": False})
            behind_teammate = uwb.line_of_sight(tag)
            away = [sim.rigs[0].base_pose(), ([6.0, 1.0, 0.3], [0.0, 0.0, 0.0, 1.0])]
            sim.airframe_copies.move(away)  # the teammate elsewhere: the line is clear
            clear = uwb.line_of_sight(tag)
        finally:
            uwb.anchor_positions = saved
        assert not behind_teammate[0] and clear[0]


def test_contact_between_airframes_is_named_and_counted():
    from slam_uav.eval.collisions import CollisionCounter

    cfg = load_config(None, [])
    with Simulator(resolve_world("small"), cfg, [0, 5], seed=1) as sim:
        a, b = sim.rigs[0].quad.body_id, sim.rigs[1].quad.body_id
        cid = sim.client
        pos_a, quat_a = p.getBasePositionAndOrientation(a, physicsClientId=cid)
        # put vehicle 1 right beside vehicle 0, overlapping a little
        p.resetBasePositionAndOrientation(
            b, (pos_a[0] + 0.25, pos_a[1], pos_a[2]), quat_a, physicsClientId=cid
        )
        counter = CollisionCounter(sim.world.floor_link_names)
        names: set[str] = set()
        for _ in range(5):
            outs = sim.step_all()
            counter.update(outs[0].t, outs[0].contacts, airborne=False)
            names |= outs[0].contacts | outs[1].contacts
        assert "uav1" in outs[0].contacts or "uav1" in names
        assert "uav0" in names
        assert counter.count >= 1 and any(n == "uav1" for _, n in counter.events)


def test_bad_team_starts_are_refused():
    cfg = load_config(None, [])
    spec = resolve_world("small")
    with pytest.raises(UserError, match="own start"):
        Simulator(spec, cfg, [1, 1], seed=0)
    with pytest.raises(UserError, match="1 to 8"):
        Simulator(spec, cfg, list(range(9)), seed=0)
