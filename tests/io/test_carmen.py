"""CARMEN logs: the committed Orebro slice reads as the original's lines say, synthetic lines of
each kind (FLASER, ROBOTLASER1, ODOM, PARAM, skipped kinds) read as written, gzip or plain, and
malformed lines are one UserError line with the file and line number."""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np
import pytest
from user_errors import result_or_user_error

from slam_uav.errors import UserError
from slam_uav.io.carmen import read_carmen
from slam_uav.limits import MAX_SCAN_BEAMS

OREBRO = Path(__file__).parents[1] / "data" / "laser_logs" / "orebro_first_30_lines.log.gz"


def test_the_orebro_slice():
    """Values from the first 30 lines of orebro-corrected.log.gz (10 FLASER of 181 beams, 11
    ODOM, 9 NEFF). Its FLASER stamps are all 0 and its ODOM stamps are uninitialised memory
    (1.58e-153, 6.979 ...): read as they are."""
    log = read_carmen(OREBRO)
    assert len(log.scans) == 10 and log.scan_times.tolist() == [0.0] * 10
    assert log.source == (
        "orebro_first_30_lines.log.gz (CARMEN log, 10 FLASER scans, odometry from ODOM lines)"
    )
    s = log.scans[0]  # file order kept among equal stamps
    assert s.ranges_m.size == 181 and s.range_max_m == 80.0
    assert s.angle_min_rad == -math.pi / 2 and s.angle_increment_rad == pytest.approx(math.pi / 180)
    np.testing.assert_array_equal(s.ranges_m[:4], [3.46, 3.382, 3.319, 3.368])
    np.testing.assert_array_equal(log.scans[2].ranges_m[[0, 90, 180]], [3.873, 4.443, 3.887])
    assert all(np.isfinite(x.ranges_m).all() for x in log.scans)
    # 11 ODOM lines, two stamped 0: the first kept; sorted by stamp
    assert log.odom_t.size == 10 and np.all(np.diff(log.odom_t) > 0)
    assert log.odom_t[0] == 0.0 and log.odom_t[-1] == 6.979
    np.testing.assert_array_equal(log.odom_xy_yaw[0], [0.0, 0.0, 0.0])  # "ODOM 0 0 0 ..."
    np.testing.assert_array_equal(log.odom_xy_yaw[-1], [0.255856, 0.0163473, 0.618883])
    np.testing.assert_array_equal(log.laser_mount_xy_yaw, [0.0, 0.0, 0.0])


def _flaser(t: float, ranges, odom=(0.0, 0.0, 0.0)) -> str:
    r = " ".join(f"{x:g}" for x in ranges)
    o = " ".join(f"{x:g}" for x in odom)
    return f"FLASER {len(ranges)} {r} 9 9 9 {o} {t:.6f} host {t + 0.01:.6f}"


def _robotlaser(t: float, ranges, laser=(1.1, 2.0, 0.6), robot=(1.0, 2.0, 0.5), rem=()) -> str:
    r = " ".join(f"{x:g}" for x in ranges)
    rm = " ".join(f"{x:g}" for x in rem)
    lp = " ".join(f"{x:g}" for x in (*laser, *robot))
    return (
        f"ROBOTLASER1 0 -1.5 3.0 0.5 30 0.01 0 {len(ranges)} {r} {len(rem)} {rm} {lp} "
        f"0.3 0.1 0.5 0.3 0 {t:.6f} host {t:.6f}"
    ).replace("  ", " ")


def _write(tmp_path: Path, lines, gz: bool, name="log.txt") -> Path:
    path = tmp_path / name
    data = ("\n".join(lines) + "\n").encode()
    path.write_bytes(gzip.compress(data) if gz else data)
    return path


