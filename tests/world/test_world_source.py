"""--world resolution: kinds, the URDF cache, spec files written and loaded back, world lists."""

from __future__ import annotations

import json

import pybullet as p
import pytest

from slam_uav.errors import UserError
from slam_uav.sim.world import load_world
from slam_uav.world.floorplan import generate_floor_plan
from slam_uav.world.world_source import (
    materialize_world_list,
    parse_world_list,
    resolve_world,
    world_kind,
    world_label,
    write_spec,
)
from slam_uav.world.world_spec import worlds_dir

PLAN = {"verts": [[0, 0], [6, 0], [6, 4], [0, 4]], "id": "box"}


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SLAM_UAV_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_kinds(tmp_path):
    (tmp_path / "plan.json").write_text(json.dumps(PLAN))
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    assert world_kind("map2") == "name"
    assert world_kind(worlds_dir() / "small.yaml") == "spec"
    assert world_kind(str(tmp_path / "plan.json")) == "houseexpo"
    assert world_kind(str(tmp_path / "m.yaml")) == "map_server"
    with pytest.raises(UserError, match="does not exist"):
        world_kind(str(tmp_path / "nope.json"))
    (tmp_path / "m.pgm").write_bytes(b"P5\n1 1\n255\n\x00")
    with pytest.raises(UserError, match="pass its map_server YAML"):
        world_kind(str(tmp_path / "m.pgm"))
    assert world_label(str(tmp_path / "plan.json")) == "plan" and world_label("map1") == "map1"


def test_shipped_worlds_keep_their_committed_urdf(cache):
    spec = resolve_world("small")
    assert spec.urdf_file == worlds_dir() / "small.urdf"
    assert not cache.exists()


def test_an_imported_world_gets_a_cached_urdf_that_pybullet_loads(tmp_path, cache):
    (tmp_path / "plan.json").write_text(json.dumps(PLAN))
    spec = resolve_world(str(tmp_path / "plan.json"))
    assert spec.urdf_file.parent == cache / "worlds" and spec.urdf_file.is_file()
    assert list(cache.glob("worlds/*.tmp")) == []
    again = resolve_world(str(tmp_path / "plan.json"))
    assert again.urdf_file == spec.urdf_file and again is not spec
    cid = p.connect(p.DIRECT)
    try:
        world = load_world(cid, spec)
        assert set(world.link_index_by_name) == {s.name for s in spec.solids()} | {
            "floor",
            "ceiling",
        }
    finally:
        p.disconnect(cid)


def test_a_written_spec_loads_back_to_the_same_world(tmp_path):
    spec = generate_floor_plan(3, 80.0, 2)
    written = write_spec(spec, tmp_path / "office_a.yaml")
    back = resolve_world(str(tmp_path / "office_a.yaml"))
    assert written.name == back.name == "office_a"
    assert back.model_dump() == {**spec.model_dump(), "name": "office_a"}
    assert back.urdf_file.is_file()  # no URDF beside it: generated into the cache
    for bad in ("Office.yaml", "office.txt", "missing/office.yaml"):
        with pytest.raises(UserError):
            write_spec(spec, tmp_path / bad)
    assert sorted(f.name for f in tmp_path.iterdir() if f.is_file()) == ["office_a.yaml"]


def test_world_lists_expand_generated_worlds(tmp_path):
    entries = parse_world_list("small, generated:2:7")
    assert entries == ["small", (2, 7)]
    worlds = materialize_world_list(entries, tmp_path)
    assert worlds[0] == "small"
    assert [w.rsplit("/", 1)[-1] for w in worlds[1:]] == ["gen_s7.yaml", "gen_s8.yaml"]
    first = (tmp_path / "worlds" / "gen_s7.yaml").read_text()
    materialize_world_list(entries, tmp_path)  # the same seed writes the same spec
    assert (tmp_path / "worlds" / "gen_s7.yaml").read_text() == first
    assert resolve_world(worlds[1]).name == "gen_s7"
    for bad in ("generated:x", "generated:0", "generated", "atlantis"):
        with pytest.raises(UserError):
            parse_world_list(bad)
