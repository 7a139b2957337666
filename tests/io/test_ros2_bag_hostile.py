"""Hostile ROS 2 bags through `slam-uav replay bag`'s driver: random bytes, truncated or mutated
bags and well-formed bags of hostile messages give results or one UserError line, and the
output folder never holds a partial results.json."""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from user_errors import result_or_user_error

from slam_uav.errors import UserError
from slam_uav.io.ros2_bag import BagSensors, Ros2BagWriter
from slam_uav.io.ros2_bag_reader import Ros2BagReader
from slam_uav.mission.bag_replay import run_bag_replay
from slam_uav.types import Altitude, ImuSample, LidarScan, UwbEpoch, UwbRange

ANCHORS = {0: np.array([1.0, 2.0, 2.5]), 7: np.array([4.0, -1.0, 0.5])}
SENSORS = BagSensors(
    laser_offset_m=np.array([0.0, 0.0, -0.1]),
    sonar_offset_m=np.array([0.06, 0.0, -0.05]),
    tag_offset_m=np.array([-0.07, 0.05, 0.04]),
    anchors=ANCHORS,
    scan_period_s=0.025,
    sonar_range_m=(0.03, 4.0),
    uwb_max_range_m=40.0,
)


def _scan(t: float) -> LidarScan:
    angles = -0.75 * math.pi + np.arange(1081) * (1.5 * math.pi / 1080)
    ranges = 4.0 / np.maximum(np.abs(np.cos(angles)), 0.3)  # two walls, a box's corners
    return LidarScan(t, ranges, -0.75 * math.pi, 1.5 * math.pi / 1080, 0.1, 30.0)


def _write_bag(path: Path, extra=None, compress: bool = False) -> Path:
    """Half a second of every sensor (no truth); ``extra(writer)`` adds hostile messages."""
    with Ros2BagWriter(path, SENSORS, compress=compress) as w:
        for k in range(120):
            t = k / 240
            w.write_imu(ImuSample(t, np.array([0.0, 0.0, 9.81]), np.zeros(3)), t)
            if k % 12 == 0:
                w.write_altitude(Altitude(t, 1.0), t)
            if k % 6 == 0 and k >= 6:
                w.write_scan(_scan(t - 0.025), t)
            if k % 24 == 0:
                rs = (UwbRange(t, 0, 3.5, ANCHORS[0], True), UwbRange(t, 7, 4.2, ANCHORS[7], True))
                w.write_uwb(UwbEpoch(t, rs), t)
        if extra is not None:
            extra(w)
    return path


@pytest.fixture(scope="module")
def valid_bag(tmp_path_factory) -> bytes:
    return _write_bag(tmp_path_factory.mktemp("bag") / "valid.mcap").read_bytes()


def _replay(folder: Path, data: bytes):
    folder = Path(tempfile.mkdtemp(dir=folder))  # one per example: tmp_path is shared
    bag, out = folder / "hostile.mcap", folder / "out"
    bag.write_bytes(data)
    got = result_or_user_error(run_bag_replay, bag, out)
    results = out / "results.json"
    if isinstance(got, UserError):
        assert not results.exists(), "a failed replay left a results.json"
    else:
        assert json.loads(results.read_text())["scans_used"] == got["scans_used"]
    return got


def test_the_valid_bag_replays(tmp_path, valid_bag):
    assert _replay(tmp_path, valid_bag)["scans_used"] == 19


@settings(max_examples=25)
@given(data=st.binary(max_size=400))
def test_random_bytes(tmp_path, data):
    _replay(tmp_path, data)


@settings(max_examples=25)
@given(cut=st.floats(0.0, 1.0))
def test_truncated_bag(tmp_path, valid_bag, cut):
    _replay(tmp_path, valid_bag[: int(cut * len(valid_bag))])


@settings(max_examples=30)
@given(flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), min_size=1,
                      max_size=6))  # fmt: skip
def test_mutated_bag(tmp_path, valid_bag, flips):
    data = bytearray(valid_bag)
    for where, b in flips:
        data[int(where * (len(data) - 1))] = b
    _replay(tmp_path, bytes(data))


# -- well-formed bags whose messages say hostile things


def _scan_msg(w: Ros2BagWriter, **fields):
    base = dict(
        header=w._msg.header(0.3, "laser"), angle_min=-2.0, angle_max=2.0,
        angle_increment=0.004, time_increment=0.0, scan_time=0.025, range_min=0.1,
        range_max=30.0, ranges=np.full(1000, 3.0, dtype=np.float32),
        intensities=np.zeros(0, dtype=np.float32),
    )  # fmt: skip
    base.update(fields)
    return w._store.types["sensor_msgs/msg/LaserScan"](**base)


def _put(topic: str, make):
    return lambda w: w._put(topic, 0.31, make(w))


