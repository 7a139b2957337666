"""The limits of slam_uav/limits.py, each refused from a crafted file (the image headers, the
world footprint and coordinates and the alias bombs are also in the readers' hostile tests:
tests/io/test_map_server_hostile.py, tests/world/test_world_spec_hostile.py,
tests/test_config_hostile.py, tests/test_cli_hostile.py)."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest
import yaml

from slam_uav import limits
from slam_uav.errors import UserError
from slam_uav.io.houseexpo import read_contour
from slam_uav.io.map_server import write_map
from slam_uav.world.map_world import import_map_server


def test_every_limit_is_explained_in_the_module_docstring():
    names = [n for n in vars(limits) if n.startswith(("MAX_", "MIN_"))]
    assert len(names) >= 6
    for name in names:
        assert f":data:`{name}`" in limits.__doc__, name


def test_a_contour_of_too_many_vertices_is_refused_before_the_pairwise_check(tmp_path):
    n = limits.MAX_CONTOUR_VERTICES + 1
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    path = tmp_path / "round.json"
    path.write_text(json.dumps({"verts": np.column_stack((9 * np.cos(a), 9 * np.sin(a))).tolist()}))
    t0 = time.perf_counter()
    with pytest.raises(UserError, match=f"{n} vertices, more than"):
        read_contour(path)
    assert time.perf_counter() - t0 < 1.0
    path.write_text(json.dumps({"verts": np.column_stack((np.cos(a), np.sin(a)))[:-1].tolist()}))
    assert len(read_contour(path)[0]) == n - 1  # at the limit: read


@pytest.mark.parametrize(("resolution", "needle"), [(1e-4, "finer than"), (2.0, "coarser than")])
def test_a_map_cell_outside_the_resolution_limits_is_refused(tmp_path, resolution, needle):
    values = np.full((20, 20), 100, dtype=np.int8)
    values[2:-2, 2:-2] = 0
    write_map(tmp_path, values, (0.0, 0.0), 0.1)
    meta = {"image": "map.pgm", "resolution": resolution, "origin": [0.0, 0.0, 0.0]}
    (tmp_path / "map.yaml").write_text(yaml.safe_dump(meta))
    with pytest.raises(UserError, match=needle):
        import_map_server(tmp_path / "map.yaml")


def test_document_values_count_aliases_and_cycles():
    shared = [1] * 10
    limits.check_document_size({"a": [shared] * 10}, "doc", limit=200)  # 1 + 2 + 10 + 100
    with pytest.raises(UserError, match="more than 100 values"):
        limits.check_document_size({"a": [shared] * 10}, "doc", limit=100)
    cycle: list = []
    cycle.append(cycle)
    with pytest.raises(UserError, match="more than"):
        limits.check_document_size(cycle, "doc")


def test_extent_and_coordinates_at_and_beyond_the_limits():
    side = limits.MAX_WORLD_SIDE_M
    assert limits.extent_problem(0.0, 0.0, side, 1.0) is None
    assert "wider than" in limits.extent_problem(0.0, 0.0, side + 1.0, 1.0)
    area_side = math.sqrt(limits.MAX_WORLD_AREA_M2)
    assert limits.extent_problem(0.0, 0.0, area_side, area_side * 0.999) is None
    assert "m², more than" in limits.extent_problem(0.0, 0.0, area_side, area_side * 1.01)
    assert limits.coordinate_problem([limits.MAX_COORDINATE_M, -limits.MAX_COORDINATE_M]) is None
    for bad in (math.nan, math.inf, 1e308):
        assert limits.coordinate_problem([0.0, bad]) is not None
