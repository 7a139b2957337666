"""World specs: validation, geometry, committed URDF, loading into pybullet."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest
import yaml

from slam_uav.errors import UserError
from slam_uav.sim.world import load_world
from slam_uav.world.world_spec import (
    LIDAR_PLANE_Z_M,
    Box,
    Cylinder,
    WorldSpec,
    list_world_names,
    load_world_spec,
    urdf_path,
    worlds_dir,
)
from slam_uav.world.world_urdf import world_urdf_text

WORLDS = ("map1", "map2", "small")


@pytest.fixture(scope="module", params=WORLDS)
def spec(request: pytest.FixtureRequest) -> WorldSpec:
    return load_world_spec(request.param)


@pytest.fixture
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


def _outline(solid: Box | Cylinder, step_m: float = 0.005) -> np.ndarray:
    """Points (m) along a solid's footprint boundary."""
    if isinstance(solid, Cylinder):
        t = np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
        return np.column_stack(
            (solid.center[0] + solid.radius * np.cos(t), solid.center[1] + solid.radius * np.sin(t))
        )
    c = solid.footprint_xy()
    edges = []
    for a, b in zip(c, np.roll(c, -1, axis=0), strict=True):
        n = max(2, int(np.linalg.norm(b - a) / step_m))
        edges.append(a + (b - a) * np.linspace(0.0, 1.0, n)[:, None])
    return np.vstack(edges)


def _gap_m(a: Box | Cylinder, b: Box | Cylinder) -> float:
    """Footprint gap between two convex solids (negative when they overlap), m."""
    pts = _outline(a)
    return float(b.distance_xy(pts[:, 0], pts[:, 1]).min())


def _small_data() -> dict:
    return yaml.safe_load((worlds_dir() / "small.yaml").read_text())


def _write(tmp_path, data: dict, name: str = "custom"):
    data = {**data, "name": name}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


# ------------------------------------------------------------------ shipped worlds


def test_shipped_worlds_are_listed() -> None:
    assert set(WORLDS) <= set(list_world_names())


def test_spec_basics(spec: WorldSpec) -> None:
    assert len(spec.starts) == 10
    assert spec.description
    names = [s.name for s in spec.solids()]
    assert len(names) == len(set(names))
    assert "floor" not in names and "ceiling" not in names
    assert spec.floor_box().z_max == pytest.approx(0.0)
    assert spec.ceiling_box().z_min == pytest.approx(spec.wall_height_m)


def test_every_obstacle_cuts_the_lidar_plane(spec: WorldSpec) -> None:
    for solid in spec.obstacle_solids():
        assert solid.z_min < LIDAR_PLANE_Z_M < solid.z_max, solid.name


def test_map1_has_no_obstacles_and_enough_rooms() -> None:
    spec = load_world_spec("map1")
    assert spec.obstacles == []
    assert sum(len(w.doors) for w in spec.walls) >= 5
    assert all(1.0 <= d.width_m <= 1.2 for w in spec.walls for d in w.doors)


def test_map2_obstacles_of_every_kind_and_islands() -> None:
    spec = load_world_spec("map2")
    kinds = [o.kind for o in spec.obstacles]
    assert len(kinds) >= 12
    assert all(kinds.count(k) >= 3 for k in ("person", "cube", "barrier"))
    walls, obstacles = spec.wall_boxes(), spec.obstacle_solids()
    islands = [
        o
        for o in obstacles
        if min(_gap_m(o, w) for w in walls) >= 0.9
        and min(_gap_m(o, q) for q in obstacles if q is not o) >= 0.9
    ]
    assert len(islands) >= 6
    assert len(islands) < len(obstacles)  # some stand against a wall


@pytest.mark.parametrize(("name", "count"), [("map1", 4), ("map2", 6), ("small", 4)])
def test_anchor_counts_and_heights(name: str, count: int) -> None:
    spec = load_world_spec(name)
    heights = [a.position[2] for a in spec.anchors]
    assert len(spec.anchors) >= count
    assert len(set(heights)) == len(heights)
    if name != "small":
        assert all(0.5 <= h <= 2.3 for h in heights)


def test_anchors_sit_five_cm_off_a_wall(spec: WorldSpec) -> None:
    walls = spec.wall_boxes()
    for a in spec.anchors:
        x, y, z = a.position
        gaps = [float(w.distance_xy(x, y)) for w in walls]
        nearest = walls[int(np.argmin(gaps))]
        assert min(gaps) == pytest.approx(0.05, abs=1e-6), a.id
        assert nearest.z_min < z < nearest.z_max


def test_doors_split_walls_into_pieces() -> None:
    spec = load_world_spec("small")
    pieces = spec.walls[4].pieces(4, spec.wall_height_m)
    assert [b.name for b in pieces] == ["wall_4_0", "wall_4_1"]
    # the wall runs from (4, 0) to (4, 5), 0.15 m thick, with a 1.2 m door centred at 2.5 m
    ys = sorted((b.aabb_xy()[1], b.aabb_xy()[3]) for b in pieces)
    assert ys[0] == pytest.approx((-0.075, 1.9))
    assert ys[1] == pytest.approx((3.1, 5.075))


# ------------------------------------------------------------------ URDF


def test_committed_urdf_is_up_to_date(spec: WorldSpec) -> None:
    committed = urdf_path(spec.name).read_text()
    assert committed == world_urdf_text(spec), "run python tools/build_worlds.py"


def test_urdf_text_is_deterministic() -> None:
    spec = load_world_spec("map2")
    assert world_urdf_text(spec) == world_urdf_text(load_world_spec("map2"))


