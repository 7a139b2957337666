"""ROS ``map_server`` maps: an 8-bit image (PGM, or PNG on reading) plus a YAML description.

Grid convention (ours): ``values[row, col]`` int8, ``-1`` unknown, ``0..100`` occupancy, rows
along world +y with row 0 at ``origin_xy_m`` (world m of cell (0, 0)'s lower-left corner).
Image convention (ROS): pixel row 0 is the *top* of the map (largest y), so the image is the
grid flipped upside down. ``map_saver`` colours: free (0) -> 254, occupied (100) -> 0,
unknown (-1) -> 205; intermediate values are scaled linearly, ``round((100 - v) * 2.54)``,
which never produces 205, so unknown stays distinct.

Reading follows ``map_server``: ``occ = (255 - pixel) / 255`` (``pixel / 255`` with
``negate: 1``); in ``trinary`` mode (the default) ``occ > occupied_thresh`` -> 100, ``occ <
free_thresh`` -> 0, else -1; ``scale`` maps the band in between linearly to 1..99 and
``raw`` takes the pixel as the value.
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from PIL import Image, UnidentifiedImageError

from slam_uav.errors import UserError
from slam_uav.io.atomic import atomic_write_bytes, atomic_write_text
from slam_uav.io.text_file import read_user_text
from slam_uav.limits import MAX_IMAGE_PIXELS, check_coordinates, check_image_pixels

UNKNOWN_PIXEL = 205
OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196


def values_to_pixels(values: np.ndarray) -> np.ndarray:
    """ROS map_saver colours (uint8) of grid ``values`` (int8, -1 or 0..100), same layout."""
    v = np.asarray(values)
    pixels = np.rint((100.0 - v.astype(np.float64)) * 2.54).astype(np.uint8)
    pixels[v < 0] = UNKNOWN_PIXEL
    return pixels


def write_map(
    out_dir: str | os.PathLike[str],
    grid_values: np.ndarray,
    origin_xy_m: tuple[float, float],
    resolution_m: float,
    name: str = "map",
) -> tuple[Path, Path]:
    """Write ``<name>.pgm`` (binary P5) and ``<name>.yaml`` into ``out_dir``, each atomically.

    ``grid_values`` is ``[row = y, col = x]`` int8 with -1 unknown and 0..100 occupancy;
    ``origin_xy_m`` the world position (m) of cell (0, 0)'s lower-left corner; ``resolution_m``
    the cell side (m). The image is written top row first (highest y). Returns the two paths.
    Raises :class:`UserError` when ``out_dir`` cannot be written, ``ValueError`` for bad values.
    """
    values = np.asarray(grid_values)
    _check_values(values)
    if not (resolution_m > 0 and math.isfinite(resolution_m)):
        raise ValueError(f"resolution_m must be positive, got {resolution_m}")
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create output folder {out}: {exc.strerror or exc}") from None
    pgm_path, yaml_path = out / f"{name}.pgm", out / f"{name}.yaml"
    image = np.flipud(values_to_pixels(values))
    rows, cols = image.shape
    header = f"P5\n# CREATOR: slam_uav map_server {resolution_m:.6g} m/pix\n{cols} {rows}\n255\n"
    atomic_write_bytes(pgm_path, header.encode("ascii") + np.ascontiguousarray(image).tobytes())
    atomic_write_text(yaml_path, _yaml_text(pgm_path.name, origin_xy_m, resolution_m))
    return pgm_path, yaml_path


def _check_values(values: np.ndarray) -> None:
    if values.ndim != 2 or values.size == 0:
        raise ValueError(f"grid values must be a non-empty 2D array, got shape {values.shape}")
    if not np.issubdtype(values.dtype, np.integer):
        raise ValueError(f"grid values must be integers, got {values.dtype}")
    if values.min() < -1 or values.max() > 100:
        raise ValueError("grid values must be -1 (unknown) or 0..100")


def _yaml_text(image_name: str, origin_xy_m: tuple[float, float], resolution_m: float) -> str:
    x, y = (float(c) for c in origin_xy_m)
    return (
        f"image: {image_name}\n"
        "mode: trinary\n"
        f"resolution: {float(resolution_m)!r}\n"
        f"origin: [{x!r}, {y!r}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {OCCUPIED_THRESH}\n"
        f"free_thresh: {FREE_THRESH}\n"
    )


def read_map(yaml_path: str | os.PathLike[str]) -> tuple[np.ndarray, tuple[float, float], float]:
    """Load a map_server map: ``(values int8 [row = y, col = x], origin_xy_m, resolution_m)``.

    The image (PGM or PNG, path relative to the YAML file unless absolute) is flipped so row 0
    is at the origin's y. Honours ``negate``, ``occupied_thresh``, ``free_thresh`` and
    ``mode`` (trinary, scale, raw). A rotated origin (yaw != 0) is not supported. Any
    unreadable or malformed file raises :class:`UserError` with one line.
    """
    path = Path(yaml_path)
    meta = _read_yaml(path)
    resolution = _positive_float(meta, "resolution", path)
    origin = _origin(meta, path)
    negate = _flag(meta.get("negate", 0), "negate", path)
    occ_th = _fraction(meta, "occupied_thresh", path, OCCUPIED_THRESH)
    free_th = _fraction(meta, "free_thresh", path, FREE_THRESH)
    mode = meta.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise UserError(f"map {path}: unknown mode '{mode}' (trinary, scale or raw)")
    image_name = meta.get("image")
    if not isinstance(image_name, str) or not image_name:
        raise UserError(f"map {path}: 'image' must name the image file")
    image_path = Path(image_name) if Path(image_name).is_absolute() else path.parent / image_name
    pixels = _read_image(image_path)
    values = pixels_to_values(pixels, negate, occ_th, free_th, mode)
    return np.flipud(values).copy(), origin, resolution


def pixels_to_values(
    pixels: np.ndarray, negate: bool, occupied_thresh: float, free_thresh: float, mode: str
) -> np.ndarray:
    """map_server's interpretation of 8-bit ``pixels`` as int8 occupancy values (same layout)."""
    if mode == "raw":
        raw = pixels.astype(np.int16)
        return np.where(raw <= 100, raw, -1).astype(np.int8)
    occ = pixels.astype(np.float64) / 255.0 if negate else (255.0 - pixels) / 255.0
    values = np.full(pixels.shape, -1, dtype=np.int8)
    if mode == "scale":  # map_server: the band between the thresholds -> 1 .. 99
        ratio = (occ - free_thresh) / max(occupied_thresh - free_thresh, 1e-12)
        values[:] = np.rint(1.0 + 98.0 * np.clip(ratio, 0.0, 1.0)).astype(np.int8)
    values[occ > occupied_thresh] = 100
    values[occ < free_thresh] = 0
    return values


