"""Hostile 2D LIDAR logs: any bytes, any token soup, truncated or mutated logs and bags give a
LaserLog / Relations whose arrays keep the promises of slam_uav/io/laser_log.py, or one
UserError line; never another exception."""

from __future__ import annotations

import gzip
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from user_errors import result_or_user_error

from slam_uav.errors import UserError
from slam_uav.io.carmen import read_carmen
from slam_uav.io.laser_bag import read_laser_bag
from slam_uav.io.laser_log import LaserLog, Relations
from slam_uav.io.relations import read_relations

DATA = Path(__file__).parents[1] / "data" / "laser_logs"
OREBRO = gzip.decompress((DATA / "orebro_first_30_lines.log.gz").read_bytes())
INTEL = (DATA / "intel_first_10s.bag").read_bytes()
SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip


def _check_log(log) -> None:
    if isinstance(log, UserError):
        return
    assert isinstance(log, LaserLog)
    assert np.all(np.diff(log.scan_times) >= 0) and np.isfinite(log.scan_times).all()
    assert log.odom_xy_yaw.shape == (log.odom_t.size, 3) and np.isfinite(log.odom_xy_yaw).all()
    assert np.all(np.diff(log.odom_t) > 0)
    assert log.laser_mount_xy_yaw.shape == (3,) and np.isfinite(log.laser_mount_xy_yaw).all()
    for s in log.scans:
        finite = s.ranges_m[np.isfinite(s.ranges_m)]
        assert np.all(finite >= 0) and np.all(finite <= s.range_max_m)
        assert np.isfinite([s.angle_min_rad, s.angle_increment_rad, s.range_max_m]).all()


def _file(folder: Path, data: bytes, name: str) -> Path:
    path = Path(tempfile.mkdtemp(dir=folder)) / name  # one per example: tmp_path is shared
    path.write_bytes(data)
    return path


@SETTINGS
@given(data=st.binary(max_size=400), gz=st.booleans())
def test_carmen_random_bytes(tmp_path, data, gz):
    data = gzip.compress(data) if gz else data
    _check_log(result_or_user_error(read_carmen, _file(tmp_path, data, "x.log")))


WORDS = ["FLASER", "ROBOTLASER1", "ODOM", "PARAM", "NEFF", "#", "robot_front_laser_max",
         "laser_front_laser_fov", "laser_front_laser_resolution", "robot_frontlaser_offset",
         "0", "1", "2", "3", "180", "-1", "0.5", "1e9", "1e400", "nan", "inf", "-0", "host",
         "\n", "\n", "\n", "  "]  # fmt: skip


@SETTINGS
@given(tokens=st.lists(st.one_of(st.sampled_from(WORDS), st.floats().map(str)), max_size=80))
def test_carmen_token_soup(tmp_path, tokens):
    text = " ".join(tokens).encode()
    _check_log(result_or_user_error(read_carmen, _file(tmp_path, text, "soup.log")))


@SETTINGS
@given(cut=st.floats(0.0, 1.0), flips=st.lists(
    st.tuples(st.floats(0.0, 1.0), st.sampled_from(b"-.e9 \n#nai0")), max_size=6))  # fmt: skip
def test_carmen_truncated_or_mutated(tmp_path, cut, flips):
    data = bytearray(OREBRO)
    for where, b in flips:
        data[int(where * (len(data) - 1))] = b
    data = bytes(data[: int(cut * len(data))])
    _check_log(result_or_user_error(read_carmen, _file(tmp_path, data, "orebro.log")))


@SETTINGS
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".bag", ".mcap", ".db3"]))
def test_bag_random_bytes(tmp_path, data, suffix):
    _check_log(result_or_user_error(read_laser_bag, _file(tmp_path, data, "x" + suffix)))


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(cut=st.floats(0.0, 1.0), flips=st.lists(
    st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), max_size=6))  # fmt: skip
def test_bag_truncated_or_mutated(tmp_path, cut, flips):
    data = bytearray(INTEL)
    for where, b in flips:
        data[int(where * (len(data) - 1))] = b
    data = bytes(data[: max(int(cut * len(data)), 1)])
    _check_log(result_or_user_error(read_laser_bag, _file(tmp_path, data, "intel.bag")))


@SETTINGS
@given(tokens=st.lists(st.one_of(st.sampled_from(["#", "\n", "\n", "1", "0", "-2.5", "nan",
                                                  "1e300", "x"]), st.floats().map(str)),
                       max_size=60))  # fmt: skip
def test_relations_token_soup(tmp_path, tokens):
    got = result_or_user_error(read_relations, _file(tmp_path, " ".join(tokens).encode(), "r"))
    if not isinstance(got, UserError):
        assert isinstance(got, Relations) and got.delta_xy_yaw.shape == (len(got), 3)
        assert np.isfinite(got.t1).all() and np.isfinite(got.delta_xy_yaw).all()


@SETTINGS
@given(data=st.binary(max_size=300))
def test_relations_random_bytes(tmp_path, data):
    got = result_or_user_error(read_relations, _file(tmp_path, data, "r"))
    assert isinstance(got, UserError | Relations)


NUMBER = st.one_of(
    st.floats(-100, 100), st.floats(-5, 5), st.floats(), st.sampled_from([0.0, 80.0, 1e4, 1e10])
)


@st.composite
def carmen_line(draw) -> str:
    """A line of the right shape (or one field off) whose numbers are anything."""
    kind = draw(st.sampled_from(["FLASER", "ROBOTLASER1", "ODOM", "PARAM"]))
    n = draw(st.integers(0, 6))
    numbers = draw(st.lists(NUMBER, min_size=40, max_size=40))
    size = {"FLASER": n + 9, "ROBOTLASER1": n + 21, "ODOM": 9, "PARAM": 1}[kind]
    size += draw(st.sampled_from([0, 0, 0, 0, 0, -1, 1]))
    fields = [str(x) for x in numbers[: max(size, 0)]]
    if kind == "FLASER":
        fields = [str(n), *fields]
    elif kind == "ROBOTLASER1":  # 7 header values, n, ranges, 0 remissions, the rest
        fields = [*fields[:7], str(n), *fields[7 : 7 + n], "0", *fields[7 + n :]]
    elif kind == "PARAM":
        fields = [draw(st.sampled_from(WORDS[6:10])), *fields]
    if len(fields) > 2 and kind != "PARAM":
        fields[-2] = "host"
    return " ".join([kind, *fields])


@SETTINGS
@given(lines=st.lists(carmen_line(), min_size=1, max_size=8))
def test_carmen_lines_of_the_right_shape_and_any_numbers(tmp_path, lines):
    text = "\n".join(lines).encode()
    _check_log(result_or_user_error(read_carmen, _file(tmp_path, text, "shaped.log")))
