"""Reading a ROS 2 bag (MCAP or SQLite, a file or a rosbag2 folder) back into the project's
messages: the reverse of :mod:`slam_uav.io.ros2_bag` (whose docstring has the topics, frames and
conventions). File format only (rosbags); :class:`UserError` for a missing or unreadable bag.

:class:`Ros2BagReader` opens ROS 1 bags (``*.bag``) too (rosbags' ``AnyReader`` reads both):
:mod:`slam_uav.io.laser_bag` reads the 2D LIDAR logs of either through it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slam_uav.errors import UserError
from slam_uav.io.ros2_bag import (
    ANCHOR_MARKER_NS,
    ANCHOR_PREFIX,
)
from slam_uav.limits import coordinate_problem
from slam_uav.types import Altitude, ImuSample, LidarScan, UwbEpoch, UwbRange


@dataclass(frozen=True)
class StaticFrame:
    """A fixed transform: ``child``'s pose in ``parent`` (m, xyzw)."""

    parent: str
    translation_m: np.ndarray
    quaternion_xyzw: np.ndarray


@dataclass(frozen=True)
class FrameTrack:
    """Timed poses of one frame in another from ``/tf`` (s, m, xyzw)."""

    t: np.ndarray
    xyz: np.ndarray
    quat_xyzw: np.ndarray


@dataclass(frozen=True)
class BagMap:
    """One ``/map`` message as a grid: ``values[row = y, col = x]``, origin, resolution."""

    t: float
    frame_id: str
    values: np.ndarray
    origin_xy_m: tuple[float, float]
    resolution_m: float


SensorMessage = LidarScan | ImuSample | Altitude | UwbEpoch
_FEED_ORDER = {"/imu": 0, "/altitude": 1, "/scan": 2, "/uwb": 3}
"""Messages recorded at one time are handed out in the mission's order (IMU, sonar, scan, UWB)."""


