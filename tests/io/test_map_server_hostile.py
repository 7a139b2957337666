"""Hostile map_server maps: any YAML or image gives a map (a world) or one UserError line, and
an image whose header claims too many pixels is refused before it is decoded."""

from __future__ import annotations

import io
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image
from user_errors import result_or_user_error

from slam_uav.errors import UserError
from slam_uav.io.map_server import read_map, write_map
from slam_uav.limits import MAX_IMAGE_PIXELS
from slam_uav.world.map_world import import_map_server

GOOD_YAML = "image: map.pgm\nresolution: 0.1\norigin: [-1.0, -2.0, 0.0]\n"


def _room(n: int = 40) -> np.ndarray:
    values = np.full((n, n), 100, dtype=np.int8)
    values[3:-3, 3:-3] = 0
    values[n // 2, 5:9] = -1
    return values


@pytest.fixture(scope="module")
def valid_files(tmp_path_factory) -> dict[str, bytes]:
    folder = tmp_path_factory.mktemp("valid")
    pgm, yml = write_map(folder, _room(), (-1.0, -2.0), 0.1)
    buf = io.BytesIO()
    Image.fromarray(np.flipud(np.where(_room() == 0, 254, 0).astype(np.uint8))).save(buf, "PNG")
    return {"pgm": pgm.read_bytes(), "yaml": yml.read_bytes(), "png": buf.getvalue()}


def _map(tmp_path: Path, yaml_text: str | bytes, image: bytes, name: str = "map.pgm") -> Path:
    (tmp_path / name).write_bytes(image)
    path = tmp_path / "map.yaml"
    path.write_bytes(yaml_text if isinstance(yaml_text, bytes) else yaml_text.encode())
    return path


def _check_map(got) -> None:
    if not isinstance(got, UserError):
        values, origin, res = got
        assert values.ndim == 2 and values.dtype == np.int8 and values.size
        assert res > 0 and all(np.isfinite(origin))


yaml_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=10),
)
yaml_values = st.recursive(yaml_scalars, lambda inner: st.lists(inner, max_size=4), max_leaves=8)
MAP_KEYS = ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"]


@settings(max_examples=60)
@given(data=st.binary(max_size=200))
def test_random_yaml_bytes(tmp_path, valid_files, data):
    _check_map(result_or_user_error(read_map, _map(tmp_path, data, valid_files["pgm"])))


@settings(max_examples=80)
@given(fields=st.dictionaries(st.sampled_from(MAP_KEYS), yaml_values, max_size=7))
def test_any_field_values(tmp_path, valid_files, fields):
    meta = {"image": "map.pgm", "resolution": 0.1, "origin": [0, 0, 0], **fields}
    text = yaml.safe_dump(meta)
    _check_map(result_or_user_error(read_map, _map(tmp_path, text, valid_files["pgm"])))


@settings(max_examples=60)
@given(
    kind=st.sampled_from(["pgm", "png"]),
    cut=st.floats(0.0, 1.0),
    flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), max_size=4),
)
def test_truncated_or_mutated_images(tmp_path, valid_files, kind, cut, flips):
    data = bytearray(valid_files[kind])
    for where, b in flips:
        data[int(where * (len(data) - 1))] = b
    data = bytes(data[: int(cut * len(data))])
    path = _map(tmp_path, GOOD_YAML.replace("map.pgm", f"map.{kind}"), data, f"map.{kind}")
    _check_map(result_or_user_error(read_map, path))


@settings(max_examples=40)
@given(data=st.binary(max_size=300))
def test_random_image_bytes(tmp_path, data):
    _check_map(result_or_user_error(read_map, _map(tmp_path, GOOD_YAML, data)))


def test_deeply_nested_yaml_is_one_line(tmp_path, valid_files):
    got = result_or_user_error(read_map, _map(tmp_path, "[" * 2_000, valid_files["pgm"]))
    assert isinstance(got, UserError)


# -- the world made of a map: small random maps, any resolution and origin


@settings(max_examples=15)
@given(
    cells=st.lists(st.sampled_from([-1, 0, 0, 0, 100]), min_size=16, max_size=144),
    resolution=st.sampled_from([1e-300, 1e-6, 0.05, 0.5, 3.0, 1e3, 1e300]),
    origin=st.sampled_from([0.0, -7.5, 1e4, 1e6, 1e308, -1e308]),
)
def test_import_of_random_maps(tmp_path, cells, resolution, origin):
    side = int(np.sqrt(len(cells)))
    values = np.array(cells[: side * side], dtype=np.int8).reshape(side, side)
    values[1:-1, 1:-1] = np.where(values[1:-1, 1:-1] == 100, 100, 0)  # some free space
    write_map(tmp_path, values, (0.0, 0.0), 0.1)
    meta = {"image": "map.pgm", "resolution": resolution, "origin": [origin, origin, 0.0]}
    (tmp_path / "map.yaml").write_text(yaml.safe_dump(meta))
    got = result_or_user_error(import_map_server, tmp_path / "map.yaml")
    if not isinstance(got, UserError):
        assert len(got.starts) == 10


# -- the pixel limit, checked from the header (crafted files of a few bytes)


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    crc = zlib.crc32(kind + data) & 0xFFFFFFFF
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def _png_header(width: int, height: int) -> bytes:
    """A PNG whose header claims ``width`` x ``height`` 8-bit grey pixels: ~100 bytes."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    idat = zlib.compress(b"\0" * 64)
    return (
        b"\x89PNG\r\n\x1a\n"
        + _png_chunk(b"IHDR", ihdr)
        + _png_chunk(b"IDAT", idat)
        + _png_chunk(b"IEND", b"")
    )


@pytest.mark.parametrize(
    ("name", "image"),
    [
        ("bomb.pgm", b"P5 40000 25000 255\n" + b"\0" * 64),  # 1e9 pixels (Pillow: error)
        ("bomb.png", _png_header(40000, 25000)),
        ("big.pgm", b"P5 10000 10000 255\n" + b"\0" * 64),  # 1e8 (Pillow: a warning)
        ("big.png", _png_header(7000, 7000)),  # 4.9e7: below Pillow's guard
    ],
)
def test_an_image_claiming_too_many_pixels_is_refused_from_its_header(
    tmp_path, name, image, recwarn
):
    path = _map(tmp_path, GOOD_YAML.replace("map.pgm", name), image, name)
    with pytest.raises(UserError, match="pixels") as err:
        read_map(path)
    assert f"{MAX_IMAGE_PIXELS:,}" in str(err.value) and "\n" not in str(err.value)
    assert not [w for w in recwarn if "decompression" in str(w.message).lower()]
