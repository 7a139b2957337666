"""Writing small ROS 1 / ROS 2 bags of LaserScan, Odometry and TFMessage for the laser-bag
tests (on ``sys.path`` through pytest's ``pythonpath``; rosbags' writers, no ROS install)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

SCAN, ODOM, TF = "sensor_msgs/msg/LaserScan", "nav_msgs/msg/Odometry", "tf2_msgs/msg/TFMessage"


class Msgs:
    """Builders of the messages of one typestore (ROS 1 Noetic or ROS 2 Humble)."""

    def __init__(self, ros2: bool) -> None:
        self.ros2 = ros2
        self.store = get_typestore(Stores.ROS2_HUMBLE if ros2 else Stores.ROS1_NOETIC)
        if not ros2:  # Noetic's store has no tf2_msgs: the definition the Intel bag carries
            self.store.register(
                get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF)
            )
        self.t = self.store.types

    def header(self, t_s: float, frame: str):
        ns = int(round(t_s * 1e9))
        stamp = self.t["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
        if self.ros2:
            return self.t["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)
        return self.t["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame)

    def scan(self, t_s: float, ranges, frame="laser", angle_min=-math.pi / 2,
             increment=math.pi / 179, range_max=80.0):  # fmt: skip
        ranges = np.asarray(ranges, dtype=np.float32)
        return self.t[SCAN](
            header=self.header(t_s, frame), angle_min=angle_min,
            angle_max=angle_min + increment * (ranges.size - 1), angle_increment=increment,
            time_increment=0.0, scan_time=0.0, range_min=0.1, range_max=range_max,
            ranges=ranges, intensities=np.zeros(0, dtype=np.float32),
        )  # fmt: skip

    def odom(self, t_s: float, x: float, y: float, yaw: float, child="base_link", q=None):
        t = self.t
        q = q if q is not None else (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        pose = t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.3),
            orientation=t["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
        )
        zero = t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        return t[ODOM](
            header=self.header(t_s, "odom"), child_frame_id=child,
            pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](
                twist=t["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
                covariance=np.zeros(36),
            ),
        )  # fmt: skip

    def tf(self, *links):
        """A TFMessage of ``(parent, child, (x, y, z), (qx, qy, qz, qw))`` links."""
        t = self.t
        out = []
        for parent, child, xyz, q in links:
            tr = t["geometry_msgs/msg/Transform"](
                translation=t["geometry_msgs/msg/Vector3"](x=xyz[0], y=xyz[1], z=xyz[2]),
                rotation=t["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
            )
            out.append(t["geometry_msgs/msg/TransformStamped"](
                header=self.header(0.0, parent), child_frame_id=child, transform=tr))  # fmt: skip
        return t[TF](transforms=out)


def write_bag(
    path: Path, records: list[tuple[str, str, float, object]], sqlite: bool = False
) -> Path:
    """A bag of ``(topic, msgtype, record time s, message)``: ROS 1 when ``path`` ends in
    ``.bag``, else a ROS 2 bag (MCAP, or SQLite with ``sqlite``) in the folder ``path``
    (returned: the folder)."""
    ros2 = path.suffix != ".bag"
    store = Msgs(ros2).store
    if ros2:
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.SQLITE3 if sqlite else StoragePlugin.MCAP
        writer = Writer(path, version=8, storage_plugin=plugin)
    else:
        from rosbags.rosbag1 import Writer

        writer = Writer(path)
    with writer:
        conns = {}
        for topic, msgtype, _, _ in records:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
        for topic, msgtype, t_s, msg in sorted(records, key=lambda r: r[2]):
            data = (store.serialize_cdr if ros2 else store.serialize_ros1)(msg, msgtype)
            writer.write(conns[topic], int(round(t_s * 1e9)), data)
    return path