def read_map_yaml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The map YAML's mapping as is (no key checked); :class:`UserError` when unreadable."""
    return _read_yaml(Path(path))


def _read_yaml(path: Path) -> dict[str, Any]:
    text = read_user_text(path, "map file", "YAML")
    try:
        meta = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(f"map file {path} is not valid YAML: {first}") from None
    except RecursionError:  # the YAML composer recurses once per nesting level
        raise UserError(f"map file {path} is not a map: its YAML nests too deeply") from None
    if not isinstance(meta, dict):
        raise UserError(f"map file {path} must hold a mapping (image, resolution, origin, ...)")
    return meta


def _number(value: Any, key: str, path: Path) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise UserError(f"map {path}: '{key}' must be a finite number, got {value!r}")
    return float(value)


def _positive_float(meta: dict[str, Any], key: str, path: Path) -> float:
    if key not in meta:
        raise UserError(f"map {path}: missing '{key}'")
    value = _number(meta[key], key, path)
    if value <= 0:
        raise UserError(f"map {path}: '{key}' must be positive, got {value}")
    return value


def _fraction(meta: dict[str, Any], key: str, path: Path, default: float) -> float:
    value = _number(meta.get(key, default), key, path)
    if not 0.0 <= value <= 1.0:
        raise UserError(f"map {path}: '{key}' must be in [0, 1], got {value}")
    return value


def _flag(value: Any, key: str, path: Path) -> bool:
    if value in (0, 1) or isinstance(value, bool):
        return bool(value)
    raise UserError(f"map {path}: '{key}' must be 0 or 1, got {value!r}")


def _origin(meta: dict[str, Any], path: Path) -> tuple[float, float]:
    origin = meta.get("origin")
    if not isinstance(origin, list) or len(origin) not in (2, 3):
        raise UserError(f"map {path}: 'origin' must be [x, y, yaw], got {origin!r}")
    x, y = (_number(v, "origin", path) for v in origin[:2])
    check_coordinates((x, y), f"map {path}: 'origin'")
    yaw = _number(origin[2], "origin", path) if len(origin) == 3 else 0.0
    if abs(yaw) > 1e-9:
        raise UserError(f"map {path}: a rotated origin (yaw {yaw}) is not supported")
    return (x, y)


def _read_image(path: Path) -> np.ndarray:
    """8-bit grey pixels of a PGM/PNG; colour images are averaged over RGB like map_server.

    The size in the header is checked (:data:`slam_uav.limits.MAX_IMAGE_PIXELS`) before the
    pixels are decoded; Pillow's own decompression-bomb guard, higher, never speaks first."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as img:
                check_image_pixels(*img.size, f"map image {path}")
                img.load()
                pixels = _grey_pixels(img, path)
    except FileNotFoundError:
        raise UserError(f"map image {path} does not exist") from None
    except Image.DecompressionBombError:  # raised by Image.open above 1.8e8 pixels
        raise UserError(
            f"map image {path} has more than {MAX_IMAGE_PIXELS:,} pixels (limit, see "
            "slam_uav/limits.py)"
        ) from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(f"map image {path} cannot be read: {first}") from None
    return np.asarray(pixels, dtype=np.uint8)


def _grey_pixels(img: Image.Image, path: Path) -> np.ndarray:
    mode = img.mode
    if mode == "P":
        img = img.convert("RGBA")
        mode = img.mode
    if mode in ("L", "LA"):
        return np.asarray(img)[..., 0] if mode == "LA" else np.asarray(img)
    if mode in ("RGB", "RGBA"):
        rgb = np.asarray(img)[..., :3].astype(np.float64)
        return np.rint(rgb.mean(axis=-1)).astype(np.uint8)
    if mode == "1":
        return np.asarray(img.convert("L"))
    raise UserError(f"map image {path}: unsupported pixel format {mode}")
