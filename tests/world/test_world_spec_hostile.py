"""Hostile world spec YAML: any file gives a world (whose rasters and URDF can be made) or one
UserError line, and a world beyond the limits of slam_uav/limits.py is refused at load."""

from __future__ import annotations

import copy
import time
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from user_errors import result_or_user_error

from slam_uav.errors import UserError
from slam_uav.world.truth_map import free_area_m2, truth_raster
from slam_uav.world.world_source import resolve_world, world_kind, write_spec
from slam_uav.world.world_spec import load_world_spec, worlds_dir
from slam_uav.world.world_urdf import world_urdf_files

SMALL_TEXT = (worlds_dir() / "small.yaml").read_text()
SMALL = yaml.safe_load(SMALL_TEXT)


def _use(spec) -> None:
    """What `worlds --describe` and `run` do with a loaded spec first."""
    if isinstance(spec, UserError):
        return
    truth_raster(spec)
    free_area_m2(spec)
    world_urdf_files(spec)


def _write(tmp_path: Path, data: bytes | str, name: str = "small.yaml") -> Path:
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


def _paths(node, prefix=()):
    """Every key path of a parsed YAML document."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


PATHS = [p for p in _paths(SMALL) if p]
hostile = st.one_of(
    st.none(),
    st.booleans(),
    st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 5e-324, 0.0]),
    st.integers(-(10**40), 10**40),
    st.floats(),
    st.floats(-60.0, 60.0),
    st.text(max_size=6),
    st.lists(st.floats(-1e4, 1e4), max_size=4),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)


def _mutated(path, action, value):
    doc = copy.deepcopy(SMALL)
    *parents, last = path
    node = doc
    for key in parents:
        node = node[key]
    if action == "delete":
        del node[last]
    else:
        node[last] = value
    return doc


@settings(max_examples=120)
@given(path=st.sampled_from(PATHS), action=st.sampled_from(["set", "delete"]), value=hostile)
def test_any_value_anywhere_in_a_valid_spec(tmp_path, path, action, value):
    text = yaml.safe_dump(_mutated(path, action, value))
    _use(result_or_user_error(load_world_spec, _write(tmp_path, text)))


@settings(max_examples=40)
@given(data=st.binary(max_size=300))
def test_random_bytes(tmp_path, data):
    path = _write(tmp_path, data)
    _use(result_or_user_error(load_world_spec, path))
    result_or_user_error(world_kind, path)


YAML_BYTES = st.sampled_from(b"-.:[]{}#&*!|>'\"\n 09e")


@settings(max_examples=40)
@given(
    cut=st.integers(0, len(SMALL_TEXT)),
    flips=st.lists(st.tuples(st.integers(0, len(SMALL_TEXT) - 1), YAML_BYTES), max_size=3),
)
def test_truncated_or_mutated_spec_file(tmp_path, cut, flips):
    data = bytearray(SMALL_TEXT.encode())
    for i, b in flips:
        data[i] = b
    _use(result_or_user_error(load_world_spec, _write(tmp_path, bytes(data[:cut]))))


def test_through_resolve_world_too(tmp_path, monkeypatch):
    """The --world path: kind detection, load, a generated URDF in the cache."""
    monkeypatch.setenv("SLAM_UAV_CACHE_DIR", str(tmp_path / "cache"))
    for text in ("[" * 2000, "\xff\xfe", "name: small\nwalls: 3\n", SMALL_TEXT + "\n  - [1"):
        path = _write(tmp_path, text.encode("utf-8", "surrogateescape"))
        path.write_bytes(text.encode("latin-1") if text == "\xff\xfe" else text.encode())
        got = result_or_user_error(resolve_world, str(path))
        assert isinstance(got, UserError), text[:20]


def _spec_with(**changes) -> str:
    doc = copy.deepcopy(SMALL)
    doc.update(changes)
    return yaml.safe_dump(doc)


def _walls_square(side_m: float) -> list[dict]:
    c = [[0.0, 0.0], [side_m, 0.0], [side_m, side_m], [0.0, side_m]]
    return [{"start": c[i], "end": c[(i + 1) % 4]} for i in range(4)]


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        (_spec_with(walls=[{"start": [0, 0], "end": [1e308, 0]}]), "less than or equal to 10000"),
        (_spec_with(walls=[{"start": [0, 0], "end": [float("inf"), 0]}]), "finite"),
        (_spec_with(walls=_walls_square(3000.0)), "wider than 1000 m"),
        (_spec_with(walls=_walls_square(400.0)), "more than 100000 m²"),
        (_spec_with(starts=[{"x": 50, "y": 50}] * 10), "start 0 (50, 50) lies outside"),
        (_spec_with(tour=[[4.8, 2.5], [40, 2.5]]), "tour waypoint 1 (40, 2.5) lies outside"),
    ],
)
def test_a_world_beyond_the_limits_is_refused_at_load(tmp_path, doc, needle):
    t0 = time.perf_counter()
    got = result_or_user_error(load_world_spec, _write(tmp_path, doc))
    assert isinstance(got, UserError) and needle in str(got), got
    assert time.perf_counter() - t0 < 5.0  # refused before a raster is allocated


def test_a_billion_laughs_spec_is_refused_quickly(tmp_path):
    lines = ["a0: &a0 [{start: [0, 0], end: [1, 0]}]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    doc = "\n".join(lines) + "\nname: small\nwalls: *a8\n"
    t0 = time.perf_counter()
    got = result_or_user_error(load_world_spec, _write(tmp_path, doc))
    assert isinstance(got, UserError)
    assert time.perf_counter() - t0 < 5.0


@settings(max_examples=40)
@given(description=st.text(max_size=40))
def test_any_description_writes_a_spec_that_loads_back(tmp_path, description):
    """An imported plan's id lands in the description, line breaks and all."""
    spec = load_world_spec("small").model_copy(update={"description": description})
    back = write_spec(spec, tmp_path / "copy.yaml")  # checks that the text loads back
    assert back.description == description
