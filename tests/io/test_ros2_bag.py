"""ROS 2 bags (MCAP): messages written by the writer come back from rosbags as they went in."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability

from slam_uav.errors import UserError
from slam_uav.io.ros2_bag import (
    TOPIC_TYPES,
    BagSensors,
    EstimateSample,
    GridSample,
    Ros2BagWriter,
    check_bag_path,
    to_ns,
)
from slam_uav.io.ros2_bag_reader import (
    Ros2BagReader,
    scan_from_msg,
)
from slam_uav.types import Altitude, ImuSample, LidarScan, UwbEpoch, UwbRange

ANCHORS = {0: np.array([1.0, 2.0, 2.5]), 7: np.array([4.0, -1.0, 0.5])}


def sensors() -> BagSensors:
    return BagSensors(
        laser_offset_m=np.array([0.0, 0.0, -0.1]),
        sonar_offset_m=np.array([0.06, 0.0, -0.05]),
        tag_offset_m=np.array([-0.07, 0.05, 0.04]),
        anchors=ANCHORS,
        scan_period_s=0.025,
        sonar_range_m=(0.03, 4.0),
        uwb_max_range_m=40.0,
        gyro_noise_std_rps=0.003,
        accel_noise_std_mps2=0.05,
    )


def scan_at(t: float) -> LidarScan:
    ranges = np.linspace(0.5, 12.0, 1081)
    ranges[::10] = np.inf
    return LidarScan(t, ranges, -0.75 * math.pi, 1.5 * math.pi / 1080, 0.1, 30.0)


def grid_values() -> np.ndarray:
    values = np.full((30, 50), -1, dtype=np.int8)  # 30 rows (y) x 50 cols (x)
    values[:, :10] = 0
    values[3, 40] = 100  # one occupied cell near the bottom right: row 3, col 40
    return values


def write_sample(path: Path) -> Ros2BagWriter:
    """One second at 240 Hz with every kind of message."""
    with Ros2BagWriter(path, sensors()) as w:
        for k in range(240):
            t = k / 240
            w.write_clock(t)
            w.write_imu(ImuSample(t, np.array([0.1, -0.2, 9.81]), np.array([0.0, 0.01, 0.2])), t)
            if k % 12 == 0:
                w.write_altitude(Altitude(t, 1.0 if k else math.inf), t)
            if k % 6 == 0 and k >= 6:
                w.write_scan(scan_at(t - 0.025), t)
                est = EstimateSample(t - 0.025, np.array([t, 0.0, 0.1]), 1.0, np.array([1, 2, 0.5]))
                w.write_estimate(est, t)
            if k % 24 == 0:
                rs = (
                    UwbRange(t, 0, 3.5, ANCHORS[0], True),
                    UwbRange(t, 7, 4.25, ANCHORS[7], False),
                )
                w.write_uwb(UwbEpoch(t, rs), t)
            w.write_truth(t, np.array([t, 0.0, 1.0]), np.array([0.0, 0.0, 0.0, 1.0]))
        w.write_map(GridSample(1.0, grid_values(), (-1.5, 2.0), 0.05), 1.0)
    return w


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("bag") / "sample.mcap"
    write_sample(path)
    return path


def test_one_mcap_file_and_no_temporary_left(bag: Path):
    assert [p.name for p in bag.parent.iterdir()] == ["sample.mcap"]
    assert bag.read_bytes()[:8] == b"\x89MCAP0\r\n"


def test_topics_types_and_counts(bag: Path):
    with Ros2BagReader(bag) as r:
        topics = r.topics()
        assert r.duration_s == pytest.approx(1.0, abs=2e-9)  # 0 (static) to the map at 1 s
    assert {k: v[0] for k, v in topics.items()} == TOPIC_TYPES
    counts = {k: v[1] for k, v in topics.items()}
    assert counts["/clock"] == counts["/imu"] == 240
    assert counts["/scan"] == counts["/odom"] == counts["/tf_odom"] == 39
    assert counts["/uwb"] == 2 * 10  # one Range per range
    assert counts["/tf"] == 39 + 240  # estimate + truth
    assert counts["/tf_static"] == counts["/uwb/anchors"] == counts["/map"] == 1


def test_latched_topics_are_transient_local(bag: Path):
    with AnyReader([bag]) as r:
        qos = {c.topic: c.ext.offered_qos_profiles for c in r.connections}
    for topic in ("/tf_static", "/map", "/uwb/anchors"):
        assert qos[topic][0].durability == QosDurability.TRANSIENT_LOCAL
    assert qos["/scan"][0].durability == QosDurability.VOLATILE


def test_scan_round_trip_keeps_geometry_and_inf(bag: Path):
    with AnyReader([bag]) as r:
        conn = [c for c in r.connections if c.topic == "/scan"]
        ns, msg = next((ns, r.deserialize(raw, c.msgtype)) for c, ns, raw in r.messages(conn))
    sent = scan_at(6 / 240 - 0.025)
    assert ns == to_ns(6 / 240)  # recorded when delivered ...
    assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == to_ns(sent.t)  # ... taken
    assert msg.header.frame_id == "laser"
    assert msg.angle_min == pytest.approx(sent.angle_min_rad, abs=1e-6)
    assert msg.angle_max == pytest.approx(0.75 * math.pi, abs=1e-6)
    assert msg.angle_increment == pytest.approx(sent.angle_increment_rad, rel=1e-6)
    assert (msg.range_min, msg.range_max, msg.time_increment) == (
        pytest.approx(0.1),
        30.0,
        0.0,
    )
    assert msg.scan_time == pytest.approx(0.025)
    np.testing.assert_array_equal(msg.ranges, sent.ranges_m.astype(np.float32))
    assert np.isposinf(msg.ranges[::10]).all()


def test_imu_has_no_orientation_and_noise_variances(bag: Path):
    with AnyReader([bag]) as r:
        conn = [c for c in r.connections if c.topic == "/imu"]
        msg = next(r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(conn))
    assert msg.orientation_covariance[0] == -1.0
    assert msg.linear_acceleration.z == 9.81
    assert msg.angular_velocity.z == 0.2
    assert msg.angular_velocity_covariance[0] == pytest.approx(0.003**2)
    assert msg.linear_acceleration_covariance[8] == pytest.approx(0.05**2)


def test_uwb_ranges_are_in_their_anchor_frames(bag: Path):
    with AnyReader([bag]) as r:
        conn = [c for c in r.connections if c.topic == "/uwb"]
        msgs = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(conn)][:2]
    assert [m.header.frame_id for m in msgs] == ["uwb_anchor_0", "uwb_anchor_7"]
    assert [m.range for m in msgs] == [3.5, 4.25]
    assert msgs[0].header.stamp == msgs[1].header.stamp  # one epoch
    assert msgs[0].field_of_view == pytest.approx(2 * math.pi)


def test_static_frames_and_anchors(bag: Path):
    with Ros2BagReader(bag) as r:
        frames = r.static_frames()
        anchors = r.anchors()
    assert frames["laser"].parent == "base_link"
    np.testing.assert_allclose(frames["laser"].translation_m, [0.0, 0.0, -0.1])
    # the sonar frame's x axis (its beam) points along body -z
    x, y, z, w = frames["sonar"].quaternion_xyzw
    beam = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])
    np.testing.assert_allclose(beam, [0.0, 0.0, -1.0], atol=1e-12)
    assert frames["uwb_anchor_7"].parent == "map"
    np.testing.assert_allclose(frames["uwb_anchor_7"].translation_m, ANCHORS[7])
    assert set(anchors) == {0, 7}
    np.testing.assert_allclose(anchors[0], ANCHORS[0])


def test_tf_tree_of_the_estimate_and_the_truth(bag: Path):
    with Ros2BagReader(bag) as r:
        body = r.frame_track("odom", "base_link")
        correction = r.frame_track("map", "odom")
        truth = r.frame_track("map", "base_link_truth")
    assert len(body.t) == len(correction.t) == 39
    np.testing.assert_allclose(correction.xyz[0], [1.0, 2.0, 0.0])
    np.testing.assert_allclose(correction.quat_xyzw[0], [0, 0, math.sin(0.25), math.cos(0.25)])
    assert body.xyz[0, 2] == 1.0  # the sonar height
    np.testing.assert_allclose(truth.xyz[:, 0], np.arange(240) / 240, atol=1e-9)


def test_map_is_row_major_from_the_origin_without_a_flip(bag: Path):
    with AnyReader([bag]) as r:
        conn = [c for c in r.connections if c.topic == "/map"]
        msg = next(r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(conn))
    info = msg.info
    assert (info.width, info.height) == (50, 30)
    assert info.resolution == pytest.approx(0.05)
    assert (info.origin.position.x, info.origin.position.y) == (-1.5, 2.0)
    assert msg.data[3 * 50 + 40] == 100  # ROS: data[row * width + col], row 0 at the origin
    assert set(np.unique(msg.data)) == {-1, 0, 100}
    with Ros2BagReader(bag) as r:
        (back,) = r.maps()
    np.testing.assert_array_equal(back.values, grid_values())
    assert back.frame_id == "map"


def test_sensor_stream_gives_the_missions_order_and_types(bag: Path):
    with Ros2BagReader(bag) as r:
        groups = list(r.sensor_stream(ANCHORS))
    assert len(groups) == 240  # one group per record time
    t0, first = groups[0]
    assert t0 == 0.0
    assert [type(m).__name__ for m in first] == ["ImuSample", "Altitude", "UwbEpoch"]
    assert first[1].range_m == math.inf
    epoch = first[2]
    assert [u.anchor_id for u in epoch.ranges] == [0, 7]
    np.testing.assert_allclose(epoch.ranges[1].anchor_position_m, ANCHORS[7])
    kinds = [type(m).__name__ for m in groups[24][1]]
    assert kinds == ["ImuSample", "Altitude", "LidarScan", "UwbEpoch"]
    scan = groups[6][1][1]
    assert isinstance(scan, LidarScan)
    assert scan.t == pytest.approx(6 / 240 - 0.025, abs=1e-9)
    np.testing.assert_allclose(scan.ranges_m, scan_at(0).ranges_m, rtol=1e-6)


def test_rep117_invalid_beams_read_as_no_return():
    class Msg:
        ranges = np.array([np.nan, -np.inf, np.inf, 0.05, 31.0, 2.0], dtype=np.float32)
        range_min, range_max = 0.1, 30.0
        angle_min, angle_increment = -1.0, 0.4

        class header:  # noqa: N801 (a message field)
            class stamp:  # noqa: N801
                sec, nanosec = 2, 500_000_000

    scan = scan_from_msg(Msg)
    assert scan.t == 2.5
    np.testing.assert_array_equal(scan.ranges_m, [np.inf] * 5 + [2.0])


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path):
    path = tmp_path / "run.mcap"
    path.write_bytes(b"old")
    with pytest.raises(RuntimeError), Ros2BagWriter(path, sensors()) as w:
        w.write_clock(0.0)
        raise RuntimeError("crash mid-run")
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["run.mcap"]
    with Ros2BagWriter(path, sensors()) as w:  # a finished one replaces it
        w.write_clock(0.0)
    assert path.read_bytes()[:5] == b"\x89MCAP"


def test_bad_paths_and_bags_are_user_errors(tmp_path: Path):
    with pytest.raises(UserError, match=r"\*\.mcap"):
        check_bag_path(tmp_path / "run.bag")
    with pytest.raises(UserError, match="does not exist"):
        Ros2BagReader(tmp_path / "missing.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not a bag at all")
    with pytest.raises(UserError, match="cannot read bag"):
        Ros2BagReader(junk)


def test_require_names_the_missing_topic(tmp_path: Path):
    path = tmp_path / "imu_only.mcap"
    with Ros2BagWriter(path, sensors()) as w:
        w.write_imu(ImuSample(0.0, np.zeros(3), np.zeros(3)), 0.0)
    with Ros2BagReader(path) as r:
        r.require("/imu", TOPIC_TYPES["/imu"])
        with pytest.raises(UserError, match="no /scan messages"):
            r.require("/scan", TOPIC_TYPES["/scan"])
        with pytest.raises(UserError, match="expected sensor_msgs/msg/LaserScan"):
            r.require("/imu", TOPIC_TYPES["/scan"])
