"""TUM trajectory files round-trip and are written atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slam_uav.errors import UserError
from slam_uav.io import atomic
from slam_uav.io.atomic import atomic_path, atomic_write_bytes, atomic_write_text
from slam_uav.io.tum import read_tum, write_tum


def trajectory(n: int = 50) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.01, 0.1, n))
    xyz = rng.uniform(-20.0, 20.0, (n, 3))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return t, xyz, q


def test_round_trip(tmp_path: Path) -> None:
    t, xyz, q = trajectory()
    path = tmp_path / "traj.tum"
    write_tum(path, t, xyz, q)
    t2, xyz2, q2 = read_tum(path)
    np.testing.assert_allclose(t2, t, atol=1e-9)
    np.testing.assert_allclose(xyz2, xyz, atol=1e-9)
    np.testing.assert_allclose(q2, q, atol=1e-9)


def test_lines_are_t_x_y_z_qx_qy_qz_qw(tmp_path: Path) -> None:
    path = tmp_path / "traj.tum"
    write_tum(path, [1.5], [[1.0, 2.0, 3.0]], [[0.0, 0.0, 0.0, 1.0]])
    fields = path.read_text().split()
    assert [float(f) for f in fields] == [1.5, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]


def test_empty_trajectory_round_trips(tmp_path: Path) -> None:
    path = tmp_path / "empty.tum"
    write_tum(path, np.empty(0), np.empty((0, 3)), np.empty((0, 4)))
    t, xyz, q = read_tum(path)
    assert t.shape == (0,) and xyz.shape == (0, 3) and q.shape == (0, 4)


def test_comments_and_blank_lines_are_skipped(tmp_path: Path) -> None:
    path = tmp_path / "traj.tum"
    path.write_text("# t x y z qx qy qz qw\n\n0 1 2 3 0 0 0 1\n")
    t, xyz, _ = read_tum(path)
    assert t.tolist() == [0.0] and xyz.tolist() == [[1.0, 2.0, 3.0]]


@pytest.mark.parametrize("text", ["0 1 2 3 0 0 1\n", "0 1 2 3 0 0 x 1\n"])
def test_malformed_file_is_a_user_error_naming_the_line(tmp_path: Path, text: str) -> None:
    path = tmp_path / "bad.tum"
    path.write_text("# header\n" + text)
    with pytest.raises(UserError, match=r"bad\.tum:2"):
        read_tum(path)


def test_missing_file_is_a_user_error(tmp_path: Path) -> None:
    with pytest.raises(UserError):
        read_tum(tmp_path / "nope.tum")


def test_bad_shapes_and_nan_are_rejected(tmp_path: Path) -> None:
    t, xyz, q = trajectory(5)
    with pytest.raises(ValueError, match="shape|N"):
        write_tum(tmp_path / "a.tum", t, xyz[:4], q)
    xyz[2, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        write_tum(tmp_path / "a.tum", t, xyz, q)
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_the_old_file_and_leaves_no_temp(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "traj.tum"
    write_tum(path, *trajectory(3))
    before = path.read_bytes()

    def failing_replace(src: object, dst: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", failing_replace)
    with pytest.raises(UserError, match="No space"):
        write_tum(path, *trajectory(10))
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["traj.tum"]


def test_atomic_path_removes_temp_when_writer_raises(tmp_path: Path) -> None:
    path = tmp_path / "results.json"
    with pytest.raises(KeyError), atomic_path(path) as tmp:
        tmp.write_text('{"half": ')
        raise KeyError("writer failed")
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_renames_on_success(tmp_path: Path) -> None:
    path = tmp_path / "map.pgm"
    with atomic_path(path) as tmp:
        assert tmp.parent == tmp_path and tmp != path
        tmp.write_bytes(b"P5")
    assert path.read_bytes() == b"P5"
    assert list(tmp_path.iterdir()) == [path]


def test_atomic_write_text_and_bytes_replace_existing(tmp_path: Path) -> None:
    path = tmp_path / "out.txt"
    atomic_write_text(path, "one\n")
    atomic_write_text(path, "two\n")
    assert path.read_text() == "two\n"
    atomic_write_bytes(path, b"\x00\x01")
    assert path.read_bytes() == b"\x00\x01"
    assert list(tmp_path.iterdir()) == [path]


def test_written_file_gets_default_permissions(tmp_path: Path) -> None:
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    path = tmp_path / "atomic.txt"
    atomic_write_text(path, "x")
    assert path.stat().st_mode == plain.stat().st_mode