class Ros2BagReader:
    """Reads a ROS 2 bag (an ``.mcap`` or ``.db3`` file, or a rosbag2 folder), or a ROS 1
    ``.bag``, into the project's messages. Use as a context manager. :class:`UserError` for a
    missing or unreadable bag."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        from rosbags.highlevel import AnyReader

        self.path = Path(path)
        if not self.path.exists():
            raise UserError(f"bag {self.path} does not exist")
        try:
            self._reader = AnyReader([self.path])
            self._reader.open()
        except Exception as exc:  # rosbags raises several error types for a bad file
            raise UserError(f"cannot read bag {self.path}: {one_line(exc)}") from None

    def __enter__(self) -> Ros2BagReader:
        return self

    def __exit__(self, *exc) -> None:
        self._reader.close()

    @property
    def is_ros2(self) -> bool:
        """True for a ROS 2 bag, False for a ROS 1 bag (``*.bag``)."""
        return bool(self._reader.is2)

    @property
    def duration_s(self) -> float:
        """From the first to the last record, s."""
        return self._reader.duration / 1e9 if self._reader.message_count else 0.0

    def topics(self) -> dict[str, tuple[str, int]]:
        """Topic -> (ROS type, message count)."""
        return {
            name: (info.msgtype or "", info.msgcount) for name, info in self._reader.topics.items()
        }

    def require(self, topic: str, msgtype: str) -> None:
        """:class:`UserError` unless the bag has ``topic`` with messages of ``msgtype``."""
        have = self.topics().get(topic)
        if have is None or have[1] == 0:
            raise UserError(f"bag {self.path} has no {topic} messages ({msgtype})")
        if have[0] != msgtype:
            raise UserError(f"bag {self.path}: {topic} is {have[0]}, expected {msgtype}")

    def messages(self, *topics: str) -> Iterator[tuple[str, int, Any]]:
        """(topic, record time ns, deserialised message) of ``topics``, in record-time order."""
        conns = [c for c in self._reader.connections if c.topic in topics]
        try:
            for conn, ns, raw in self._reader.messages(connections=conns):
                yield conn.topic, ns, self._reader.deserialize(raw, conn.msgtype)
        except UserError:
            raise
        except Exception as exc:
            raise UserError(f"cannot read bag {self.path}: {one_line(exc)}") from None

    def static_frames(self) -> dict[str, StaticFrame]:
        """Child frame -> its fixed transform, from ``/tf_static`` (the latest one wins)."""
        frames: dict[str, StaticFrame] = {}
        for _, _, msg in self.messages("/tf_static"):
            for tf in msg.transforms:
                xyz, q = _transform_arrays(tf.transform)
                if problem := coordinate_problem(xyz):  # mounts and anchors: positions, m
                    raise UserError(
                        f"bag {self.path}: /tf_static {tf.header.frame_id} -> "
                        f"{tf.child_frame_id}: {problem}"
                    )
                frames[tf.child_frame_id] = StaticFrame(tf.header.frame_id, xyz, q)
        return frames

    def anchors(self) -> dict[int, np.ndarray]:
        """Anchor id -> (3,) position (m, ``map``), from ``/uwb/anchors`` markers, else from
        the ``map -> uwb_anchor_<id>`` static frames."""
        found: dict[int, np.ndarray] = {}
        for _, _, msg in self.messages("/uwb/anchors"):
            for mk in msg.markers:
                if mk.ns == ANCHOR_MARKER_NS:
                    p = mk.pose.position
                    if problem := coordinate_problem((p.x, p.y, p.z)):
                        raise UserError(f"bag {self.path}: /uwb/anchors {mk.id}: {problem}")
                    found[int(mk.id)] = np.array([p.x, p.y, p.z])
        if found:
            return found
        for child, frame in self.static_frames().items():
            anchor = anchor_id(child)
            if anchor is not None:
                found[anchor] = frame.translation_m.copy()
        return found

    def frame_track(self, parent: str, child: str) -> FrameTrack | None:
        """The ``parent -> child`` transforms on ``/tf`` in stamp order (None: none)."""
        t, xyz, quat = [], [], []
        for _, _, msg in self.messages("/tf"):
            for tf in msg.transforms:
                if tf.child_frame_id == child and tf.header.frame_id == parent:
                    a, q = _transform_arrays(tf.transform)
                    t.append(_stamp_s(tf.header.stamp))
                    xyz.append(a)
                    quat.append(q)
        if not t:
            return None
        order = np.argsort(np.array(t), kind="stable")
        return FrameTrack(np.array(t)[order], np.array(xyz)[order], np.array(quat)[order])

    def maps(self) -> list[BagMap]:
        """Every ``/map`` message as a :class:`BagMap`."""
        out = []
        for _, ns, msg in self.messages("/map"):
            info = msg.info
            if len(msg.data) != info.height * info.width:
                raise UserError(
                    f"bag {self.path}: /map at {ns / 1e9:.3f} s holds {len(msg.data)} cells, "
                    f"not {info.height} x {info.width}"
                )
            values = np.asarray(msg.data, dtype=np.int8).reshape(info.height, info.width)
            origin = (float(info.origin.position.x), float(info.origin.position.y))
            out.append(
                BagMap(
                    _stamp_s(msg.header.stamp),
                    msg.header.frame_id,
                    values,
                    origin,
                    float(info.resolution),
                )
            )
        return out

    def sensor_stream(
        self, anchors: dict[int, np.ndarray]
    ) -> Iterator[tuple[float, list[SensorMessage]]]:
        """The sensor messages (``/imu``, ``/altitude``, ``/scan``, ``/uwb``) as the project's
        types, grouped by record time (s) and in the mission's order within a group. UWB
        ranges of one group form one epoch (ranges to anchors not in ``anchors`` are
        dropped; ``los`` is unknown and set True: an estimator must not read it)."""
        group: list[tuple[str, Any]] = []
        group_ns = None
        for topic, ns, msg in self.messages(*_FEED_ORDER):
            if group and ns != group_ns:
                yield group_ns / 1e9, _convert_group(group, anchors)
                group = []
            group_ns = ns
            group.append((topic, msg))
        if group:
            yield group_ns / 1e9, _convert_group(group, anchors)


def _convert_group(
    group: list[tuple[str, Any]], anchors: dict[int, np.ndarray]
) -> list[SensorMessage]:
    group.sort(key=lambda tm: _FEED_ORDER[tm[0]])  # stable: the record order within a topic
    out: list[SensorMessage] = []
    ranges: list[UwbRange] = []
    for topic, msg in group:
        if topic == "/imu":
            out.append(imu_from_msg(msg))
        elif topic == "/altitude":
            out.append(Altitude(_stamp_s(msg.header.stamp), _range_value(msg)))
        elif topic == "/scan":
            out.append(scan_from_msg(msg))
        else:
            r = uwb_from_msg(msg, anchors)
            if r is not None:
                ranges.append(r)
    if ranges:
        out.append(UwbEpoch(ranges[0].t, tuple(ranges)))
    return out


def scan_from_msg(msg: Any) -> LidarScan:
    """A LaserScan as a :class:`LidarScan` (stamp s; ranges float64, m). Beams without a valid
    return (``inf``, ``nan``, ``-inf`` or outside ``[range_min, range_max]``, REP-117) are
    ``inf``, the project's "no return"."""
    r32 = np.asarray(msg.ranges, dtype=np.float32)
    lo, hi = np.float32(msg.range_min), np.float32(msg.range_max)
    valid = np.isfinite(r32) & (r32 >= lo) & (r32 <= hi)
    ranges = np.where(valid, r32.astype(np.float64), np.inf)
    return LidarScan(
        t=_stamp_s(msg.header.stamp),
        ranges_m=ranges,
        angle_min_rad=float(msg.angle_min),
        angle_increment_rad=float(msg.angle_increment),
        range_min_m=float(msg.range_min),
        range_max_m=float(msg.range_max),
    )


