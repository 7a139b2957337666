"""Mission recording: :class:`NullRecorder` (does nothing) and :class:`RerunRecorder` (.rrd file).

Stages never import rerun; they receive a recorder and call its ``log_*`` methods. Every
time-stamped call takes ``t`` (simulation seconds, timeline ``sim_time``, a duration) and
``frame`` (an integer step counter, timeline ``frame``, a sequence). Positions are metres in
the world frame (REP-103: x forward, y left, z up), quaternions are ``(x, y, z, w)``
body-to-world.

Entity paths (DESIGN.md "Rerun recording")::

    world                       view coordinates RIGHT_HAND_Z_UP (static)
    world/walls                 Boxes3D, walls (static)
    world/obstacles/boxes       Boxes3D, box obstacles coloured by kind (static)
    world/obstacles/cylinders   Cylinders3D, e.g. persons (static)
    world/anchors               Points3D labelled with anchor ids (static)
    world/map/footprints        LineStrips3D, outline of every solid at floor level (static)
    world/map/occupancy         GridMap, RGBA: known cells grey (free light .. occupied black),
                                unknown transparent; cropped to the known cells
    world/truth/uav             Transform3D of the true vehicle; ./body the airframe (static),
                                ./marker a dot of constant screen size (static)
    world/truth/path            LineStrips3D
    world/est/uav               Transform3D of the estimate; ./body, ./marker (labelled "UAV")
    world/est/uav/lidar         Transform3D of the mount (static) + Points3D in the sensor frame
    world/est/path              LineStrips3D
    world/uwb/ranges            LineStrips3D tag -> anchors, green LOS, red NLOS
    world/nav/frontiers|path|goal  Points3D / LineStrips3D / Points3D at ``nav_z_m``
    metrics/<group>/<name>      Scalars, one plot per group (slam_uav.viz.metrics); a counter
                                is plotted as metrics/<group>/<name>_per_s, its total kept
                                under metrics/<total group>/<name>
"""

from __future__ import annotations

import datetime
import os
import uuid
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Self

import numpy as np
import rerun as rr

from slam_uav.io.atomic import commit, remove_quietly, temp_path_for
from slam_uav.viz.blueprint import default_blueprint
from slam_uav.viz.metrics import (
    METRIC_GROUPS,
    RATE_WINDOW_S,
    MetricGroup,
    metric_group,
    metric_path,
    total_path,
)

# RGBA colours.
KIND_COLORS: dict[str, tuple[int, int, int, int]] = {
    "wall": (170, 170, 175, 255),
    "person": (230, 140, 60, 255),
    "cube": (70, 130, 220, 255),
    "barrier": (230, 200, 40, 255),
    "obstacle": (150, 100, 70, 255),
}
LOS_COLOR = np.array([40, 200, 60, 255], dtype=np.uint8)
NLOS_COLOR = np.array([230, 40, 40, 255], dtype=np.uint8)
TRUTH_COLOR = (40, 200, 60, 255)
EST_COLOR = (60, 140, 255, 255)
ANCHOR_COLOR = (255, 0, 200, 255)
LIDAR_COLOR = (255, 210, 0, 255)
FRONTIER_COLOR = (0, 220, 220, 255)
NAV_PATH_COLOR = (255, 120, 0, 255)
GOAL_COLOR = (255, 0, 0, 255)

_CIRCLE_SEGMENTS = 24


def solid_kind(name: str) -> str:
    """The kind of a world solid from its name prefix: wall, person, cube, barrier or obstacle."""
    lower = name.lower()
    for kind in ("wall", "person", "cube", "barrier"):
        if lower.startswith(kind):
            return kind
    return "obstacle"


