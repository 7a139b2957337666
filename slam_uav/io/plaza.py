"""Reader for the CMU ranging-radio datasets ("Plaza" format, Djugash et al. 2009).

A dataset is named by a prefix ``PREFIX`` and consists of three files:

* ``PREFIX_DR.txt`` -- odometry increments, one per row: ``t delta_distance delta_heading``
  (s, m travelled along the heading since the previous row, rad turned since the previous row).
* ``PREFIX_TD.txt`` -- ranges, one per row: ``t sender_id beacon_id range`` (s, -, -, m).
* ``PREFIX_.mat`` -- MATLAB v5 file with ``GT`` ``[t x y heading]`` (ground truth; its heading
  convention differs from the odometry's), ``TL`` ``[beacon_id x y]`` (surveyed beacon
  positions) and ``DRp`` ``[t x y heading]`` (the dataset's dead-reckoned path, started at the
  true start pose, heading in the odometry's convention).

Positions are metres in the dataset's planar world frame; beacons and tag are at the same
height (the format has no z). Rows of the text files are whitespace separated.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slam_uav.errors import UserError
from slam_uav.limits import MAX_COORDINATE_M, check_coordinates

__all__ = ["PlazaData", "plaza_paths", "read_plaza"]


@dataclass(frozen=True)
class PlazaData:
    """One dataset, arrays as read (float64), times in seconds.

    ``ranges`` rows are sorted by time; ``odometry`` rows are in file order (times must not
    decrease). ``ground_truth`` and ``dead_reckoning`` are for evaluation only.
    """

    prefix: str
    odometry_t: np.ndarray  # (N,) s
    odometry_delta_m: np.ndarray  # (N,) m along the heading
    odometry_delta_heading_rad: np.ndarray  # (N,) rad, counter-clockwise
    range_t: np.ndarray  # (M,) s
    range_sender_id: np.ndarray  # (M,) int
    range_beacon_id: np.ndarray  # (M,) int
    range_m: np.ndarray  # (M,) m
    beacons: dict[int, np.ndarray]  # beacon id -> (2,) world xy, m
    ground_truth: np.ndarray  # (G, 4) t, x, y, heading (GT's own heading convention)
    dead_reckoning: np.ndarray  # (D, 4) t, x, y, heading (odometry's heading convention)

    @property
    def num_ranges(self) -> int:
        return int(self.range_t.size)


def plaza_paths(prefix: str | os.PathLike[str]) -> tuple[Path, Path, Path]:
    """The three files of dataset ``prefix``: ``(PREFIX_DR.txt, PREFIX_TD.txt, PREFIX_.mat)``."""
    p = str(prefix)
    return Path(p + "_DR.txt"), Path(p + "_TD.txt"), Path(p + "_.mat")


def read_plaza(prefix: str | os.PathLike[str]) -> PlazaData:
    """Read dataset ``prefix`` (see the module docstring).

    Raises :class:`UserError` with one line naming the file (and the row or key) when a file
    is missing, unreadable or malformed.
    """
    dr_path, td_path, mat_path = plaza_paths(prefix)
    dr = _read_table(dr_path, 3)
    td = _read_table(td_path, 4)
    if np.any(np.diff(dr[:, 0]) < 0):
        row = int(np.argmax(np.diff(dr[:, 0]) < 0)) + 2
        raise UserError(f"{dr_path}: row {row}: odometry times must not decrease")
    if np.any(td[:, 3] < 0):
        row = int(np.argmax(td[:, 3] < 0)) + 1
        raise UserError(f"{td_path}: row {row}: negative range")
    _check_lengths(dr[:, 1], dr_path, "odometry step")
    _check_lengths(td[:, 3], td_path, "range")
    _check_ids(td[:, 1:3], td_path, "sender and beacon ids")
    td = td[np.argsort(td[:, 0], kind="stable")]
    gt, tl, drp = _read_mat(mat_path)
    _check_ids(tl[:, :1], mat_path, "TL's beacon ids")
    for name, xy in (("GT", gt[:, 1:3]), ("TL", tl[:, 1:3]), ("DRp", drp[:, 1:3])):
        check_coordinates(xy.ravel(), f"{mat_path}: {name}")
    beacons = {int(row[0]): row[1:3].astype(float).copy() for row in tl}
    unknown = sorted({int(j) for j in np.unique(td[:, 2])} - set(beacons))
    if unknown:
        raise UserError(f"{td_path}: ranges to beacons {unknown} that TL in {mat_path} lacks")
    return PlazaData(
        prefix=str(prefix),
        odometry_t=dr[:, 0].copy(),
        odometry_delta_m=dr[:, 1].copy(),
        odometry_delta_heading_rad=dr[:, 2].copy(),
        range_t=td[:, 0].copy(),
        range_sender_id=td[:, 1].astype(int),
        range_beacon_id=td[:, 2].astype(int),
        range_m=td[:, 3].copy(),
        beacons=beacons,
        ground_truth=gt,
        dead_reckoning=drp,
    )


def _check_lengths(values: np.ndarray, path: Path, what: str) -> None:
    """:class:`UserError` for a length (m) beyond :data:`slam_uav.limits.MAX_COORDINATE_M`:
    the back end's solves fail on such numbers (a 1e300 m range, a -1e6 m step)."""
    bad = np.abs(values) > MAX_COORDINATE_M
    if bad.any():
        row = int(np.argmax(bad)) + 1
        raise UserError(
            f"{path}: row {row}: {what} {values[row - 1]:g} m is beyond "
            f"{MAX_COORDINATE_M:g} m (limit, see slam_uav/limits.py)"
        )


