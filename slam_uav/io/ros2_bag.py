"""ROS 2 bags in MCAP storage: a writer of a run's messages (the reverse:
:mod:`slam_uav.io.ros2_bag_reader`).

File format only (rosbags, pure Python; no ROS install): inputs are the project's messages
(:mod:`slam_uav.types`) and plain numpy arrays; nothing here knows a world, a simulator or an
estimator. The file is one ``.mcap`` (the ``rosbag2`` metadata record inside it), readable by
``ros2 bag`` (``rosbag2_storage_mcap``), Foxglove and rosbags. Messages use the ROS 2 Humble
definitions (embedded in the file), CDR encoding, rosbag2 metadata version 8 (integer QoS, read by
Humble to Jazzy). Chunks are zstd-compressed (MCAP's own compression, not rosbag2's file
compression: every MCAP reader decompresses it).

Time: sim time. Header stamps and the bag's record (log) times are nanoseconds from the run's
start; a header stamp is when a measurement was taken (a scan is stamped with its acquisition,
recorded when it was delivered, ``lidar.latency_s`` later), the record time when it came out
of the simulator. ``/clock`` carries the sim clock, so ``ros2 bag play`` without ``--clock``
drives ``use_sim_time`` nodes with it.

Frames (REP-103, REP-105):

* ``map``: the world frame of the anchors (and of the truth).
* ``odom``: the estimator's scan-odometry (KISS-ICP) frame: continuous, drifting.
* ``base_link``: the body (FLU); ``laser``, ``sonar`` (x along body -z, the sonar's beam, as
  ``sensor_msgs/Range`` wants) and ``uwb_tag`` are fixed in it (``/tf_static``).
* ``uwb_anchor_<id>``: each UWB anchor, fixed in ``map`` (``/tf_static``).
* ``base_link_truth``: the simulator's true body pose in ``map`` (ground truth, for
  evaluation; no estimator output).

``map -> odom`` is the estimator's correction, published once it is aligned with the anchors
(before that the estimate lives in ``odom`` only and ``/map`` is stamped in ``odom``).

Topics (type, rate at the default config, frame):

==================  ==============================  ============  ==============================
``/clock``          rosgraph_msgs/Clock             120 Hz (*)    (sim time)
``/scan``           sensor_msgs/LaserScan           40 Hz         ``laser``
``/imu``            sensor_msgs/Imu                 120 Hz        ``base_link``
``/altitude``       sensor_msgs/Range (sonar)       20 Hz         ``sonar``
``/uwb``            sensor_msgs/Range, one a range  10 Hz epochs  ``uwb_anchor_<id>``
``/uwb/anchors``    visualization_msgs/MarkerArray  once, latched ``map``
``/odom``           nav_msgs/Odometry               40 Hz         ``odom`` -> ``base_link``
``/tf``             tf2_msgs/TFMessage              2 x 40 Hz     ``map->odom->base_link``;
                                                                  ``map->base_link_truth``
``/tf_odom``        tf2_msgs/TFMessage              40 Hz         ``odom->base_link`` only
``/tf_static``      tf2_msgs/TFMessage              once, latched ``base_link->laser|sonar|
                                                                  uwb_tag``,
                                                                  ``map->uwb_anchor_<id>``
``/map``            nav_msgs/OccupancyGrid          1 Hz, latched ``map`` (``odom`` before the
                                                                  alignment)
==================  ==============================  ============  ==============================

(*) the writer's caller picks the rates (:mod:`slam_uav.mission.bag_hook`: the sensors' config
rates, on whole physics steps).

Conventions per message:

* ``/scan``: ``angle_min``/``angle_increment`` are the scan's, ``angle_max = angle_min + (n - 1)
  increment``; a beam with no return is ``+inf`` (REP-117). ``time_increment`` is 0: the
  simulated scan is taken at one instant (nothing to de-skew); ``scan_time`` is the period.
* ``/imu``: angular velocity (rad/s) and linear acceleration = specific force (m/s², reads
  +9.81 on z at rest), body frame, with the noise variances on the covariance diagonals; no
  orientation (``orientation_covariance[0] = -1``, as the message definition says).
* ``/uwb``: one ``sensor_msgs/Range`` per two-way range, ``header.frame_id`` =
  ``uwb_anchor_<id>`` (the anchor that answered), ``range`` the 3D distance in metres from the
  anchor to the tag (``uwb_tag``), not a distance along the frame's x axis. The ranges of one
  epoch share a stamp. ``radiation_type`` is 1 (the message has no radio value; INFRARED
  is the "not ultrasound" one), ``field_of_view`` 2 pi (omnidirectional). The simulator's
  line-of-sight flag is not recorded (an estimator must not use it).
* ``/altitude``: the sonar's range along its beam, ``+inf`` without a return.
* ``/odom``: the scan-odometry pose of ``base_link`` in ``odom`` (z: the sonar height), twist
  in ``base_link`` (the motion filter's horizontal velocity, the gyro's yaw rate); covariances
  0 (not given).
* ``/map``: values -1 (unknown), 0..100; row-major from the cell at ``info.origin`` (lower
  left corner, rows along +y), exactly the project's grid layout (no flip; a PGM image is the
  flipped one).
* ``/tf_odom`` repeats ``odom -> base_link`` without the estimator's ``map -> odom``: remap it
  onto ``/tf`` (and ``/tf`` away) to run another SLAM on the bag.

Writing goes to a temporary folder next to the target; :meth:`Ros2BagWriter.close` renames the
finished ``.mcap`` onto the target (an existing file is replaced, as a rerun recording is), so
a crash never leaves a half bag under the final name.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from slam_uav.errors import UserError
from slam_uav.io.atomic import commit
from slam_uav.types import Altitude, ImuSample, LidarScan, UwbEpoch

MAP, ODOM, BASE, LASER, SONAR, TAG = "map", "odom", "base_link", "laser", "sonar", "uwb_tag"
TRUTH = "base_link_truth"
ANCHOR_PREFIX = "uwb_anchor_"
RADIATION_ULTRASOUND, RADIATION_INFRARED = 0, 1
ANCHOR_MARKER_NS = "uwb_anchors"

_LATCHED = frozenset({"/tf_static", "/uwb/anchors", "/map"})
TOPIC_TYPES = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/uwb/anchors": "visualization_msgs/msg/MarkerArray",
    "/imu": "sensor_msgs/msg/Imu",
    "/altitude": "sensor_msgs/msg/Range",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/uwb": "sensor_msgs/msg/Range",
    "/odom": "nav_msgs/msg/Odometry",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_odom": "tf2_msgs/msg/TFMessage",
    "/map": "nav_msgs/msg/OccupancyGrid",
}
"""Every topic the writer records and its ROS 2 type."""

_SONAR_IN_BODY_XYZW = (0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5))
"""The sonar frame's rotation in the body: +90 deg about y, so its x axis points along body -z."""


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def to_ns(t_s: float) -> int:
    """Sim seconds -> integer nanoseconds (rounded)."""
    return int(round(t_s * 1e9))


