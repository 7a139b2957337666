"""RerunRecorder writes a file the rerun CLI verifies; NullRecorder accepts every call."""

from __future__ import annotations

import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from slam_uav.viz.recorder import NullRecorder, RerunRecorder, solid_kind


@dataclass(frozen=True)
class Box:
    name: str
    center: tuple[float, float, float]
    half_extents: tuple[float, float, float]
    yaw_rad: float = 0.0


@dataclass(frozen=True)
class Cylinder:
    name: str
    center: tuple[float, float, float]
    radius: float
    height: float


@dataclass(frozen=True)
class Anchor:
    anchor_id: int
    position_m: tuple[float, float, float]


SOLIDS = [
    Box("wall_north", (0.0, 5.0, 1.25), (5.0, 0.05, 1.25)),
    Box("wall_east", (5.0, 0.0, 1.25), (0.05, 5.0, 1.25)),
    Box("cube_0", (2.0, 2.0, 0.25), (0.25, 0.25, 0.25), yaw_rad=0.4),
    Box("barrier_0", (1.0, -2.0, 0.5), (1.0, 0.05, 0.5), yaw_rad=1.0),
    Cylinder("person_0", (-2.0, -2.0, 0.9), 0.25, 1.8),
]
ANCHORS = np.array([[0.0, 0.0, 2.0], [4.0, 4.0, 2.0], [-4.0, 4.0, 1.0], [4.0, -4.0, 1.5]])


def rerun_cli() -> list[str]:
    exe = shutil.which("rerun")
    return [exe] if exe else [sys.executable, "-m", "rerun"]


def verify(path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*rerun_cli(), "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def log_everything(rec: NullRecorder, frames: int = 12) -> None:
    """A few frames of every kind of entry the recorder knows."""
    rng = np.random.default_rng(0)
    rec.log_world(SOLIDS, ANCHORS)
    rec.set_lidar_mount([0.0, 0.0, 0.05])
    grid = np.full((60, 80), -1, dtype=np.int8)
    grid[10:50, 10:70] = 0
    grid[10, 10:70] = 100
    for i in range(frames):
        t = 0.05 * i
        pos = np.array([0.1 * i, 0.0, 1.0])
        quat = np.array([0.0, 0.0, np.sin(0.05 * i), np.cos(0.05 * i)])
        rec.log_truth_pose(t, i, pos, quat)
        rec.log_est_pose(t, i, pos + 0.02, quat)
        rec.log_scan(t, i, rng.uniform(-5.0, 5.0, (1081, 3)))
        rec.log_uwb(t, i, pos, ANCHORS, np.array([True, False, True, True]))
        rec.log_scalars(t, i, {"altitude_m": 1.0, "speed_mps": 0.5, "rotor_speed_0": 900.0})
        if i % 4 == 0:
            rec.log_truth_path(t, rng.uniform(-1.0, 1.0, (i + 2, 3)))
            rec.log_est_path(t, rng.uniform(-1.0, 1.0, (i + 2, 3)), frame=i)
            rec.log_occupancy(t, i, grid, (-4.0, -3.0), 0.1)
            rec.log_nav(t, i, rng.uniform(-3, 3, (5, 2)), rng.uniform(-3, 3, (9, 2)), [1.0, 2.0])
    rec.log_nav(0.05 * frames, frames)  # all None: clears the overlays


def leftovers(directory: Path) -> list[Path]:
    return sorted(p for p in directory.iterdir() if p.name.endswith(".tmp"))


def test_recording_verifies_and_leaves_no_temp_file(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    with RerunRecorder(path, recording_id="test-run") as rec:
        log_everything(rec)
        assert not path.exists(), "the final file must appear only on close"
    assert path.stat().st_size > 0
    assert leftovers(tmp_path) == []
    result = verify(path)
    assert result.returncode == 0, result.stdout + result.stderr


def test_exception_in_with_block_leaves_nothing(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    with pytest.raises(RuntimeError, match="boom"), RerunRecorder(path) as rec:
        log_everything(rec, frames=3)
        raise RuntimeError("boom")
    assert not path.exists()
    assert leftovers(tmp_path) == []


def test_unclosed_recorder_has_no_file_at_final_path(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    rec = RerunRecorder(path)
    log_everything(rec, frames=2)
    assert not path.exists()
    rec.abort()
    assert not path.exists()


def test_close_is_idempotent_and_later_logging_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    rec = RerunRecorder(path)
    rec.close()
    rec.close()
    assert path.exists()
    with pytest.raises(RuntimeError, match="closed"):
        rec.log_scalars(0.0, 0, {"x": 1.0})


def test_two_recorders_coexist(tmp_path: Path) -> None:
    a = RerunRecorder(tmp_path / "a.rrd", recording_id="a")
    b = RerunRecorder(tmp_path / "b.rrd", recording_id="b")
    a.log_scalars(0.0, 0, {"only_in_a": 1.0})
    b.log_scalars(0.0, 0, {"only_in_b": 2.0})
    a.close()
    b.close()
    for name, present, absent in (("a", "only_in_a", "only_in_b"), ("b", "only_in_b", "only_in_a")):
        printed = subprocess.run(
            [*rerun_cli(), "rrd", "print", str(tmp_path / f"{name}.rrd")],
            capture_output=True,
            text=True,
            timeout=120,
            check=True,
        ).stdout
        assert present in printed
        assert absent not in printed


def test_anchor_objects_are_accepted(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    with RerunRecorder(path) as rec:
        rec.log_world(SOLIDS, [Anchor(7, (0.0, 0.0, 2.0)), Anchor(9, (1.0, 1.0, 2.0))])
    assert verify(path).returncode == 0


def test_unwritable_directory_is_a_user_error(tmp_path: Path) -> None:
    from slam_uav.errors import UserError

    with pytest.raises(UserError):
        RerunRecorder(tmp_path / "missing" / "run.rrd")


def test_null_recorder_accepts_every_call() -> None:
    rec = NullRecorder()
    assert rec.enabled is False
    with rec:
        log_everything(rec)
    rec.close()
    rec.abort()


@pytest.mark.parametrize(
    ("name", "kind"),
    [
        ("wall_3", "wall"),
        ("Person1", "person"),
        ("cube-2", "cube"),
        ("barrier", "barrier"),
        ("table", "obstacle"),
    ],
)
def test_solid_kind_from_name_prefix(name: str, kind: str) -> None:
    assert solid_kind(name) == kind
