"""ROS 1 / ROS 2 laser bags: the committed Intel slice reads as the original did, synthetic bags
(custom topics, chained mounts, no odometry) read as written, bad bags are one UserError line."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from laser_bag_writer import ODOM, SCAN, TF, Msgs, write_bag
from user_errors import result_or_user_error

from slam_uav.errors import UserError
from slam_uav.io.laser_bag import read_laser_bag

DATA = Path(__file__).parents[1] / "data" / "laser_logs"
INTEL = DATA / "intel_first_10s.bag"
IDENT = (0.0, 0.0, 0.0, 1.0)


def _yaw_q(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def test_the_intel_slice_reads_as_the_original():
    """Values printed from intel.bag itself (the first 10 s: the robot stands still)."""
    log = read_laser_bag(INTEL)
    assert len(log.scans) == 53 and log.odom_t.size == 101
    assert log.source == "intel_first_10s.bag (ROS 1 bag, /scan, /odom)"
    first, tenth = log.scans[0], log.scans[10]
    assert first.t == pytest.approx(976052857.33753, abs=1e-6)
    assert tenth.t == pytest.approx(976052859.22049, abs=1e-6)
    assert log.scans[-1].t == pytest.approx(976052867.182536, abs=1e-6)
    assert np.all(np.diff(log.scan_times) > 0)
    # 180 beams over 180 deg, pi/179 apart (the CARMEN convention), 80 m
    assert first.ranges_m.size == 180 and first.range_max_m == 80.0
    assert first.angle_min_rad == pytest.approx(-math.pi / 2, abs=1e-7)
    assert first.angle_increment_rad == pytest.approx(math.pi / 179, abs=1e-7)
    assert first.angles_rad[-1] == pytest.approx(math.pi / 2, abs=1e-6)
    np.testing.assert_allclose(first.ranges_m[:4], [1.07, 1.07, 1.08, 1.08], atol=1e-6)
    np.testing.assert_allclose(tenth.ranges_m[[0, 90, 179]], [0.67, 17.12, 1.05], atol=1e-6)
    # the 81.83 m no-return readings (beyond range_max) are inf: 730 beams in the slice
    assert sum(int(np.isinf(s.ranges_m).sum()) for s in log.scans) == 730
    assert log.odom_t[0] == pytest.approx(976052857.337284, abs=1e-6)
    assert log.odom_t[100] == pytest.approx(976052867.243314, abs=1e-6)
    assert np.all(np.diff(log.odom_t) > 0)
    np.testing.assert_allclose(log.odom_xy_yaw[[0, 50, 100]], [[0.0, 0.0, -0.002458]] * 3,
                               atol=1e-6)  # fmt: skip
    np.testing.assert_array_equal(log.laser_mount_xy_yaw, [0.0, 0.0, 0.0])  # base_link->laser


def _records(m: Msgs, scan_topic="/scan", odom_topic="/odom", tf_links=None, laser="laser"):
    ranges = np.linspace(1.0, 5.0, 180)
    ranges[7] = 80.0  # at range_max: no return
    ranges[8] = np.nan
    recs = [
        (scan_topic, SCAN, 0.5 + 0.1 * k, m.scan(1.0 - 0.1 * k, ranges, frame=laser))
        for k in range(3)
    ]  # stamps in reverse record order: sorted by stamp
    odoms = [(1.0, 0.0, 0.0, 0.0), (1.2, 1.0, 2.0, 0.5), (1.2, 9.0, 9.0, 0.0), (1.1, 0.5, 1.0, 3.0)]
    recs += [(odom_topic, ODOM, 0.5 + 0.01 * k, m.odom(*o)) for k, o in enumerate(odoms)]
    if tf_links is not None:
        recs.append(("/tf_static", TF, 0.0, m.tf(*tf_links)))
    return recs


def _check_synthetic(log):
    np.testing.assert_allclose(log.scan_times, [0.8, 0.9, 1.0], atol=1e-9)
    r = log.scans[0].ranges_m
    assert np.isinf(r[7]) and np.isinf(r[8]) and r[0] == pytest.approx(1.0)
    np.testing.assert_allclose(log.odom_t, [1.0, 1.1, 1.2], atol=1e-9)  # 1.2 twice: first kept
    np.testing.assert_allclose(log.odom_xy_yaw, [[0, 0, 0], [0.5, 1.0, 3.0], [1.0, 2.0, 0.5]],
                               atol=1e-9)  # fmt: skip


@pytest.mark.parametrize("sqlite", [False, True])
def test_a_ros2_bag_with_custom_topics(tmp_path, sqlite):
    m = Msgs(ros2=True)
    links = [("base_link", "laser", (0.2, -0.1, 0.3), _yaw_q(0.25))]
    bag = write_bag(tmp_path / "run", _records(m, "/robot/scan", "/wheels", links), sqlite)
    with pytest.raises(UserError, match="no /scan messages"):
        read_laser_bag(bag)
    storage = next(bag.glob("*.db3" if sqlite else "*.mcap"))
    for path in (bag, storage):  # the rosbag2 folder and its .mcap / .db3 file
        log = read_laser_bag(path, scan_topic="/robot/scan", odom_topic="/wheels")
        _check_synthetic(log)
        np.testing.assert_allclose(log.laser_mount_xy_yaw, [0.2, -0.1, 0.25], atol=1e-12)
        assert "ROS 2 bag, /robot/scan, /wheels" in log.source


def test_a_ros1_bag_chains_the_static_frames(tmp_path):
    """base_footprint -> base_link -> plate -> laser, the odometry moving base_link: the mount
    composes base_link -> plate -> laser (yaw and offset)."""
    m = Msgs(ros2=False)
    links = [
        ("base_footprint", "base_link", (0.0, 0.0, 0.1), IDENT),
        ("base_link", "plate", (0.3, 0.0, 0.2), _yaw_q(math.pi / 2)),
        ("plate", "laser", (0.1, 0.0, 0.05), _yaw_q(0.1)),
    ]
    log = read_laser_bag(write_bag(tmp_path / "chain.bag", _records(m, tf_links=links)))
    _check_synthetic(log)
    np.testing.assert_allclose(log.laser_mount_xy_yaw, [0.3, 0.1, math.pi / 2 + 0.1], atol=1e-12)
    assert log.source == "chain.bag (ROS 1 bag, /scan, /odom)"


def test_siblings_under_a_common_root(tmp_path):
    """root -> base_link and root -> laser: the laser in base_link goes through the root."""
    m = Msgs(ros2=False)
    links = [
        ("root", "base_link", (1.0, 0.0, 0.0), _yaw_q(math.pi / 2)),
        ("root", "laser", (1.0, 1.0, 0.0), IDENT),
    ]
    log = read_laser_bag(write_bag(tmp_path / "sib.bag", _records(m, tf_links=links)))
    np.testing.assert_allclose(log.laser_mount_xy_yaw, [1.0, 0.0, -math.pi / 2], atol=1e-12)


def test_no_odometry_and_no_static_frames(tmp_path):
    m = Msgs(ros2=False)
    recs = [r for r in _records(m) if r[0] == "/scan"]
    log = read_laser_bag(write_bag(tmp_path / "scans.bag", recs))
    assert len(log.scans) == 3 and log.odom_t.shape == (0,) and log.odom_xy_yaw.shape == (0, 3)
    assert not log.has_odometry and "no odometry" in log.source
    np.testing.assert_array_equal(log.laser_mount_xy_yaw, np.zeros(3))
    # without odometry the mount is the laser in the root of its static tree
    recs.append(("/tf_static", TF, 0.0, m.tf(("base_link", "laser", (0.4, 0.0, 0.0), IDENT))))
    log = read_laser_bag(write_bag(tmp_path / "scans_tf.bag", recs))
    np.testing.assert_allclose(log.laser_mount_xy_yaw, [0.4, 0.0, 0.0])


def test_an_unconnected_laser_frame_is_mounted_at_the_identity(tmp_path):
    m = Msgs(ros2=False)
    links = [("base_link", "camera", (0.4, 0.0, 0.0), IDENT)]
    log = read_laser_bag(write_bag(tmp_path / "x.bag", _records(m, tf_links=links)))
    np.testing.assert_array_equal(log.laser_mount_xy_yaw, np.zeros(3))


def _one_line_error(fn, *args, **kwargs) -> str:
    got = result_or_user_error(fn, *args, **kwargs)
    assert isinstance(got, UserError), got
    return str(got)


@pytest.mark.parametrize(
    ("q", "ok"),
    [((math.sin(0.004), 0.0, 0.0, math.cos(0.004)), True),  # 0.46 deg roll: planar enough
     ((math.sin(0.01), 0.0, 0.0, math.cos(0.01)), False),  # 1.15 deg roll
     ((0.0, math.sin(0.1), 0.0, math.cos(0.1)), False),  # 11.5 deg pitch
     ((1.0, 0.0, 0.0, 0.0), False),  # upside down
     ((0.0, 0.0, 0.0, 0.0), False)],  # not a rotation
)  # fmt: skip
def test_a_tilted_mount_is_refused(tmp_path, q, ok):
    m = Msgs(ros2=False)
    links = [("base_link", "laser", (0.0, 0.0, 0.0), q)]
    bag = write_bag(tmp_path / "tilt.bag", _records(m, tf_links=links))
    if ok:
        assert read_laser_bag(bag).laser_mount_xy_yaw == pytest.approx([0, 0, 0], abs=1e-12)
    else:
        assert "tilted" in _one_line_error(read_laser_bag, bag) or not any(q)


def test_a_cycle_in_the_static_frames_is_refused(tmp_path):
    m = Msgs(ros2=False)
    links = [("plate", "laser", (0, 0, 0), IDENT), ("laser", "plate", (0, 0, 0), IDENT)]
    bag = write_bag(tmp_path / "cycle.bag", _records(m, tf_links=links))
    assert "cycle" in _one_line_error(read_laser_bag, bag)


def test_wrong_types_and_missing_topics(tmp_path):
    m = Msgs(ros2=False)
    recs = _records(m)
    swapped = [(("/odom" if t == "/scan" else "/scan"), ty, s, msg) for t, ty, s, msg in recs]
    bag = write_bag(tmp_path / "swapped.bag", swapped)
    assert "/scan is nav_msgs/msg/Odometry, expected sensor_msgs/msg/LaserScan" in _one_line_error(
        read_laser_bag, bag
    )
    assert "no /laser messages" in _one_line_error(read_laser_bag, bag, scan_topic="/laser")
    bad_tf = [*recs, ("/tf_static", ODOM, 0.0, m.odom(0.0, 0, 0, 0))]
    bag = write_bag(tmp_path / "bad_tf.bag", bad_tf)
    assert "/tf_static is nav_msgs/msg/Odometry" in _one_line_error(read_laser_bag, bag)


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [("angle_increment", 0.0, "increment"), ("angle_min", math.nan, "angle_min"),
     ("range_max", math.inf, "range bounds"), ("ranges", np.full(20_000, 1.0), "20,000 beams"),
     ("range_min", -1.0, "range bounds")],
)  # fmt: skip
def test_hostile_scans_are_one_line(tmp_path, field, value, needle):
    m = Msgs(ros2=True)
    scan = m.scan(1.0, np.ones(180))
    setattr(scan, field, np.asarray(value, np.float32) if field == "ranges" else value)
    bag = write_bag(tmp_path / "hostile", [("/scan", SCAN, 1.0, scan)])
    assert needle in _one_line_error(read_laser_bag, bag)


def test_hostile_odometry_is_one_line(tmp_path):
    m = Msgs(ros2=True)
    recs = [("/scan", SCAN, 1.0, m.scan(1.0, np.ones(180)))]
    hostile = {
        "far": m.odom(1.0, 1e5, 0.0, 0.0),
        "nan": m.odom(1.0, math.nan, 0, 0),
        "q-nan": m.odom(1.0, 0.0, 0.0, 0.0, q=(0, 0, math.nan, 1)),
    }
    for name, odom in hostile.items():
        bag = write_bag(tmp_path / name, [*recs, ("/odom", ODOM, 1.0, odom)])
        assert "odometry" in _one_line_error(read_laser_bag, bag)


def test_unreadable_bags_are_one_line(tmp_path):
    data = INTEL.read_bytes()
    bad = {
        "cut.bag": data[: len(data) // 2],
        "junk.bag": b"#ROSBAG V2.0\n" + b"x" * 999,
        "junk.mcap": bytes(range(256)) * 4,
        "empty.bag": b"",
    }
    for name, content in bad.items():
        (tmp_path / name).write_bytes(content)
        _one_line_error(read_laser_bag, tmp_path / name)
    assert "does not exist" in _one_line_error(read_laser_bag, tmp_path / "nothing.bag")


def test_the_log_limits_are_checked(monkeypatch):
    monkeypatch.setattr("slam_uav.io.laser_bag.MAX_LOG_RECORDS", 100)  # the slice: 101 odometry
    assert "more than 100 messages of a topic" in _one_line_error(read_laser_bag, INTEL)
    monkeypatch.setattr("slam_uav.io.laser_bag.MAX_LOG_RECORDS", 10**6)
    monkeypatch.setattr("slam_uav.io.laser_bag.MAX_LOG_BEAMS", 180 * 20)
    assert "more than 3,600 beams" in _one_line_error(read_laser_bag, INTEL)


def test_scans_in_several_frames_are_refused(tmp_path):
    m = Msgs(ros2=False)
    recs = _records(m)
    recs.append(("/scan", SCAN, 2.0, m.scan(2.0, np.ones(180), frame="laser_rear")))
    bag = write_bag(tmp_path / "two.bag", recs)
    assert "several frames ['laser', 'laser_rear']" in _one_line_error(read_laser_bag, bag)


def test_an_empty_odometry_topic_is_no_odometry(tmp_path):
    m = Msgs(ros2=True)
    recs = [r for r in _records(m) if r[0] == "/scan"]
    bag = tmp_path / "empty_odom"
    from rosbags.rosbag2 import StoragePlugin, Writer

    with Writer(bag, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection("/scan", SCAN, typestore=m.store)
        w.add_connection("/odom", ODOM, typestore=m.store)
        for _, _, t, msg in recs:
            w.write(conn, int(t * 1e9), m.store.serialize_cdr(msg, SCAN))
    log = read_laser_bag(bag)
    assert len(log.scans) == 3 and log.odom_t.size == 0 and "no odometry" in log.source


def test_an_empty_child_frame_mounts_in_the_root(tmp_path):
    m = Msgs(ros2=False)
    links = [("base_link", "laser", (0.4, 0.0, 0.0), IDENT)]
    recs = [r for r in _records(m, tf_links=links) if r[0] != "/odom"]
    recs.append(("/odom", ODOM, 1.0, m.odom(1.0, 0.0, 0.0, 0.0, child="")))
    log = read_laser_bag(write_bag(tmp_path / "nochild.bag", recs))
    np.testing.assert_allclose(log.laser_mount_xy_yaw, [0.4, 0.0, 0.0])