@dataclass(frozen=True)
class BagSensors:
    """What the fixed fields of the messages need: the sensors' mounts (body frame, m), the
    anchors (id -> (3,) world position, m) and the sensors' constants."""

    laser_offset_m: np.ndarray
    sonar_offset_m: np.ndarray
    tag_offset_m: np.ndarray
    anchors: dict[int, np.ndarray]
    scan_period_s: float  # 1 / the LIDAR rate, s
    sonar_range_m: tuple[float, float]  # (min, max), m
    uwb_max_range_m: float
    gyro_noise_std_rps: float = 0.0
    accel_noise_std_mps2: float = 0.0


class _Messages:
    """Builders of the ROS messages (rosbags' generated classes of the Humble store)."""

    def __init__(self, store) -> None:
        self.t = store.types

    def time(self, t_s: float):
        ns = to_ns(t_s)
        return self.t["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)

    def header(self, t_s: float, frame_id: str):
        return self.t["std_msgs/msg/Header"](stamp=self.time(t_s), frame_id=frame_id)

    def vector(self, v) -> Any:
        return self.t["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def quat(self, q) -> Any:
        return self.t["geometry_msgs/msg/Quaternion"](
            x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
        )

    def pose(self, xyz, q) -> Any:
        p = self.t["geometry_msgs/msg/Point"](x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))
        return self.t["geometry_msgs/msg/Pose"](position=p, orientation=self.quat(q))

    def transform(self, t_s: float, parent: str, child: str, xyz, q) -> Any:
        tf = self.t["geometry_msgs/msg/Transform"](
            translation=self.vector(xyz), rotation=self.quat(q)
        )
        return self.t["geometry_msgs/msg/TransformStamped"](
            header=self.header(t_s, parent), child_frame_id=child, transform=tf
        )

    def tf_message(self, transforms: list) -> Any:
        return self.t["tf2_msgs/msg/TFMessage"](transforms=transforms)

    def range_msg(self, t_s: float, frame: str, kind: int, fov: float, lo_hi, r: float) -> Any:
        return self.t["sensor_msgs/msg/Range"](
            header=self.header(t_s, frame),
            radiation_type=kind,
            field_of_view=float(fov),
            min_range=float(lo_hi[0]),
            max_range=float(lo_hi[1]),
            range=float(r),
        )

    def anchor_marker(self, anchor_id: int, xyz) -> Any:
        t = self.t
        empty = np.zeros(0, dtype=np.uint8)
        return t["visualization_msgs/msg/Marker"](
            header=self.header(0.0, MAP),
            ns=ANCHOR_MARKER_NS,
            id=int(anchor_id),
            type=2,  # SPHERE
            action=0,  # ADD
            pose=self.pose(xyz, (0.0, 0.0, 0.0, 1.0)),
            scale=self.vector((0.15, 0.15, 0.15)),
            color=t["std_msgs/msg/ColorRGBA"](r=1.0, g=0.6, b=0.0, a=1.0),
            lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            frame_locked=False,
            points=[],
            colors=[],
            texture_resource="",
            texture=t["sensor_msgs/msg/CompressedImage"](
                header=self.header(0.0, ""), format="", data=empty
            ),
            uv_coordinates=[],
            text=f"{ANCHOR_PREFIX}{anchor_id}",
            mesh_resource="",
            mesh_file=t["visualization_msgs/msg/MeshFile"](filename="", data=empty),
            mesh_use_embedded_materials=False,
        )


def _qos(latched: bool):
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    durability = QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE
    never = QosTime(sec=2147483647, nsec=4294967295)  # rmw's "infinite" duration
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=1 if latched else 10,
        reliability=QosReliability.RELIABLE,
        durability=durability,
        deadline=never,
        lifespan=never,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=never,
        avoid_ros_namespace_conventions=False,
    )


