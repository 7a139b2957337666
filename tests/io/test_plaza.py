"""The Plaza-format reader on the real Plaza2 files and on small broken copies."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.io import savemat

from slam_uav.errors import UserError
from slam_uav.io.plaza import plaza_paths, read_plaza

ROOT = Path(__file__).resolve().parents[2]
PLAZA2 = ROOT.parent / "shared" / "datasets" / "plaza2" / "Plaza2"


def need_plaza2() -> None:
    if not plaza_paths(PLAZA2)[0].is_file():
        pytest.skip(f"Plaza2 dataset not found at {PLAZA2} (see ../shared/datasets/README.md)")


def test_reads_plaza2_as_documented():
    need_plaza2()
    data = read_plaza(PLAZA2)
    assert data.odometry_t.shape == (4090,)
    assert data.num_ranges == 1816
    assert sorted(data.beacons) == [0, 1, 5, 6]
    assert data.ground_truth.shape == (4091, 4)
    assert data.dead_reckoning.shape == (4091, 4)
    # ~1354 m driven, over ~410 s
    assert data.odometry_delta_m.sum() == pytest.approx(1354.0, abs=1.0)
    assert data.odometry_t[-1] - data.odometry_t[0] == pytest.approx(409.4, abs=1.0)
    assert np.all(np.diff(data.range_t) >= 0)
    np.testing.assert_allclose(data.beacons[5], [1.709463, -5.812203], atol=1e-6)
    # ranges read long against the ground truth (radio calibration), never absurd
    assert data.range_m.min() > 0.0 and data.range_m.max() < 150.0
    # the dead-reckoned path starts at the true start position
    np.testing.assert_allclose(data.dead_reckoning[0, 1:3], data.ground_truth[0, 1:3], atol=1e-3)


def write_dataset(
    folder: Path, dr: str | None = None, td: str | None = None, mat: dict | None = None
) -> Path:
    """A tiny dataset ``folder/Tiny`` with optional replacements for each file."""
    prefix = folder / "Tiny"
    dr_path, td_path, mat_path = plaza_paths(prefix)
    dr_path.write_text(dr if dr is not None else "1.0 0.1 0.0\n1.1 0.1 0.01\n1.2 0.1 0.0\n")
    td_path.write_text(td if td is not None else "1.05 2 0 5.0\n1.15 2 1 6.0\n1.0 2 5 7.0\n")
    gt = np.array([[1.0, 0.0, 0.0, 0.0], [1.2, 0.3, 0.0, 0.0]])
    tl = np.array([[0, 5.0, 0.0], [1, 0.0, 6.0], [5, -7.0, 0.0]])
    variables = {"GT": gt, "TL": tl, "DRp": gt.copy()} if mat is None else mat
    savemat(str(mat_path), variables)
    return prefix


def test_reads_a_tiny_dataset_and_sorts_ranges_by_time(tmp_path):
    data = read_plaza(write_dataset(tmp_path))
    np.testing.assert_allclose(data.range_t, [1.0, 1.05, 1.15])
    np.testing.assert_array_equal(data.range_beacon_id, [5, 0, 1])
    np.testing.assert_allclose(data.range_m, [7.0, 5.0, 6.0])
    np.testing.assert_allclose(data.odometry_delta_heading_rad, [0.0, 0.01, 0.0])
    assert data.range_sender_id.dtype.kind == "i"


@pytest.mark.parametrize("which", [0, 1, 2])
def test_a_missing_file_is_a_user_error_naming_it(tmp_path, which):
    prefix = write_dataset(tmp_path)
    missing = plaza_paths(prefix)[which]
    missing.unlink()
    with pytest.raises(UserError, match=missing.name) as info:
        read_plaza(prefix)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "dr, td, fragment",
    [
        ("1.0 0.1 0.0\n1.1 0.1\n", None, r"Tiny_DR.txt:2: expected 3 numbers"),
        ("1.0 0.1 zero\n", None, r"Tiny_DR.txt:1: not a number"),
        ("1.0 0.1 nan\n", None, r"Tiny_DR.txt:1: non-finite"),
        ("", None, r"Tiny_DR.txt: no data rows"),
        ("1.0 0.1 0.0\n0.5 0.1 0.0\n", None, r"row 2: odometry times must not decrease"),
        (None, "1.0 2 0 5.0 9\n", r"Tiny_TD.txt:1: expected 4 numbers"),
        (None, "1.0 2 0 -5.0\n", r"Tiny_TD.txt: row 1: negative range"),
        (None, "1.0 2 9 5.0\n", r"beacons \[9\]"),
    ],
)
def test_malformed_rows_are_user_errors_naming_file_and_row(tmp_path, dr, td, fragment):
    prefix = write_dataset(tmp_path, dr=dr, td=td)
    with pytest.raises(UserError, match=fragment) as info:
        read_plaza(prefix)
    assert "\n" not in str(info.value)


def test_a_mat_file_without_tl_or_with_a_bad_shape_is_a_user_error(tmp_path):
    gt = np.zeros((2, 4))
    prefix = write_dataset(tmp_path, mat={"GT": gt, "DRp": gt})
    with pytest.raises(UserError, match="variable TL is missing"):
        read_plaza(prefix)
    prefix = write_dataset(tmp_path, mat={"GT": gt, "DRp": gt, "TL": np.zeros((3, 2))})
    with pytest.raises(UserError, match=r"TL must be N x 3"):
        read_plaza(prefix)


def test_a_corrupt_mat_file_is_a_user_error(tmp_path):
    prefix = write_dataset(tmp_path)
    plaza_paths(prefix)[2].write_bytes(b"this is not a MATLAB file at all" * 8)
    with pytest.raises(UserError, match=r"Tiny_\.mat: not a readable MATLAB file"):
        read_plaza(prefix)