@pytest.mark.parametrize("gz", [False, True])
def test_flaser_odom_param_and_skipped_lines(tmp_path, gz):
    lines = [
        "# a comment",
        "",
        "PARAM robot_front_laser_max 5.0 0 host 0",
        "PARAM robot_frontlaser_offset 0.25 0 host 0",
        "PARAM robot_frontlaser_side_offset -0.05 0 host 0",
        "PARAM some_unknown_param on 0 host 0",
        _flaser(2.0, [1.0, 2.0, 7.0, 0.0, 3.0], odom=(5.0, 6.0, 0.7)),
        "NEFF 60",
        "RAWLASER1 whatever 1 2 3",
        "TRUEPOS 1 2 3 4 5 6 7 host 8",
        "ODOM 1.5 2.5 0.25 0.1 0.0 0.0 1.5 host 1.5",
        "ODOM 1.0 2.0 0.5 0.1 0.0 0.0 1.0 host 1.0",
        "PARAM laser_front_laser_fov 90 0 host 0",  # applies to the lines after it
        _flaser(1.0, [1.0, 1.0, 1.0]),
    ]  # fmt: skip
    path = _write(tmp_path, lines, gz, name="log.gz" if not gz else "log.txt")  # not the suffix
    log = read_carmen(path)
    assert log.scan_times.tolist() == [1.0, 2.0]
    late, early = log.scans  # sorted by stamp: the 90-degree scan first
    assert late.angle_min_rad == pytest.approx(-math.pi / 4)
    assert late.angle_increment_rad == pytest.approx(math.pi / 4)
    assert early.angle_min_rad == pytest.approx(-math.pi / 2)
    assert early.angle_increment_rad == pytest.approx(math.pi / 4)  # 180 deg / (5 - 1)
    assert early.range_max_m == 5.0
    np.testing.assert_array_equal(early.ranges_m, [1.0, 2.0, np.inf, np.inf, 3.0])  # >= max, <= 0
    np.testing.assert_array_equal(log.odom_t, [1.0, 1.5])  # ODOM lines, sorted
    np.testing.assert_array_equal(log.odom_xy_yaw, [[1.0, 2.0, 0.5], [1.5, 2.5, 0.25]])
    np.testing.assert_allclose(log.laser_mount_xy_yaw, [0.25, -0.05, 0.0])
    assert "odometry from ODOM lines" in log.source


def test_flaser_odometry_without_odom_lines_and_a_resolution_param(tmp_path):
    lines = [
        "PARAM laser_front_laser_resolution 0.5 0 host 0",
        _flaser(1.0, [1.0] * 361, odom=(0.1, 0.2, 0.3)),
        _flaser(1.1, [1.0] * 361, odom=(0.2, 0.2, 0.3)),
    ]
    log = read_carmen(_write(tmp_path, lines, gz=True))
    s = log.scans[0]
    assert s.angle_increment_rad == pytest.approx(math.radians(0.5))
    assert s.angle_min_rad == pytest.approx(-math.pi / 2)  # 360 x 0.5 deg = 180 deg
    np.testing.assert_array_equal(log.odom_t, [1.0, 1.1])
    np.testing.assert_array_equal(log.odom_xy_yaw, [[0.1, 0.2, 0.3], [0.2, 0.2, 0.3]])
    assert "odometry from the FLASER lines' odometry poses" in log.source


def test_robotlaser1_geometry_mount_and_odometry(tmp_path):
    lines = [
        _robotlaser(3.0, [1.0, 31.0, 2.0, -1.0], rem=(0.5, 0.6)),
        _robotlaser(3.1, [4.0, 5.0, 6.0, 7.0]),
        _flaser(3.05, [1.0, 2.0]),  # the log has ROBOTLASER1 lines: FLASER is not read
    ]
    log = read_carmen(_write(tmp_path, lines, gz=False))
    assert len(log.scans) == 2 and "2 ROBOTLASER1 scans" in log.source
    assert "1 FLASER lines not read" in log.source
    s = log.scans[0]
    assert (s.angle_min_rad, s.angle_increment_rad, s.range_max_m) == (-1.5, 0.5, 30.0)
    np.testing.assert_array_equal(s.ranges_m, [1.0, np.inf, 2.0, np.inf])
    # the laser 0.1 m ahead along x in the world, the robot heading 0.5 rad
    c, sn = math.cos(0.5), math.sin(0.5)
    np.testing.assert_allclose(log.laser_mount_xy_yaw, [0.1 * c, -0.1 * sn, 0.1], atol=1e-12)
    np.testing.assert_array_equal(log.odom_xy_yaw, [[1.0, 2.0, 0.5]] * 2)
    assert "ROBOTLASER1 lines' odometry poses" in log.source


def _error(tmp_path, lines, gz=False) -> str:
    got = result_or_user_error(read_carmen, _write(tmp_path, lines, gz))
    assert isinstance(got, UserError), got
    return str(got)


