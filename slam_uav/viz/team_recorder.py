"""Recording a team run: each vehicle under ``world/uav/<i>`` in its own colour.

Entity paths (beside the world, the map and the metrics of :mod:`slam_uav.viz.recorder`)::

    world/uav/<i>/truth         Transform3D of vehicle i's true pose; ./body, ./marker (static)
    world/uav/<i>/est           Transform3D of its estimate; ./body, ./marker labelled "UAV i"
    world/uav/<i>/truth_path    LineStrips3D, its true path
    world/uav/<i>/est_path      LineStrips3D, its keyframe path
    world/uav/<i>/lidar         Points3D, its latest scan in the world frame (at its estimate)
    world/uav/<i>/nav/path|goal its planner's path and goal
    world/team/messages         LineStrips3D sender -> receiver of the messages delivered since
                                the last pose frame, in the sender's colour
    world/map/occupancy         the merged map (the team's knowledge, evaluation side)

The truth (``truth``, ``truth_path``) is for the viewer only, as in a single run.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from slam_uav.viz.recorder import RerunRecorder, _lift, _path_strip

TEAM_COLORS: tuple[tuple[int, int, int, int], ...] = (
    (60, 140, 255, 255),
    (255, 120, 0, 255),
    (40, 200, 60, 255),
    (220, 40, 200, 255),
    (0, 200, 200, 255),
    (200, 200, 0, 255),
    (140, 80, 255, 255),
    (230, 40, 40, 255),
)
"""Vehicle i's colour (true pose a lighter shade of it)."""


def team_color(i: int, alpha: int = 255) -> tuple[int, int, int, int]:
    r, g, b, _ = TEAM_COLORS[i % len(TEAM_COLORS)]
    return r, g, b, alpha


class TeamRerunRecorder(RerunRecorder):
    """A :class:`RerunRecorder` for ``vehicles`` quadrotors (see the module docstring)."""

    def __init__(self, path, vehicles: int, recording_id: str | None = None) -> None:
        super().__init__(path, recording_id=recording_id, single_vehicle=False)
        self.vehicles = vehicles
        for i in range(vehicles):
            base = f"world/uav/{i}"
            self._log_airframe(f"{base}/truth/body", self._arm_m, team_color(i, 110))
            self._log_airframe(f"{base}/est/body", self._arm_m, team_color(i))
            self._log_marker(f"{base}/truth/marker", team_color(i, 110), 5.0, None)
            self._log_marker(f"{base}/est/marker", team_color(i), 8.0, f"UAV {i}")

    def log_vehicle_poses(
        self,
        t: float,
        frame: int,
        i: int,
        truth: tuple[np.ndarray, np.ndarray],
        est: tuple[np.ndarray, np.ndarray],
    ) -> None:
        """Vehicle i's true and estimated (position (3,) m, quaternion xyzw) in the world."""
        self._stamp(t, frame)
        self._log_pose(f"world/uav/{i}/truth", *truth)
        self._log_pose(f"world/uav/{i}/est", *est)

    def log_vehicle_paths(self, t: float, frame: int, i: int, truth_m, est_m) -> None:
        """Vehicle i's true and keyframe paths, (N, 3) m each (low rate: they grow)."""
        self._stamp(t, frame)
        self._rec.log(f"world/uav/{i}/truth_path", _path_strip(truth_m, team_color(i, 110)))
        if len(est_m):
            self._rec.log(f"world/uav/{i}/est_path", _path_strip(est_m, team_color(i)))

    def log_vehicle_scan(self, t: float, frame: int, i: int, points_world_m: np.ndarray) -> None:
        self._stamp(t, frame)
        pts = np.asarray(points_world_m, dtype=np.float32).reshape(-1, 3)
        self._rec.log(f"world/uav/{i}/lidar", rr.Points3D(pts, radii=0.02, colors=team_color(i)))

    def log_vehicle_nav(self, t: float, frame: int, i: int, path_xy_m, goal_xy_m) -> None:
        self._stamp(t, frame)
        z, base = self._nav_z, f"world/uav/{i}/nav"
        if path_xy_m is None or len(path_xy_m) == 0:
            self._rec.log(f"{base}/path", rr.Clear(recursive=False))
        else:
            self._rec.log(f"{base}/path", _path_strip(_lift(path_xy_m, z), team_color(i)))
        if goal_xy_m is None:
            self._rec.log(f"{base}/goal", rr.Clear(recursive=False))
        else:
            goal = _lift(goal_xy_m, z)
            self._rec.log(f"{base}/goal", rr.Points3D(goal, radii=0.15, colors=team_color(i)))

    def log_messages(self, t: float, frame: int, segments_m: np.ndarray, senders) -> None:
        """Delivered messages as lines (M, 2, 3) m from sender to receiver."""
        self._stamp(t, frame)
        if len(segments_m) == 0:
            self._rec.log("world/team/messages", rr.Clear(recursive=False))
            return
        colors = np.array([team_color(int(s)) for s in senders], dtype=np.uint8)
        strips = np.asarray(segments_m, dtype=np.float32).reshape(-1, 2, 3)
        self._rec.log("world/team/messages", rr.LineStrips3D(strips, colors=colors, radii=0.015))
