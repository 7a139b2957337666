"""Two quadrotors map the small world together (issue 16): the run ends on the merged map's
coverage with no collision of any kind, every message is counted, and the results hold the
team's and each vehicle's figures."""

from __future__ import annotations

import json

import pytest

from slam_uav.config import load_config
from slam_uav.errors import UserError
from slam_uav.mission.outputs import run_team_mission
from slam_uav.mission.team_mission import spread_starts
from slam_uav.world.world_source import resolve_world


@pytest.fixture(scope="module")
def team_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("team")
    cfg = load_config(None, ["seed=0", "mission.max_time_s=90"])
    outcome = run_team_mission("small", "target", [0, 8], cfg, out, rrd_path=out / "run.rrd")
    return outcome, out


@pytest.mark.slow
def test_two_vehicles_map_the_small_world(team_run):
    outcome, out = team_run
    r = outcome.results
    assert r["vehicles"] == 2 and r["starts"] == [0, 8] and len(r["uav"]) == 2
    assert r["completed"] and r["reason"] == "coverage"
    assert r["collisions"] == 0
    assert r["min_separation_m"] > 0.5
    assert r["map_precision"] > 0.9 and r["map_recall"] > 0.9
    c = r["comms"]
    assert c["messages_sent"] > 20 and c["bytes_sent"] > 10_000
    # two vehicles: each message has one receiver, and its fate is known or still open
    assert (
        c["messages_delivered"] + c["messages_dropped"] + c["messages_in_flight_at_end"]
        == (c["messages_sent"])
    )
    for u in r["uav"]:
        assert u["ate_rmse_m"] < 0.1 and u["distance_m"] > 1.0
    # both flew: neither sat at its start while the other did the work
    assert min(u["distance_m"] for u in r["uav"]) > 0.25 * r["distance_m"]
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk["vehicles"] == 2
    assert (out / "uav1" / "trajectory_gt.tum").is_file() and (out / "map.pgm").is_file()


def test_spread_starts_take_the_farthest_start_each_time():
    spec = resolve_world("small")
    chosen = spread_starts(spec, 3, first=0)
    assert chosen[0] == 0 and len(set(chosen)) == 3
    xy = [spec.starts[i].xy for i in range(len(spec.starts))]
    # the second is the start farthest from the first
    d = [((x - xy[0][0]) ** 2 + (y - xy[0][1]) ** 2) for x, y in xy]
    assert chosen[1] == max(range(len(d)), key=d.__getitem__)
    with pytest.raises(UserError, match="starts"):
        spread_starts(spec, len(spec.starts) + 1)


@pytest.mark.slow
def test_the_recording_has_each_vehicle_and_the_messages(team_run):
    import rerun as rr

    _, out = team_run
    paths = {
        c.entity_path
        for c in rr.chunk.RrdReader(out / "run.rrd").stream().to_chunks()
        if not c.is_empty
    }
    for i in (0, 1):
        for part in ("est", "truth", "est/body", "lidar", "truth_path"):
            assert f"/world/uav/{i}/{part}" in paths, (i, part)
    assert "/world/team/messages" in paths and "/world/map/occupancy" in paths
    assert "/world/est/uav" not in paths  # no single-vehicle entities in a team recording


def test_one_vehicle_is_the_single_vehicle_run():
    """``--vehicles 1`` (and ``--starts`` naming only ``--start``) fly today's Mission, whose
    results the golden tests pin; a team needs two starts or more."""
    from slam_uav.cli import _team_starts

    assert _team_starts("small", 0, 1, None) is None
    assert _team_starts("small", 3, 1, "3") is None
    assert _team_starts("small", 0, 2, None) == spread_starts(resolve_world("small"), 2, 0)
    assert _team_starts("small", 0, 1, "4,2") == [4, 2]