@pytest.mark.parametrize(
    ("line", "needle"),
    [
        (_flaser(1.0, [1.0, 2.0]).rsplit(" ", 1)[0], "12 fields, expected 13"),
        (_flaser(1.0, [1.0, 2.0]).replace("FLASER 2 1", "FLASER 2 nan"), "non-finite"),
        (_flaser(1.0, [1.0, 2.0]).replace("FLASER 2 1", "FLASER 2 1e999"), "non-finite"),
        (_flaser(1.0, [1.0, 2.0]).replace("FLASER 2 1", "FLASER 2 one"), "could not convert"),
        (_flaser(1.0, [1.0, 2.0]).replace("FLASER 2", "FLASER 2.0"), "not a non-negative"),
        (_flaser(1.0, [1.0, 2.0]).replace("FLASER 2", "FLASER -2"), "not a non-negative"),
        ("FLASER 99999999999999999999 1 2", f"more than {MAX_SCAN_BEAMS:,}"),
        ("FLASER " + "9" * 5000, "not a non-negative|Exceeds|limit"),
        ("FLASER", "not a non-negative"),
        (_flaser(1e12, [1.0, 2.0]), "stamp"),
        (_flaser(1.0, [1.0, 2.0], odom=(2e4, 0.0, 0.0)), "farther than"),
        (_robotlaser(1.0, [1.0, 2e5]).replace(" 0.5 30 ", " 0.5 1e6 "), "range bounds"),
        ("ODOM 1 2 3 0 0 0 1.0 host", "9 fields, expected 10"),
        ("ODOM 1 2 inf 0 0 0 1.0 host 1.0", "non-finite"),
        ("ROBOTLASER1 0 -1.5 3.0 0.5 30 0.01 0 2 1 2 0 1 2", "fields, expected 26"),
        ("ROBOTLASER1 0 -1.5", "not a non-negative"),
        (_robotlaser(1.0, [1.0, 2.0]).replace(" 0.5 30 ", " 0 30 "), "increment"),
        (_robotlaser(1.0, [1.0, 2.0]).replace(" 0.5 30 ", " 0.5 inf "), "non-finite"),
        ("PARAM laser_front_laser_fov 720 0 host 0", "outside its bounds"),
        ("PARAM robot_front_laser_max -5 0 host 0", "outside its bounds"),
        ("PARAM robot_front_laser_max nan 0 host 0", "non-finite"),
        ("PARAM", "expected 'PARAM name value"),
    ],
)
def test_malformed_lines_are_one_line_with_the_line_number(tmp_path, line, needle):
    import re

    text = _error(tmp_path, ["# header", "NEFF 3", line])
    assert ":3: " in text and re.search(needle, text), text


def test_a_log_without_scans_and_unreadable_files(tmp_path):
    assert "holds no FLASER or ROBOTLASER1" in _error(tmp_path, ["ODOM 1 2 3 0 0 0 1.0 h 1.0"])
    assert "holds no FLASER" in _error(tmp_path, [])
    data = gzip.compress(("\n".join([_flaser(k, [1.0] * 180) for k in range(50)])).encode())
    for name, content in {"cut.gz": data[: len(data) // 2], "bad.gz": data[:10] + b"x" * 90,
                          "bytes.log": bytes(range(256))}.items():  # fmt: skip
        (tmp_path / name).write_bytes(content)
        got = result_or_user_error(read_carmen, tmp_path / name)
        assert isinstance(got, UserError), name
    assert "cannot read" in str(result_or_user_error(read_carmen, tmp_path / "none.log"))
    assert "cannot read" in str(result_or_user_error(read_carmen, tmp_path))  # a folder


def test_an_endless_line_is_refused_without_reading_it_whole(tmp_path, monkeypatch):
    monkeypatch.setattr("slam_uav.io.text_file.MAX_LOG_LINE_CHARS", 1000)
    path = tmp_path / "endless.gz"
    path.write_bytes(gzip.compress(b"FLASER " + b"1 " * 100_000))
    assert "longer than 1,000 characters" in str(result_or_user_error(read_carmen, path))


def test_the_log_limits_are_checked(tmp_path, monkeypatch):
    lines = [_flaser(k, [1.0] * 180) for k in range(5)] + ["ODOM 1 2 3 0 0 0 1.0 h 1.0"] * 3
    monkeypatch.setattr("slam_uav.io.carmen.MAX_LOG_BEAMS", 180 * 4)
    assert ":5: FLASER: " in _error(tmp_path, lines) and "more than 720 beams" in _error(
        tmp_path, lines
    )
    monkeypatch.setattr("slam_uav.io.carmen.MAX_LOG_BEAMS", 10**6)
    monkeypatch.setattr("slam_uav.io.carmen.MAX_LOG_RECORDS", 7)
    assert ":8: ODOM: " in _error(tmp_path, lines) and "more than 7 scans and poses" in _error(
        tmp_path, lines
    )