def _check_ids(ids: np.ndarray, path: Path, what: str) -> None:
    """:class:`UserError` unless every id is a whole number an ``int32`` holds (an id of
    1e300 became a different integer in each of the two files that name it)."""
    bad = (ids != np.round(ids)) | (np.abs(ids) >= 2**31)
    if bad.any():
        row = int(np.argwhere(bad)[0][0])
        raise UserError(f"{path}: {what} must be integers, got {ids[bad][0]:g} (row {row + 1})")


def _read_table(path: Path, ncols: int) -> np.ndarray:
    """A whitespace-separated numeric table with ``ncols`` columns, ``(N, ncols)``."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot read: {exc}") from None
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        fields = line.split()
        if not fields or fields[0].startswith(("#", "%")):
            continue
        if len(fields) != ncols:
            raise UserError(f"{path}:{lineno}: expected {ncols} numbers, got {len(fields)}")
        try:
            values = [float(f) for f in fields]
        except ValueError:
            raise UserError(f"{path}:{lineno}: not a number in '{line.strip()}'") from None
        if not all(np.isfinite(values)):
            raise UserError(f"{path}:{lineno}: non-finite value")
        rows.append(values)
    if not rows:
        raise UserError(f"{path}: no data rows")
    return np.array(rows, dtype=float)


def _read_mat(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``GT (G, 4)``, ``TL (B, 3)``, ``DRp (D, 4)`` from the MATLAB file."""
    from scipy.io import loadmat  # scipy.io is slow to import; only readers need it

    if not path.is_file():
        raise UserError(f"{path}: file not found")
    try:
        mat = loadmat(str(path))
    except Exception as exc:  # scipy raises several types for a corrupt file
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(f"{path}: not a readable MATLAB file: {first}") from None
    return (
        _mat_array(mat, "GT", 4, path),
        _mat_array(mat, "TL", 3, path),
        _mat_array(mat, "DRp", 4, path),
    )


def _mat_array(mat: dict, key: str, ncols: int, path: Path) -> np.ndarray:
    if key not in mat:
        raise UserError(f"{path}: variable {key} is missing")
    if np.iscomplexobj(mat[key]):  # a cast would drop the imaginary part with a warning
        raise UserError(f"{path}: variable {key} holds complex numbers")
    try:
        arr = np.asarray(mat[key], dtype=float)
    except (TypeError, ValueError):
        raise UserError(f"{path}: variable {key} is not numeric") from None
    if arr.ndim != 2 or arr.shape[1] != ncols or arr.shape[0] == 0:
        raise UserError(f"{path}: variable {key} must be N x {ncols}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise UserError(f"{path}: variable {key} holds non-finite values")
    return arr