NAN = float("nan")
HOSTILE = {
    "scan-nan-increment": _put("/scan", lambda w: _scan_msg(w, angle_increment=NAN)),
    "scan-zero-increment": _put("/scan", lambda w: _scan_msg(w, angle_increment=0.0)),
    "scan-huge-increment": _put("/scan", lambda w: _scan_msg(w, angle_increment=1e30)),
    "scan-nan-angle": _put("/scan", lambda w: _scan_msg(w, angle_min=NAN)),
    "scan-inf-range-max": _put("/scan", lambda w: _scan_msg(w, range_max=math.inf)),
    "scan-min-above-max": _put("/scan", lambda w: _scan_msg(w, range_min=50.0)),
    "scan-no-beams": _put("/scan", lambda w: _scan_msg(w, ranges=np.zeros(0, np.float32))),
    "scan-huge-ranges": _put(
        "/scan", lambda w: _scan_msg(w, ranges=np.full(1000, 1e30, np.float32), range_max=1e38)
    ),
    "scan-old-stamp": _put("/scan", lambda w: _scan_msg(w, header=w._msg.header(0.0, "l"))),
    "scan-far-stamp": _put("/scan", lambda w: _scan_msg(w, header=w._msg.header(1e9, "l"))),
    "imu-nan": lambda w: w.write_imu(ImuSample(0.3, np.full(3, NAN), np.full(3, NAN)), 0.31),
    "imu-huge": lambda w: w.write_imu(ImuSample(0.3, np.full(3, 1e300), np.full(3, 1e300)), 0.31),
    "altitude-nan": lambda w: w.write_altitude(Altitude(0.3, NAN), 0.31),
    "altitude-negative": lambda w: w.write_altitude(Altitude(0.3, -5.0), 0.31),
    "uwb-nan": lambda w: w.write_uwb(
        UwbEpoch(0.3, (UwbRange(0.3, 0, NAN, ANCHORS[0], True),)), 0.31
    ),
    "uwb-negative": lambda w: w.write_uwb(
        UwbEpoch(0.3, (UwbRange(0.3, 0, -3.0, ANCHORS[0], True),)), 0.31
    ),
    "uwb-unknown-anchor": lambda w: w.write_uwb(
        UwbEpoch(0.3, (UwbRange(0.3, 99, 3.0, ANCHORS[0], True),)), 0.31
    ),
}


def _hostile_sensors(**changes) -> BagSensors:
    fields = {k: getattr(SENSORS, k) for k in SENSORS.__dataclass_fields__}
    fields.update(changes)
    return BagSensors(**fields)


HOSTILE_SETUPS = {
    "anchor-nan": _hostile_sensors(anchors={0: np.full(3, NAN), 7: ANCHORS[7]}),
    "anchor-huge": _hostile_sensors(anchors={0: np.full(3, 1e300), 7: ANCHORS[7]}),
    "laser-mount-nan": _hostile_sensors(laser_offset_m=np.full(3, NAN)),
    "tag-mount-huge": _hostile_sensors(tag_offset_m=np.full(3, 1e300)),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_a_bag_of_hostile_messages(tmp_path, name):
    path = _write_bag(tmp_path / "src.mcap", HOSTILE[name])
    _replay(tmp_path, path.read_bytes())


@pytest.mark.parametrize("name", sorted(HOSTILE_SETUPS))
def test_a_bag_of_hostile_mounts_and_anchors(tmp_path, name, monkeypatch):
    monkeypatch.setattr(f"{__name__}.SENSORS", HOSTILE_SETUPS[name])
    path = _write_bag(tmp_path / "src.mcap")
    _replay(tmp_path, path.read_bytes())


def _anchor_frames_only(frame: str):
    """Anchors given by ``map -> <frame>`` static frames only (no markers), and a range."""

    def extra(w: Ros2BagWriter) -> None:
        m = w._msg
        tf = m.transform(0.0, "map", frame, (1.0, 2.0, 2.5), (0.0, 0.0, 0.0, 1.0))
        w._put("/tf_static", 0.0, m.tf_message([tf]))
        w._put("/uwb", 0.31, m.range_msg(0.3, frame, 1, 6.28, (0.0, 40.0), 3.5))

    return extra


@pytest.mark.parametrize(
    "frame", ["uwb_anchor_\u00b2", "uwb_anchor_1099511627776", "uwb_anchor_-1", "uwb_anchor_"]
)
def test_anchor_frames_that_name_no_integer_id(tmp_path, frame, monkeypatch):
    monkeypatch.setattr(f"{__name__}.SENSORS", _hostile_sensors(anchors={}))
    path = _write_bag(tmp_path / "src.mcap", _anchor_frames_only(frame))
    _replay(tmp_path, path.read_bytes())


def test_a_map_whose_data_does_not_fill_it(tmp_path):
    def extra(w: Ros2BagWriter) -> None:
        t, m = w._store.types, w._msg
        info = t["nav_msgs/msg/MapMetaData"](
            map_load_time=m.time(0.3), resolution=0.05, width=40, height=30,
            origin=m.pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
        )  # fmt: skip
        data = np.zeros(7, dtype=np.int8)
        w._put("/map", 0.3, t["nav_msgs/msg/OccupancyGrid"](header=m.header(0.3, "map"),
                                                           info=info, data=data))  # fmt: skip

    path = _write_bag(tmp_path / "src.mcap", extra)
    with Ros2BagReader(path) as reader:
        assert isinstance(result_or_user_error(reader.maps), UserError)
