"""map_server PGM + YAML: round trip, image orientation and colours, YAML fields, bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from slam_uav.errors import UserError
from slam_uav.io.map_server import read_map, write_map

ORIGIN = (-3.25, 1.5)
RES = 0.05


def _trinary_map() -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.choice(np.array([-1, 0, 100], dtype=np.int8), size=(37, 53))


def _read_pgm(path: Path) -> np.ndarray:
    with Image.open(path) as img:
        assert img.format == "PPM" and img.mode == "L"  # Pillow reads P5 as PPM/L
        return np.asarray(img)


def test_round_trip(tmp_path: Path) -> None:
    values = _trinary_map()
    pgm, yml = write_map(tmp_path, values, ORIGIN, RES)
    assert pgm == tmp_path / "map.pgm" and yml == tmp_path / "map.yaml"
    back, origin, res = read_map(yml)
    assert back.dtype == np.int8
    np.testing.assert_array_equal(back, values)
    assert origin == pytest.approx(ORIGIN) and res == pytest.approx(RES)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.pgm", "map.yaml"]  # no temps


def test_orientation_and_colours(tmp_path: Path) -> None:
    values = np.full((10, 6), -1, dtype=np.int8)
    values[9, 2] = 100  # high y: the top of the image
    values[0, 4] = 0  # the origin's row: the bottom of the image
    values[5, 0] = 50
    pgm, _ = write_map(tmp_path, values, ORIGIN, RES, name="office")
    assert pgm.name == "office.pgm"
    assert pgm.read_bytes().startswith(b"P5\n")
    image = _read_pgm(pgm)
    assert image.shape == (10, 6)
    assert image[0, 2] == 0  # occupied
    assert image[9, 4] == 254  # free
    assert image[4, 0] == 127  # 50 -> half way: round(50 * 2.54)
    assert image[9, 0] == 205  # unknown
    assert (image == 205).sum() == 57


def test_intermediate_values_are_thresholded_on_reading(tmp_path: Path) -> None:
    values = np.array([[0, 10, 19, 20, 50, 64, 65, 66, 100, -1]], dtype=np.int8)
    _, yml = write_map(tmp_path, values, (0.0, 0.0), 0.1)
    back, _, _ = read_map(yml)
    # occ = (255 - pixel) / 255: free below 0.196, occupied above 0.65 (map_server trinary);
    # 19 -> pixel 206 -> occ 0.192 (free), 20 -> 203 -> 0.204, 64 -> 91 -> 0.643, 65 -> 89 -> 0.651
    assert back.tolist() == [[0, 0, 0, -1, -1, -1, 100, 100, 100, -1]]


def test_yaml_fields(tmp_path: Path) -> None:
    _, yml = write_map(tmp_path, _trinary_map(), ORIGIN, RES)
    meta = yaml.safe_load(yml.read_text())
    assert meta == {
        "image": "map.pgm",
        "mode": "trinary",
        "resolution": RES,
        "origin": [ORIGIN[0], ORIGIN[1], 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }


def test_reads_png_with_negate_and_thresholds(tmp_path: Path) -> None:
    # negate 1: occ = pixel / 255; thresholds 0.9 / 0.1; occ 0.50 and 0.102 are unknown
    pixels = np.array([[255, 240, 128], [20, 0, 26]], dtype=np.uint8)  # top row first
    Image.fromarray(pixels, mode="L").save(tmp_path / "m.png")
    (tmp_path / "m.yaml").write_text(
        "image: m.png\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\nnegate: 1\n"
        "occupied_thresh: 0.9\nfree_thresh: 0.1\n"
    )
    values, origin, res = read_map(tmp_path / "m.yaml")
    assert values.tolist() == [[0, 0, -1], [100, 100, -1]]  # row 0 = bottom image row
    assert origin == (1.0, 2.0) and res == 0.1


def test_reads_colour_images_by_averaging(tmp_path: Path) -> None:
    rgb = np.zeros((1, 2, 3), dtype=np.uint8)
    rgb[0, 0] = (254, 254, 254)
    rgb[0, 1] = (0, 0, 30)
    Image.fromarray(rgb, mode="RGB").save(tmp_path / "c.png")
    (tmp_path / "c.yaml").write_text("image: c.png\nresolution: 0.05\norigin: [0, 0, 0]\n")
    values, _, _ = read_map(tmp_path / "c.yaml")
    assert values.tolist() == [[0, 100]]


@pytest.mark.parametrize(
    ("yaml_text", "message"),
    [
        ("image: [unclosed\n", "not valid YAML"),
        ("- just\n- a list\n", "must hold a mapping"),
        ("image: map.pgm\norigin: [0, 0, 0]\n", "missing 'resolution'"),
        ("image: map.pgm\nresolution: -1\norigin: [0, 0, 0]\n", "must be positive"),
        ("image: map.pgm\nresolution: fine\norigin: [0, 0, 0]\n", "finite number"),
        ("image: map.pgm\nresolution: 0.05\norigin: 3\n", "'origin' must be"),
        ("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 1.2]\n", "rotated origin"),
        ("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 2\n", "'negate'"),
        ("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fancy\n", "unknown mode"),
        ("image: map.pgm\nresolution: 0.05\norigin: [0, 0]\nfree_thresh: 3\n", "'free_thresh'"),
        ("resolution: 0.05\norigin: [0, 0, 0]\n", "'image'"),
        ("image: nowhere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n", "does not exist"),
    ],
)
def test_bad_yaml_is_a_user_error(tmp_path: Path, yaml_text: str, message: str) -> None:
    write_map(tmp_path, _trinary_map(), ORIGIN, RES)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml_text)
    with pytest.raises(UserError, match=message) as err:
        read_map(bad)
    assert "\n" not in str(err.value)


def test_bad_files_are_user_errors(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="cannot read map file"):
        read_map(tmp_path / "missing.yaml")
    (tmp_path / "junk.pgm").write_bytes(b"P5\n12 nonsense")
    (tmp_path / "junk.yaml").write_text("image: junk.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(UserError, match="cannot be read"):
        read_map(tmp_path / "junk.yaml")
    (tmp_path / "binary.yaml").write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(UserError):
        read_map(tmp_path / "binary.yaml")


def test_unwritable_output_is_a_user_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(UserError):
        write_map(blocker / "out", _trinary_map(), ORIGIN, RES)


def test_bad_values_are_rejected(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="-1"):
        write_map(tmp_path, np.array([[0, 101]], dtype=np.int16), ORIGIN, RES)
    with pytest.raises(ValueError, match="2D"):
        write_map(tmp_path, np.zeros(4, dtype=np.int8), ORIGIN, RES)
    assert not (tmp_path / "map.pgm").exists()
