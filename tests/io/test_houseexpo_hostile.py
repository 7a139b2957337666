"""Hostile HouseExpo JSON: whatever the file holds, the reader gives a contour or one UserError
line (never another exception type), and the world import does the same."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from user_errors import result_or_user_error

from slam_uav.errors import UserError
from slam_uav.io.houseexpo import read_contour
from slam_uav.world.houseexpo import import_houseexpo

SQUARE = {"verts": [[0, 0], [6, 0], [6, 5], [0, 5]], "id": "square"}
VALID = json.dumps(SQUARE).encode()

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.sampled_from([0, -1, 1e308, -1e308, 5e-324, 10**309]),
)
json_values = st.recursive(
    st.none() | st.booleans() | numbers | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=5), inner),
    max_leaves=20,
)


def _write(tmp_path: Path, data: bytes, name: str = "plan.json") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def _check_contour(got) -> None:
    if not isinstance(got, UserError):
        pts, plan_id = got
        assert pts.ndim == 2 and pts.shape[1] == 2 and len(pts) >= 3
        assert np.isfinite(pts).all() and isinstance(plan_id, str)


@settings(max_examples=60)
@given(data=st.binary(max_size=300))
def test_random_bytes(tmp_path, data):
    _check_contour(result_or_user_error(read_contour, _write(tmp_path, data)))


@settings(max_examples=60)
@given(doc=json_values)
def test_any_json_document(tmp_path, doc):
    text = json.dumps(doc, allow_nan=True).encode()
    _check_contour(result_or_user_error(read_contour, _write(tmp_path, text)))


@settings(max_examples=60)
@given(verts=st.lists(st.lists(numbers, min_size=0, max_size=3), max_size=8))
def test_any_vertex_list(tmp_path, verts):
    text = json.dumps({"verts": verts, "id": "x"}, allow_nan=True).encode()
    _check_contour(result_or_user_error(read_contour, _write(tmp_path, text)))


@settings(max_examples=60)
@given(cut=st.integers(0, len(VALID)), flips=st.lists(st.tuples(st.integers(0, len(VALID) - 1),
       st.integers(0, 255)), max_size=4))  # fmt: skip
def test_truncated_or_mutated_valid_plan(tmp_path, cut, flips):
    data = bytearray(VALID)
    for i, b in flips:
        data[i] = b
    _check_contour(result_or_user_error(read_contour, _write(tmp_path, bytes(data[:cut]))))


def test_deeply_nested_json_is_one_line(tmp_path):
    got = result_or_user_error(read_contour, _write(tmp_path, b"[" * 100_000))
    assert isinstance(got, UserError)


def test_a_huge_integer_coordinate_is_one_line(tmp_path):
    plan = json.dumps({"verts": [[0, 0], [10**400, 0], [0, 5]]}).encode()
    got = result_or_user_error(read_contour, _write(tmp_path, plan))
    assert isinstance(got, UserError)


# the import on top (walls, completion): small plans only, the completion rasterises them
small = st.floats(min_value=-12.0, max_value=12.0, allow_nan=False)


@settings(max_examples=12)
@given(verts=st.lists(st.tuples(small, small), min_size=3, max_size=7))
def test_import_of_random_polygons(tmp_path, verts):
    path = _write(tmp_path, json.dumps({"verts": verts, "id": "rand"}).encode())
    got = result_or_user_error(import_houseexpo, path)
    if not isinstance(got, UserError):
        assert len(got.starts) == 10 and got.walls


@settings(max_examples=8)
@given(scale=st.sampled_from([1e-7, 1e-5, 1e-3, 1e5, 1e8, 1e300]))
def test_import_of_tiny_and_huge_plans(tmp_path, scale):
    verts = (np.array(SQUARE["verts"], dtype=float) * scale).tolist()
    path = _write(tmp_path, json.dumps({"verts": verts}).encode())
    result_or_user_error(import_houseexpo, path)


def test_a_plan_with_edges_shorter_than_a_wall_may_be_is_one_line(tmp_path):
    """Vertices 4e-7 m apart (kept by the reader) made walls shorter than a wall's minimum."""
    verts = [[0, 0], [6, 0], [6, 5], [3.0000004, 5], [3, 5], [0, 5]]
    path = _write(tmp_path, json.dumps({"verts": verts}).encode())
    got = result_or_user_error(import_houseexpo, path)
    if not isinstance(got, UserError):
        assert len(got.walls) == 5  # the tiny edge dropped with its duplicate vertex