class NullRecorder:
    """The recorder interface; every method does nothing (recording off).

    :class:`RerunRecorder` overrides each method. Arrays may be any array-like; they are not
    modified and not kept after the call returns.
    """

    enabled: bool = False

    def log_world(self, solids: Iterable[Any], anchors: Any) -> None:
        """Log the static world (walls, obstacles, anchors, floor-plan footprints).

        ``solids`` are duck-typed: boxes have ``name, center (3,) m, half_extents (3,) m,
        yaw_rad``; cylinders have ``name, center (3,) m, radius m, height m`` (axis along z).
        The kind (colour) comes from the name prefix, see :func:`solid_kind`. ``anchors`` is a
        ``(K, 3)`` array of world positions (labelled by index) or objects with ``position_m``
        (or ``position``) and ``anchor_id`` (or ``id``).
        """

    def set_lidar_mount(self, translation_m: Sequence[float]) -> None:
        """Place the lidar frame at ``translation_m`` (3,) in the body frame (static)."""

    def log_truth_pose(
        self, t: float, frame: int, position_m: np.ndarray, quaternion_xyzw: np.ndarray
    ) -> None:
        """True vehicle pose: position (3,) m, world frame; quaternion (4,) body-to-world."""

    def log_truth_path(self, t: float, points_m: np.ndarray, frame: int | None = None) -> None:
        """True path so far, ``(N, 3)`` m; log it at a low rate (it grows).

        Without ``frame`` the entry carries the last frame index set on this recorder.
        """

    def log_est_pose(
        self, t: float, frame: int, position_m: np.ndarray, quaternion_xyzw: np.ndarray
    ) -> None:
        """Estimated vehicle pose (same units and frames as :meth:`log_truth_pose`)."""

    def log_est_path(self, t: float, points_m: np.ndarray, frame: int | None = None) -> None:
        """Estimated path so far, ``(N, 3)`` m (see :meth:`log_truth_path`)."""

    def log_scan(self, t: float, frame: int, points_sensor_m: np.ndarray) -> None:
        """Lidar returns, ``(N, 3)`` m in the sensor frame (shown under the estimated pose)."""

    def log_uwb(
        self,
        t: float,
        frame: int,
        tag_position_m: np.ndarray,
        anchor_positions_m: np.ndarray,
        los: np.ndarray,
    ) -> None:
        """One ranging round: lines from the tag (3,) m to each anchor (K, 3) m, world frame.

        ``los`` (K,) bool colours a line green (line of sight) or red (not).
        """

    def log_scalars(self, t: float, frame: int, values: Mapping[str, float]) -> None:
        """One sample per named series, e.g. ``{"altitude_m": 1.2, "speed_mps": 0.4}``.

        The recorder files each name under its plot (:mod:`slam_uav.viz.metrics`): callers
        pass flat names; cumulative counters (``uwb_ranges_rejected_*``) are plotted as rates.
        """

    def log_occupancy(
        self,
        t: float,
        frame: int,
        grid_values: np.ndarray,
        origin_xy_m: Sequence[float],
        resolution_m: float,
    ) -> None:
        """Occupancy grid, ROS ``nav_msgs/OccupancyGrid`` layout and values.

        ``grid_values[iy, ix]`` int8: -1 unknown, 0 free .. 100 occupied; row 0 is the row at
        ``origin_xy_m[1]`` (the lowest y) and ``origin_xy_m`` is the world position of cell
        (0, 0)'s outer corner, m; ``resolution_m`` the cell side, m. Log it at a low rate (it
        is big). The rerun recorder turns it into the viewer's image order (see
        :func:`occupancy_image`).
        """

    def log_keyframes(self, t: float, frame: int, points_m: np.ndarray) -> None:
        """Keyframe positions (K, 3), world frame, m -> ``world/est/keyframes``."""

    def log_loop_closures(self, t: float, frame: int, segments_m: np.ndarray) -> None:
        """Accepted loop-closure edges (E, 2, 3), world frame, m -> ``world/est/loop_closures``."""

    def log_covariance_ellipse(
        self, t: float, frame: int, center_m: np.ndarray, covariance_xy: np.ndarray
    ) -> None:
        """3-sigma ellipse of a 2x2 position covariance (m^2) at ``center_m`` (3,) ->
        ``world/est/covariance``."""

    def log_nav(
        self,
        t: float,
        frame: int,
        frontiers_xy_m: np.ndarray | None = None,
        path_xy_m: np.ndarray | None = None,
        goal_xy_m: np.ndarray | None = None,
    ) -> None:
        """Planner state in the world plane: frontiers (N, 2), path (M, 2), goal (2,), m.

        ``None`` clears that entity (nothing current), so a stale goal does not linger.
        """

    def close(self) -> None:
        """Finish the recording (idempotent)."""

    def abort(self) -> None:
        """Drop the recording without producing the output file (idempotent)."""

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