def yaw_quat(yaw_rad: float) -> tuple[float, float, float, float]:
    """xyzw quaternion of a rotation by ``yaw_rad`` about z."""
    return (0.0, 0.0, math.sin(yaw_rad / 2), math.cos(yaw_rad / 2))


def check_bag_path(path: str | os.PathLike[str]) -> Path:
    """The bag's target path; :class:`UserError` unless it names an ``.mcap`` file."""
    path = Path(path)
    if path.suffix != ".mcap":
        raise UserError(f"a bag is written as one MCAP file: name it *.mcap, not '{path.name}'")
    if path.is_dir():
        raise UserError(f"bag path {path} is a folder")
    return path


class Ros2BagWriter:
    """Writes the topics of the module docstring into ``path`` (``*.mcap``).

    Use as a context manager (or call :meth:`close`; :meth:`abort` on failure). The static
    transforms and the anchors are written at construction, stamped 0. Every ``write_*`` takes
    the record time ``log_t`` (sim s) besides the message's own stamp; times are sim seconds,
    frames the module docstring's.
    """

    def __init__(self, path: str | os.PathLike[str], sensors: BagSensors, compress: bool = True):
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

        self.path = check_bag_path(path)
        self.sensors = sensors
        self._store = _typestore()
        self._msg = _Messages(self._store)
        try:
            self._tmp = Path(tempfile.mkdtemp(prefix=f"{self.path.name}.", dir=self.path.parent))
        except OSError as exc:
            raise UserError(f"cannot write to {self.path.parent}: {exc.strerror or exc}") from exc
        self._writer = Writer(self._tmp / "bag", version=8, storage_plugin=StoragePlugin.MCAP)
        if compress:
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        no_orientation = np.zeros(9)
        no_orientation[0] = -1.0  # sensor_msgs/Imu: "no orientation estimate"
        self._imu_covariances = (
            no_orientation,
            np.diag([sensors.gyro_noise_std_rps**2] * 3).ravel(),
            np.diag([sensors.accel_noise_std_mps2**2] * 3).ravel(),
        )
        #: messages written per topic
        self.counts = dict.fromkeys(TOPIC_TYPES, 0)
        try:
            self._writer.open()
            self._conns = {
                topic: self._writer.add_connection(
                    topic,
                    msgtype,
                    typestore=self._store,
                    offered_qos_profiles=[_qos(topic in _LATCHED)],
                )
                for topic, msgtype in TOPIC_TYPES.items()
            }
            self._write_static()
        except BaseException:
            self.abort()
            raise

    def _put(self, topic: str, log_t: float, msg: Any) -> None:
        data = self._store.serialize_cdr(msg, TOPIC_TYPES[topic])
        self._writer.write(self._conns[topic], to_ns(log_t), data)
        self.counts[topic] += 1

    def _write_static(self) -> None:
        s, m = self.sensors, self._msg
        ident = (0.0, 0.0, 0.0, 1.0)
        tfs = [
            m.transform(0.0, BASE, LASER, s.laser_offset_m, ident),
            m.transform(0.0, BASE, SONAR, s.sonar_offset_m, _SONAR_IN_BODY_XYZW),
            m.transform(0.0, BASE, TAG, s.tag_offset_m, ident),
        ]
        ids = sorted(s.anchors)
        tfs += [m.transform(0.0, MAP, f"{ANCHOR_PREFIX}{i}", s.anchors[i], ident) for i in ids]
        self._put("/tf_static", 0.0, m.tf_message(tfs))
        markers = [m.anchor_marker(i, s.anchors[i]) for i in ids]
        array = self._store.types["visualization_msgs/msg/MarkerArray"](markers=markers)
        self._put("/uwb/anchors", 0.0, array)

    # ------------------------------------------------------------------ sensors

    def write_clock(self, t: float) -> None:
        """``/clock`` at sim time ``t``, s."""
        self._put(
            "/clock", t, self._store.types["rosgraph_msgs/msg/Clock"](clock=self._msg.time(t))
        )

    def write_scan(self, scan: LidarScan, log_t: float) -> None:
        """``/scan``: stamped when the scan was taken (``scan.t``), recorded at ``log_t``."""
        n = scan.ranges_m.size
        msg = self._store.types["sensor_msgs/msg/LaserScan"](
            header=self._msg.header(scan.t, LASER),
            angle_min=scan.angle_min_rad,
            angle_max=scan.angle_min_rad + (n - 1) * scan.angle_increment_rad,
            angle_increment=scan.angle_increment_rad,
            time_increment=0.0,
            scan_time=self.sensors.scan_period_s,
            range_min=scan.range_min_m,
            range_max=scan.range_max_m,
            ranges=np.asarray(scan.ranges_m, dtype=np.float32),  # inf stays +inf (REP-117)
            intensities=np.zeros(0, dtype=np.float32),
        )
        self._put("/scan", log_t, msg)

    def write_imu(self, imu: ImuSample, log_t: float) -> None:
        """``/imu``: specific force and angular rate, body frame; no orientation."""
        m, cov = self._msg, self._imu_covariances
        msg = self._store.types["sensor_msgs/msg/Imu"](
            header=m.header(imu.t, BASE),
            orientation=m.quat((0.0, 0.0, 0.0, 1.0)),
            orientation_covariance=cov[0],
            angular_velocity=m.vector(imu.angular_rate_rps),
            angular_velocity_covariance=cov[1],
            linear_acceleration=m.vector(imu.specific_force_mps2),
            linear_acceleration_covariance=cov[2],
        )
        self._put("/imu", log_t, msg)

    def write_altitude(self, alt: Altitude, log_t: float) -> None:
        """``/altitude``: the sonar's range along its beam (``+inf``: no return)."""
        lo_hi = self.sensors.sonar_range_m
        msg = self._msg.range_msg(alt.t, SONAR, RADIATION_ULTRASOUND, 0.0, lo_hi, alt.range_m)
        self._put("/altitude", log_t, msg)

    def write_uwb(self, epoch: UwbEpoch, log_t: float) -> None:
        """``/uwb``: one Range per range of the epoch, in the answering anchor's frame."""
        lo_hi = (0.0, self.sensors.uwb_max_range_m)
        for r in epoch.ranges:
            frame = f"{ANCHOR_PREFIX}{r.anchor_id}"
            msg = self._msg.range_msg(
                epoch.t, frame, RADIATION_INFRARED, 2 * math.pi, lo_hi, r.range_m
            )
            self._put("/uwb", log_t, msg)

    # ------------------------------------------------------------------ estimate and truth

    def write_estimate(self, est: EstimateSample, log_t: float) -> None:
        """``/odom``, ``/tf`` (``odom -> base_link``, and ``map -> odom`` once aligned) and
        ``/tf_odom`` of one estimator sample."""
        m = self._msg
        x, y, yaw = (float(v) for v in est.odom_pose)
        z = est.height_m if math.isfinite(est.height_m) else 0.0
        q = yaw_quat(yaw)
        body = m.transform(est.t, ODOM, BASE, (x, y, z), q)
        t = self._store.types
        twist = t["geometry_msgs/msg/Twist"](
            linear=m.vector((*est.velocity_body_mps[:2], 0.0)),
            angular=m.vector((0.0, 0.0, est.yaw_rate_rps)),
        )
        odom = t["nav_msgs/msg/Odometry"](
            header=m.header(est.t, ODOM),
            child_frame_id=BASE,
            pose=t["geometry_msgs/msg/PoseWithCovariance"](
                pose=m.pose((x, y, z), q), covariance=np.zeros(36)
            ),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
        )
        self._put("/odom", log_t, odom)
        tfs = [body]
        if est.map_from_odom is not None:
            mx, my, myaw = (float(v) for v in est.map_from_odom)
            tfs.append(m.transform(est.t, MAP, ODOM, (mx, my, 0.0), yaw_quat(myaw)))
        self._put("/tf", log_t, m.tf_message(tfs))
        self._put("/tf_odom", log_t, m.tf_message([body]))

    def write_correction(self, t: float, map_from_odom: np.ndarray) -> None:
        """``/tf`` ``map -> odom`` alone (x m, y m, yaw rad) at sim time ``t``."""
        x, y, yaw = (float(v) for v in map_from_odom)
        tf = self._msg.transform(t, MAP, ODOM, (x, y, 0.0), yaw_quat(yaw))
        self._put("/tf", t, self._msg.tf_message([tf]))

    def write_truth(self, t: float, position_m, quaternion_xyzw) -> None:
        """``/tf`` ``map -> base_link_truth``: the true body pose at sim time ``t`` (world)."""
        tf = self._msg.transform(t, MAP, TRUTH, position_m, quaternion_xyzw)
        self._put("/tf", t, self._msg.tf_message([tf]))

    def write_map(self, grid: GridSample, log_t: float) -> None:
        """``/map``: the grid's ROS values, row-major from the origin cell (no flip)."""
        values = np.asarray(grid.values)
        rows, cols = values.shape
        t, m = self._store.types, self._msg
        info = t["nav_msgs/msg/MapMetaData"](
            map_load_time=m.time(grid.t),
            resolution=float(grid.resolution_m),
            width=cols,
            height=rows,
            origin=m.pose((*grid.origin_xy_m, 0.0), (0.0, 0.0, 0.0, 1.0)),
        )
        data = np.ascontiguousarray(values, dtype=np.int8).ravel()
        msg = t["nav_msgs/msg/OccupancyGrid"](
            header=m.header(grid.t, grid.frame_id), info=info, data=data
        )
        self._put("/map", log_t, msg)

    # ------------------------------------------------------------------ end

    def set_metadata(self, key: str, value: str) -> None:
        """A ``custom_data`` entry of the bag's rosbag2 metadata (set before :meth:`close`)."""
        self._writer.set_custom_data(key, value)

    def close(self) -> Path:
        """Finish the file and rename it onto :attr:`path`; returns the path."""
        try:
            self._writer.close()
            mcap = self._tmp / "bag" / "bag.mcap"
            with open(mcap, "rb") as f:
                os.fsync(f.fileno())
            commit(mcap, self.path)
        finally:
            shutil.rmtree(self._tmp, ignore_errors=True)
        return self.path

    def abort(self) -> None:
        """Drop the unfinished bag (the target is left as it was)."""
        try:
            if self._writer.storage is not None:
                self._writer.abort()
        finally:
            shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self) -> Ros2BagWriter:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


@dataclass(frozen=True)
class EstimateSample:
    """One estimator output for the bag: the scan-odometry body pose ``odom_pose`` (x m, y m,
    yaw rad; ``odom`` frame) at sim time ``t``, the sonar height (m, nan: unknown), the pose of
    ``odom`` in ``map`` (x, y, yaw; None before the alignment), the horizontal velocity in the
    body frame (m/s) and the yaw rate (rad/s)."""

    t: float
    odom_pose: np.ndarray
    height_m: float
    map_from_odom: np.ndarray | None
    velocity_body_mps: np.ndarray = field(default_factory=lambda: np.zeros(2))
    yaw_rate_rps: float = 0.0


@dataclass(frozen=True)
class GridSample:
    """An occupancy grid for ``/map``: ROS ``values`` ``[row = y, col = x]`` int8, the world
    xy (m) of cell (0, 0)'s lower-left corner, the cell side (m), the frame it is in."""

    t: float
    values: np.ndarray
    origin_xy_m: tuple[float, float]
    resolution_m: float
    frame_id: str = MAP