def imu_from_msg(msg: Any) -> ImuSample:
    """An Imu message as an :class:`ImuSample` (specific force m/s², rate rad/s, body)."""
    a, w = msg.linear_acceleration, msg.angular_velocity
    return ImuSample(
        _stamp_s(msg.header.stamp), np.array([a.x, a.y, a.z]), np.array([w.x, w.y, w.z])
    )


def uwb_from_msg(msg: Any, anchors: dict[int, np.ndarray]) -> UwbRange | None:
    """A ``/uwb`` Range as a :class:`UwbRange` (None: not an anchor of ``anchors``)."""
    anchor = anchor_id(msg.header.frame_id)
    if anchor is None or anchor not in anchors or not math.isfinite(msg.range):
        return None
    return UwbRange(_stamp_s(msg.header.stamp), anchor, float(msg.range), anchors[anchor], True)


def anchor_id(frame: str) -> int | None:
    """The id in an anchor's frame name ``uwb_anchor_<id>`` (ASCII digits), else None."""
    digits = frame[len(ANCHOR_PREFIX) :] if frame.startswith(ANCHOR_PREFIX) else ""
    # str.isdigit() alone also takes '²', which int() refuses
    return int(digits) if digits.isascii() and digits.isdigit() else None


def _range_value(msg: Any) -> float:
    r = float(msg.range)
    return r if math.isfinite(r) and msg.min_range <= r <= msg.max_range else math.inf


def _stamp_s(stamp: Any) -> float:
    return (stamp.sec * 10**9 + stamp.nanosec) / 1e9


def _transform_arrays(tf: Any) -> tuple[np.ndarray, np.ndarray]:
    v, q = tf.translation, tf.rotation
    return np.array([v.x, v.y, v.z]), np.array([q.x, q.y, q.z, q.w])


def one_line(exc: BaseException) -> str:
    """An exception's message as one line of at most 300 characters (its type's name when
    empty), for a :class:`UserError`."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text[:300]