Recorder = NullRecorder
"""The type stages annotate with: any recorder is a :class:`NullRecorder` subclass."""


class _Closed:
    """Stands in for the stream after close: any use is a bug, say so clearly."""

    def __getattr__(self, name: str) -> Any:
        raise RuntimeError("the recorder is closed")


class _Series:
    """Rows of one time series waiting to be sent as columns (one ``send_columns`` call per
    ``capacity`` rows instead of one ``log`` call per row: far less per-frame SDK work)."""

    capacity = 64

    def __init__(self, entity: str) -> None:
        self.entity = entity
        self._t: list[float] = []
        self._frames: list[int] = []
        self._rows: list[tuple[float, ...]] = []

    def add(self, t: float, frame: int, row: tuple[float, ...]) -> None:
        self._t.append(t)
        self._frames.append(frame)
        self._rows.append(row)

    @property
    def full(self) -> bool:
        return len(self._t) >= self.capacity

    def take(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t, frames, rows = np.array(self._t), np.array(self._frames), np.array(self._rows)
        self._t, self._frames, self._rows = [], [], []
        return t, frames, rows


def _time_columns(t: np.ndarray, frames: np.ndarray) -> list[Any]:
    return [
        rr.TimeColumn("sim_time", duration=t),
        rr.TimeColumn("frame", sequence=frames.astype(np.int64)),
    ]


def _file_batching() -> Any:
    """Chunk batching for a file sink: fewer, larger chunks than rerun's live-view default
    (200 ms / 2 MiB), which cuts the SDK's background encoding work during a mission."""
    return rr.ChunkBatcherConfig(
        flush_tick=datetime.timedelta(seconds=2.0), flush_num_bytes=16 * 2**20
    )


class RerunRecorder(NullRecorder):
    """Write a mission to an .rrd file through its own ``rr.RecordingStream``.

    No global rerun state is touched, so several recorders can coexist in one process. Data
    goes to a temporary file next to ``path``; :meth:`close` flushes it and renames it onto
    ``path``, so a run that crashes or aborts never leaves a partial file at ``path``. As a
    context manager it closes on success and aborts on an exception.
    """

    enabled = True

    def __init__(
        self,
        path: str | os.PathLike[str],
        application_id: str = "slam_uav",
        recording_id: str | None = None,
        *,
        arm_length_m: float = 0.12,
        nav_z_m: float = 0.05,
        single_vehicle: bool = True,
    ) -> None:
        """Open the recording; ``arm_length_m`` sizes the airframe marker (centre to rotor).

        ``recording_id`` defaults to a random UUID; pass a stable one (e.g. world-nav-seed) to
        let the viewer treat reruns of one mission as the same recording.
        """
        self.path = Path(path)
        self._nav_z = float(nav_z_m)
        self._tmp = temp_path_for(self.path)
        self._rec: Any = rr.RecordingStream(
            application_id,
            recording_id=recording_id or str(uuid.uuid4()),
            batcher_config=_file_batching(),
        )
        try:
            self._rec.save(self._tmp, default_blueprint=default_blueprint())
        except BaseException:
            remove_quietly(self._tmp)
            raise
        self._rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._arm_m = arm_length_m
        if single_vehicle:  # a team's vehicles live under world/uav/<i> (viz/team_recorder.py)
            self._log_airframe("world/truth/uav/body", arm_length_m, TRUTH_COLOR)
            self._log_airframe("world/est/uav/body", arm_length_m, EST_COLOR)
            self._log_marker("world/truth/uav/marker", TRUTH_COLOR, 5.0, None)
            self._log_marker("world/est/uav/marker", EST_COLOR, 8.0, "UAV")
        self._bounds: np.ndarray | None = None
        self._extra_groups: list[MetricGroup] = []
        self._counters: dict[str, deque[tuple[float, float]]] = {}
        self._poses: dict[str, _Series] = {}
        self._t, self._frame = 0.0, 0
        self._scalars: dict[str, _Series] = {}

    # -- static scene -------------------------------------------------------------------------

    def log_world(self, solids: Iterable[Any], anchors: Any) -> None:
        solids = list(solids or [])
        boxes = [s for s in solids if hasattr(s, "half_extents")]
        cylinders = [s for s in solids if hasattr(s, "radius") and not hasattr(s, "half_extents")]
        walls = [b for b in boxes if solid_kind(b.name) == "wall"]
        others = [b for b in boxes if solid_kind(b.name) != "wall"]
        self._log_boxes("world/walls", walls, rr.components.FillMode.TransparentFillMajorWireframe)
        self._log_boxes("world/obstacles/boxes", others, rr.components.FillMode.Solid)
        self._log_cylinders("world/obstacles/cylinders", cylinders)
        self._log_footprints(boxes, cylinders)
        self._log_anchors(anchors)
        bounds = _bounds_xy(boxes, cylinders)
        if bounds is not None:
            self._bounds = bounds
            self._send_blueprint()

    def set_lidar_mount(self, translation_m: Sequence[float]) -> None:
        self._rec.log(
            "world/est/uav/lidar",
            rr.Transform3D(translation=np.asarray(translation_m, dtype=float)),
            static=True,
        )

    # -- per frame ----------------------------------------------------------------------------

    def log_truth_pose(
        self, t: float, frame: int, position_m: np.ndarray, quaternion_xyzw: np.ndarray
    ) -> None:
        self._stamp(t, frame)
        self._log_pose("world/truth/uav", position_m, quaternion_xyzw)

    def log_truth_path(self, t: float, points_m: np.ndarray, frame: int | None = None) -> None:
        self._stamp(t, frame)
        self._rec.log("world/truth/path", _path_strip(points_m, TRUTH_COLOR))

    def log_est_pose(
        self, t: float, frame: int, position_m: np.ndarray, quaternion_xyzw: np.ndarray
    ) -> None:
        self._stamp(t, frame)
        self._log_pose("world/est/uav", position_m, quaternion_xyzw)

    def log_est_path(self, t: float, points_m: np.ndarray, frame: int | None = None) -> None:
        self._stamp(t, frame)
        self._rec.log("world/est/path", _path_strip(points_m, EST_COLOR))

    def log_scan(self, t: float, frame: int, points_sensor_m: np.ndarray) -> None:
        self._stamp(t, frame)
        pts = np.asarray(points_sensor_m, dtype=np.float32).reshape(-1, 3)
        self._rec.log("world/est/uav/lidar", rr.Points3D(pts, radii=0.025, colors=LIDAR_COLOR))

    def log_uwb(
        self,
        t: float,
        frame: int,
        tag_position_m: np.ndarray,
        anchor_positions_m: np.ndarray,
        los: np.ndarray,
    ) -> None:
        self._stamp(t, frame)
        anchors = np.asarray(anchor_positions_m, dtype=np.float32).reshape(-1, 3)
        tag = np.broadcast_to(np.asarray(tag_position_m, dtype=np.float32), anchors.shape)
        strips = np.stack((tag, anchors), axis=1)  # (K, 2, 3)
        colors = np.where(np.asarray(los, dtype=bool).reshape(-1, 1), LOS_COLOR, NLOS_COLOR)
        self._rec.log("world/uwb/ranges", rr.LineStrips3D(strips, colors=colors, radii=0.01))

    def log_scalars(self, t: float, frame: int, values: Mapping[str, float]) -> None:
        self._stamp(t, frame)
        for name, value in values.items():
            group = metric_group(name)
            if group not in METRIC_GROUPS and group not in self._extra_groups:
                self._extra_groups.append(group)
                self._send_blueprint()
            if not group.counter:
                self._add_scalar(metric_path(name), t, frame, float(value))
                continue
            total = total_path(name)
            if total is not None:
                self._add_scalar(total, t, frame, float(value))
            rate = self._counter_rate(name, t, float(value))
            if rate is not None:
                self._add_scalar(metric_path(name), t, frame, rate)

    def log_occupancy(
        self,
        t: float,
        frame: int,
        grid_values: np.ndarray,
        origin_xy_m: Sequence[float],
        resolution_m: float,
    ) -> None:
        self._stamp(t, frame)
        image, corner = occupancy_image(grid_values, origin_xy_m, resolution_m)
        if image.size == 0:  # nothing known yet
            self._rec.log("world/map/occupancy", rr.Clear(recursive=False))
            return
        height, width = image.shape[:2]
        self._rec.log(
            "world/map/occupancy",
            rr.GridMap(
                data=image.tobytes(),
                format=rr.components.ImageFormat(
                    width=width, height=height, color_model="RGBA", channel_datatype="U8"
                ),
                cell_size=float(resolution_m),
                translation=[corner[0], corner[1], 0.0],
                # Below 1 the viewer draws the map in its alpha-blended pass; at 1 (opaque
                # pass) alpha is ignored and the transparent unknown cells come out black.
                opacity=OCCUPANCY_OPACITY,
            ),
        )

    def log_keyframes(self, t: float, frame: int, points_m: np.ndarray) -> None:
        self._stamp(t, frame)
        pts = np.asarray(points_m, dtype=np.float32).reshape(-1, 3)
        self._rec.log("world/est/keyframes", rr.Points3D(pts, radii=0.04, colors=EST_COLOR))

    def log_loop_closures(self, t: float, frame: int, segments_m: np.ndarray) -> None:
        self._stamp(t, frame)
        seg = np.asarray(segments_m, dtype=np.float32).reshape(-1, 2, 3)
        self._rec.log(
            "world/est/loop_closures",
            rr.LineStrips3D(seg, colors=(255, 140, 0, 255), radii=0.02),
        )

    def log_covariance_ellipse(
        self, t: float, frame: int, center_m: np.ndarray, covariance_xy: np.ndarray
    ) -> None:
        self._stamp(t, frame)
        vals, vecs = np.linalg.eigh(np.asarray(covariance_xy, dtype=float))
        a = np.linspace(0.0, 2.0 * np.pi, 41)
        unit = np.column_stack((np.cos(a), np.sin(a)))
        ring = (unit * (3.0 * np.sqrt(np.clip(vals, 0.0, None)))) @ vecs.T
        c = np.asarray(center_m, dtype=float)
        pts = np.column_stack((ring + c[:2], np.full(len(ring), c[2]))).astype(np.float32)
        self._rec.log("world/est/covariance", rr.LineStrips3D([pts], colors=EST_COLOR, radii=0.01))

    def log_nav(
        self,
        t: float,
        frame: int,
        frontiers_xy_m: np.ndarray | None = None,
        path_xy_m: np.ndarray | None = None,
        goal_xy_m: np.ndarray | None = None,
    ) -> None:
        self._stamp(t, frame)
        z = self._nav_z
        if frontiers_xy_m is None:
            self._rec.log("world/nav/frontiers", rr.Clear(recursive=False))
        else:
            pts = _lift(frontiers_xy_m, z)
            self._rec.log(
                "world/nav/frontiers", rr.Points3D(pts, radii=0.05, colors=FRONTIER_COLOR)
            )
        if path_xy_m is None:
            self._rec.log("world/nav/path", rr.Clear(recursive=False))
        else:
            self._rec.log("world/nav/path", _path_strip(_lift(path_xy_m, z), NAV_PATH_COLOR))
        if goal_xy_m is None:
            self._rec.log("world/nav/goal", rr.Clear(recursive=False))
        else:
            goal = _lift(goal_xy_m, z)
            self._rec.log("world/nav/goal", rr.Points3D(goal, radii=0.15, colors=GOAL_COLOR))

    # -- lifecycle ----------------------------------------------------------------------------

    def close(self) -> None:
        """Flush, write the file footer and rename the temporary file onto ``path``."""
        if isinstance(self._rec, _Closed):
            return
        self._flush_series()
        rec, self._rec = self._rec, _Closed()
        rec.flush()
        rec.disconnect()  # closes the file sink (writes the footer)
        commit(self._tmp, self.path)

    def abort(self) -> None:
        """Stop recording and delete the temporary file; ``path`` is not touched."""
        if isinstance(self._rec, _Closed):
            return
        rec, self._rec = self._rec, _Closed()
        rec.disconnect()
        remove_quietly(self._tmp)

    # -- helpers ------------------------------------------------------------------------------

    def _stamp(self, t: float, frame: int | None) -> None:
        self._t = float(t)
        self._rec.set_time("sim_time", duration=self._t)
        if frame is not None:
            self._frame = int(frame)
            self._rec.set_time("frame", sequence=self._frame)

    def _log_pose(self, entity: str, position_m: np.ndarray, quaternion_xyzw: np.ndarray) -> None:
        series = self._poses.get(entity)
        if series is None:
            series = self._poses[entity] = _Series(entity)
        series.add(self._t, self._frame, (*position_m, *quaternion_xyzw))
        if series.full:
            self._flush_poses(series)

    def _flush_poses(self, series: _Series) -> None:
        t, frames, rows = series.take()
        if len(t):
            self._rec.send_columns(
                series.entity,
                indexes=_time_columns(t, frames),
                columns=rr.Transform3D.columns(translation=rows[:, :3], quaternion=rows[:, 3:]),
            )

    def _flush_scalars(self, series: _Series) -> None:
        t, frames, rows = series.take()
        if len(t):
            self._rec.send_columns(
                series.entity,
                indexes=_time_columns(t, frames),
                columns=rr.Scalars.columns(scalars=rows[:, 0]),
            )

    def _flush_series(self) -> None:
        for series in self._poses.values():
            self._flush_poses(series)
        for series in self._scalars.values():
            self._flush_scalars(series)

    def _add_scalar(self, entity: str, t: float, frame: int, value: float) -> None:
        series = self._scalars.get(entity)
        if series is None:
            series = self._scalars[entity] = _Series(entity)
        series.add(t, frame, (value,))
        if series.full:
            self._flush_scalars(series)

    def _counter_rate(self, name: str, t: float, total: float) -> float | None:
        """Increase per second of a cumulative counter over the last ``RATE_WINDOW_S``.

        ``None`` for the first sample (no interval yet); a counter that goes down (reset)
        starts a new window.
        """
        window = self._counters.setdefault(name, deque())
        if window and (total < window[-1][1] or t <= window[-1][0]):
            window.clear()
        window.append((t, total))
        while len(window) > 2 and t - window[1][0] >= RATE_WINDOW_S:
            window.popleft()
        t0, v0 = window[0]
        return (total - v0) / (t - t0) if t > t0 else None

    def _send_blueprint(self) -> None:
        self._rec.send_blueprint(default_blueprint(self._bounds, self._extra_groups))

    def _log_marker(
        self, entity: str, color: tuple[int, ...], radius_ui: float, label: str | None
    ) -> None:
        """A dot of constant screen size at the body origin, so the vehicle is found at any
        zoom (the 0.24 m airframe is a few pixels in a whole-building view)."""
        self._rec.log(
            entity,
            rr.Points3D(
                [[0.0, 0.0, 0.0]],
                radii=rr.components.Radius.ui_points(radius_ui),
                colors=[color],
                labels=None if label is None else [label],
                show_labels=label is not None,
            ),
            static=True,
        )

    def _log_airframe(self, entity: str, arm_m: float, color: tuple[int, ...]) -> None:
        """An X airframe (two crossed arms) and a red nose on +x, in the body frame (static)."""
        self._rec.log(
            entity,
            rr.Boxes3D(
                centers=[[0, 0, 0], [0, 0, 0], [arm_m * 0.6, 0, 0]],
                half_sizes=[[arm_m, 0.01, 0.01], [arm_m, 0.01, 0.01], [0.03, 0.02, 0.015]],
                quaternions=_yaw_quaternions(np.array([np.pi / 4, -np.pi / 4, 0.0])),
                colors=[color, color, (230, 30, 30, 255)],
                fill_mode=rr.components.FillMode.Solid,
            ),
            static=True,
        )

    def _log_boxes(self, entity: str, boxes: list[Any], fill_mode: Any) -> None:
        if not boxes:
            return
        yaw = np.array([float(getattr(b, "yaw_rad", 0.0) or 0.0) for b in boxes])
        self._rec.log(
            entity,
            rr.Boxes3D(
                centers=np.array([b.center for b in boxes], dtype=float),
                half_sizes=np.array([b.half_extents for b in boxes], dtype=float),
                quaternions=_yaw_quaternions(yaw),
                colors=[KIND_COLORS[solid_kind(b.name)] for b in boxes],
                labels=None if entity == "world/walls" else [b.name for b in boxes],
                show_labels=False,
                fill_mode=fill_mode,
            ),
            static=True,
        )

    def _log_cylinders(self, entity: str, cylinders: list[Any]) -> None:
        if not cylinders:
            return
        self._rec.log(
            entity,
            rr.Cylinders3D(
                centers=np.array([c.center for c in cylinders], dtype=float),
                radii=[float(c.radius) for c in cylinders],
                lengths=[float(c.height) for c in cylinders],
                colors=[KIND_COLORS[solid_kind(c.name)] for c in cylinders],
                labels=[c.name for c in cylinders],
                show_labels=False,
                fill_mode=rr.components.FillMode.Solid,
            ),
            static=True,
        )

    def _log_footprints(self, boxes: list[Any], cylinders: list[Any]) -> None:
        strips = [_box_outline(b) for b in boxes] + [_circle_outline(c) for c in cylinders]
        if not strips:
            return
        colors = [KIND_COLORS[solid_kind(s.name)] for s in [*boxes, *cylinders]]
        self._rec.log(
            "world/map/footprints",
            rr.LineStrips3D(strips, colors=colors, radii=0.015),
            static=True,
        )

    def _log_anchors(self, anchors: Any) -> None:
        positions, labels = _anchor_table(anchors)
        if positions.size == 0:
            return
        self._rec.log(
            "world/anchors",
            rr.Points3D(positions, radii=0.1, colors=ANCHOR_COLOR, labels=labels),
            static=True,
        )


# -- pure helpers (numpy only) -----------------------------------------------------------------

OCCUPANCY_FREE_GREY = 235
OCCUPANCY_OPACITY = 0.98
"""Grey level of a free cell (value 0); occupied (100) is black, values between are a ramp."""


def occupancy_image(
    grid_values: np.ndarray, origin_xy_m: Sequence[float], resolution_m: float
) -> tuple[np.ndarray, tuple[float, float]]:
    """The ROS grid as the RGBA image a rerun ``GridMap`` draws where the cells are.

    A ``GridMap``'s data is an image: row-major, its first row the image's top row, and its
    ``translation`` places the image's *lower-left* corner (rerun 0.41 GridMap docs). A ROS
    grid's row 0 is its lowest y, so the rows are reversed: image row ``r`` is grid row
    ``h - 1 - r`` (of the crop). The grid is cropped to the bounding box of its known cells (an
    all-unknown grid gives a ``(0, 0, 4)`` image); unknown cells are transparent, known ones
    grey from :data:`OCCUPANCY_FREE_GREY` (free) to black (occupied), opaque.

    Returns the ``(h, w, 4)`` uint8 image and the world position (m) of its lower-left corner.
    """
    grid = np.asarray(grid_values, dtype=np.int16)
    origin = (float(origin_xy_m[0]), float(origin_xy_m[1]))
    known = grid >= 0
    rows, cols = np.flatnonzero(known.any(axis=1)), np.flatnonzero(known.any(axis=0))
    if rows.size == 0:
        return np.zeros((0, 0, 4), dtype=np.uint8), origin
    iy0, iy1, ix0, ix1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    crop = grid[iy0:iy1, ix0:ix1][::-1]  # image order: the highest y first
    grey = np.rint(OCCUPANCY_FREE_GREY * (1.0 - np.clip(crop, 0, 100) / 100.0)).astype(np.uint8)
    image = np.empty((*crop.shape, 4), dtype=np.uint8)
    image[..., :3] = grey[..., None]
    image[..., 3] = np.where(crop >= 0, 255, 0)
    res = float(resolution_m)
    return np.ascontiguousarray(image), (origin[0] + ix0 * res, origin[1] + iy0 * res)


def _yaw_quaternions(yaw_rad: np.ndarray) -> np.ndarray:
    """``(N, 4)`` xyzw quaternions for rotations by ``yaw_rad`` (N,) about +z."""
    half = 0.5 * np.asarray(yaw_rad, dtype=float)
    zeros = np.zeros_like(half)
    return np.column_stack((zeros, zeros, np.sin(half), np.cos(half)))


def _lift(xy: np.ndarray, z: float) -> np.ndarray:
    """``(N, 2)`` (or ``(2,)``) plane points to ``(N, 3)`` at height ``z``, float32."""
    xy = np.asarray(xy, dtype=np.float32).reshape(-1, 2)
    return np.column_stack((xy, np.full(len(xy), z, dtype=np.float32)))


def _path_strip(points_m: np.ndarray, color: tuple[int, ...]) -> rr.LineStrips3D:
    pts = np.asarray(points_m, dtype=np.float32).reshape(-1, 3)
    return rr.LineStrips3D([pts], colors=color, radii=0.02)


def _box_outline(box: Any) -> np.ndarray:
    """Closed ``(5, 3)`` outline of a yawed box's footprint at floor level (z = 0.01 m)."""
    hx, hy = float(box.half_extents[0]), float(box.half_extents[1])
    corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy], [hx, hy]])
    yaw = float(getattr(box, "yaw_rad", 0.0) or 0.0)
    c, s = np.cos(yaw), np.sin(yaw)
    xy = corners @ np.array([[c, s], [-s, c]]) + np.asarray(box.center, dtype=float)[:2]
    return np.column_stack((xy, np.full(len(xy), 0.01)))