def test_urdf_loads_with_a_link_per_solid(spec: WorldSpec, client: int) -> None:
    world = load_world(client, spec)
    names = {s.name for s in spec.solids()} | {"floor", "ceiling"}
    assert set(world.link_index_by_name) == names
    assert world.floor_link_index == -1
    assert world.floor_link_names == ("floor",)
    assert world.is_ceiling(world.link_index_by_name["ceiling"])


def test_ray_at_lidar_height_hits_the_known_wall(client: int) -> None:
    spec = load_world_spec("small")
    world = load_world(client, spec)
    # start 0 is at (1.5, 2.5); the west wall's inner face is at x = 0.075
    hit = p.rayTest([1.5, 2.5, 0.9], [-5.0, 2.5, 0.9], physicsClientId=client)[0]
    assert hit[0] == world.body_id
    assert world.link_name_by_index[hit[1]] == "wall_3_0"
    assert hit[2] * 6.5 == pytest.approx(1.425, abs=0.01)
    # through the doorway to the cube (x 5.5 .. 6.5)
    hit = p.rayTest([1.5, 2.5, 0.9], [10.0, 2.5, 0.9], physicsClientId=client)[0]
    assert world.link_name_by_index[hit[1]] == "cube_1"
    assert hit[3][0] == pytest.approx(5.5, abs=0.01)
    # down to the floor (the base link)
    hit = p.rayTest([1.5, 2.5, 0.9], [1.5, 2.5, -1.0], physicsClientId=client)[0]
    assert world.is_floor(hit[1]) and hit[3][2] == pytest.approx(0.0, abs=1e-3)


def test_rotated_barrier_is_where_the_spec_says(client: int) -> None:
    spec = load_world_spec("map2")
    world = load_world(client, spec)
    barrier = next(s for s in spec.obstacle_solids() if s.name == "barrier_5")
    # a ray along the barrier's normal through its centre stops on its face, 0.05 m out
    n = np.array([-math.sin(barrier.yaw_rad), math.cos(barrier.yaw_rad), 0.0])
    c = np.array([barrier.center[0], barrier.center[1], 0.9])
    hit = p.rayTest((c + 0.5 * n).tolist(), c.tolist(), physicsClientId=client)[0]
    assert world.link_name_by_index[hit[1]] == "barrier_5"
    assert hit[2] * 0.5 == pytest.approx(0.45, abs=0.01)


def test_load_world_from_a_spec_file_uses_the_urdf_next_to_it(tmp_path, client: int) -> None:
    path = _write(tmp_path, _small_data())
    spec = load_world_spec(path)
    with pytest.raises(UserError, match="build_worlds"):
        load_world(client, spec)
    path.with_suffix(".urdf").write_text(world_urdf_text(spec))
    assert load_world(client, spec).link_index_by_name["cube_1"] >= 0


# ------------------------------------------------------------------ bad specs


def _assert_one_line_user_error(excinfo: pytest.ExceptionInfo, *words: str) -> None:
    msg = str(excinfo.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


def test_unknown_world_name() -> None:
    with pytest.raises(UserError) as excinfo:
        load_world_spec("foo")
    _assert_one_line_user_error(excinfo, "unknown world 'foo'", "map1", "map2", "small")


def test_missing_file(tmp_path) -> None:
    with pytest.raises(UserError) as excinfo:
        load_world_spec(tmp_path / "nope.yaml")
    _assert_one_line_user_error(excinfo, "not found")


def test_broken_yaml(tmp_path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("name: broken\nwalls: [\n  - {start: [0, 0]\n")
    with pytest.raises(UserError) as excinfo:
        load_world_spec(path)
    _assert_one_line_user_error(excinfo, "not valid YAML", "line")


def test_door_wider_than_its_wall(tmp_path) -> None:
    data = _small_data()
    data["walls"][4]["doors"] = [{"center_m": 2.5, "width_m": 6.0}]
    with pytest.raises(UserError) as excinfo:
        load_world_spec(_write(tmp_path, data))
    _assert_one_line_user_error(excinfo, "walls.4", "does not fit")


def test_nine_starts(tmp_path) -> None:
    data = _small_data()
    data["starts"] = data["starts"][:9]
    with pytest.raises(UserError) as excinfo:
        load_world_spec(_write(tmp_path, data))
    _assert_one_line_user_error(excinfo, "starts", "exactly 10", "got 9")


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (lambda d: d["anchors"].append(dict(d["anchors"][0])), ("anchor ids must be unique",)),
        (lambda d: d.update(colour="red"), ("colour", "unknown key")),
        (lambda d: d["obstacles"][0].update(kind="sofa"), ("obstacles.0.kind",)),
        (lambda d: d["walls"][4]["doors"][0].update(width_m=0.8), ("width_m",)),
        (lambda d: d["obstacles"][0].update(name="box_1"), ("must start with its kind",)),
    ],
)
def test_other_invalid_specs(tmp_path, edit, words) -> None:
    data = _small_data()
    edit(data)
    with pytest.raises(UserError) as excinfo:
        load_world_spec(_write(tmp_path, data))
    _assert_one_line_user_error(excinfo, *words)


def test_a_world_without_tour_loads_but_refuses_to_fly_one(tmp_path) -> None:
    data = _small_data()
    del data["tour"]
    spec = load_world_spec(_write(tmp_path, data))
    assert spec.tour == [] and spec.tour_length_m() == 0.0
    with pytest.raises(UserError) as excinfo:
        spec.check_tour()
    _assert_one_line_user_error(excinfo, "no scripted tour", "--nav target")


def test_spec_name_must_match_file_name(tmp_path) -> None:
    path = tmp_path / "other.yaml"
    path.write_text((worlds_dir() / "small.yaml").read_text())
    with pytest.raises(UserError) as excinfo:
        load_world_spec(path)
    _assert_one_line_user_error(excinfo, "name 'small'")