def _circle_outline(cyl: Any) -> np.ndarray:
    """Closed polygon approximating a cylinder's footprint at floor level (z = 0.01 m)."""
    a = np.linspace(0.0, 2.0 * np.pi, _CIRCLE_SEGMENTS + 1)
    r = float(cyl.radius)
    cx, cy = (float(v) for v in np.asarray(cyl.center, dtype=float)[:2])
    return np.column_stack((cx + r * np.cos(a), cy + r * np.sin(a), np.full(a.size, 0.01)))


def _bounds_xy(boxes: list[Any], cylinders: list[Any]) -> np.ndarray | None:
    """``[[xmin, ymin], [xmax, ymax]]`` over all footprints, m, or ``None`` for an empty world."""
    outlines = [_box_outline(b) for b in boxes] + [_circle_outline(c) for c in cylinders]
    if not outlines:
        return None
    xy = np.concatenate(outlines)[:, :2]
    return np.array([xy.min(axis=0), xy.max(axis=0)])


def _anchor_table(anchors: Any) -> tuple[np.ndarray, list[str]]:
    """Anchor positions ``(K, 3)`` m and their labels from an array or anchor objects."""
    if anchors is None:
        return np.empty((0, 3)), []
    items = list(anchors)
    if not items:
        return np.empty((0, 3)), []
    if all(isinstance(a, Sequence | np.ndarray) for a in items):
        positions = np.asarray(items, dtype=float).reshape(-1, 3)
        return positions, [str(i) for i in range(len(positions))]
    positions = np.array([_anchor_position(a) for a in items], dtype=float).reshape(-1, 3)
    labels = [str(_anchor_id(a, i)) for i, a in enumerate(items)]
    return positions, labels


def _anchor_position(anchor: Any) -> Any:
    for name in ("position_m", "position"):
        if hasattr(anchor, name):
            return getattr(anchor, name)
    raise TypeError(f"anchor {anchor!r} has no position_m or position")


def _anchor_id(anchor: Any, index: int) -> Any:
    for name in ("anchor_id", "id"):
        if hasattr(anchor, name):
            return getattr(anchor, name)
    return index
