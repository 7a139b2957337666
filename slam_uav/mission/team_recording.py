"""Recording a team run (the hook :class:`~slam_uav.mission.team_mission.TeamMission` calls).

At the ``recording`` section's rates: every vehicle's true and estimated pose (the estimated
frame carries the truth until the vehicle is aligned, as in a single run), its scan at its
pose, its paths and its planner's path and goal, the messages delivered since the last pose
frame as lines from sender to receiver, the merged map, and the team's coverage and smallest
separation. Entity paths: :mod:`slam_uav.viz.team_recorder`. The truth is drawn only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from slam_uav.mission.recording import PATH_DECIMATION, estimated_pose_3d
from slam_uav.mission.schedule import Schedule
from slam_uav.mission.team_evaluation import TeamEvaluation
from slam_uav.mission.vehicle import Vehicle
from slam_uav.sim.radio import Delivery
from slam_uav.sim.simulator import StepOutput
from slam_uav.viz.recorder import NullRecorder
from slam_uav.world.world_spec import WorldSpec


class TeamRecordingHook:
    """Logs a team run to ``recorder`` (a ``TeamRerunRecorder``, or a NullRecorder)."""

    def __init__(
        self, recorder: NullRecorder, schedule: Schedule, lidar_offset_m: np.ndarray
    ) -> None:
        self.recorder = recorder
        self.schedule = schedule
        self.frame = 0
        self._lidar_offset = np.asarray(lidar_offset_m, dtype=float)
        self._segments: list[np.ndarray] = []
        self._senders: list[int] = []

    def start(self, spec: WorldSpec) -> None:
        self.recorder.log_world(spec.solids(), spec.anchors)

    def note_deliveries(self, deliveries: Sequence[Delivery], outs: Sequence[StepOutput]) -> None:
        """The messages delivered now, drawn from the sender's to the receiver's position."""
        if not self.recorder.enabled:
            return
        for d in deliveries:
            a, b = outs[d.src].truth.position_m, outs[d.dst].truth.position_m
            self._segments.append(np.stack((a, b)))
            self._senders.append(d.src)

    def after_step(
        self,
        outs: Sequence[StepOutput],
        vehicles: Sequence[Vehicle],
        evaluations: Sequence,
        team: TeamEvaluation,
    ) -> None:
        rec = self.recorder
        if not rec.enabled:
            return
        due, k, t = self.schedule.due, outs[0].step, outs[0].t
        if due("pose", k):
            self.frame += 1
            for i, (out, vehicle) in enumerate(zip(outs, vehicles, strict=True)):
                rec.log_vehicle_poses(t, self.frame, i, _truth(out), _estimate(out, vehicle))
            rec.log_messages(
                t, self.frame, np.array(self._segments).reshape(-1, 2, 3), self._senders
            )
            self._segments, self._senders = [], []
        for i, (out, vehicle) in enumerate(zip(outs, vehicles, strict=True)):
            if out.scan is not None and due("lidar", k):
                rec.log_vehicle_scan(out.scan.t, self.frame, i, self._scan_world(out, vehicle))
        if due("path", k):
            self._log_paths(t, vehicles, evaluations)
        if due("grid", k) and len(team.merged):
            g = team.merged.grid
            rec.log_occupancy(t, self.frame, g.values(), g.origin_xy_m, g.resolution_m)
        if due("scalars", k):
            values = {"coverage": team.last}
            if np.isfinite(team.min_separation_m):
                values["min_separation_m"] = team.min_separation_m
            rec.log_scalars(t, self.frame, values)

    def finish(self, t: float, team: TeamEvaluation) -> None:
        """The merged map the run writes (at the final poses) and the last coverage."""
        if not self.recorder.enabled or not len(team.merged):
            return
        g = team.merged.grid
        self.recorder.log_occupancy(t, self.frame, g.values(), g.origin_xy_m, g.resolution_m)
        self.recorder.log_scalars(t, self.frame, {"coverage": team.last})

    def _log_paths(self, t: float, vehicles: Sequence[Vehicle], evaluations: Sequence) -> None:
        for i, (vehicle, evaluation) in enumerate(zip(vehicles, evaluations, strict=True)):
            truth = evaluation.trajectory.xyz[::PATH_DECIMATION]
            est = vehicle.estimator
            est_pts = np.zeros((0, 3))
            if est is not None and est.initialised:
                poses = est.trajectory().poses
                est_pts = np.column_stack((poses[:, :2], np.full(len(poses), est.height_m)))
            if len(truth) > 1:
                self.recorder.log_vehicle_paths(t, self.frame, i, truth, est_pts)
            vis = vehicle.planner.visuals()
            self.recorder.log_vehicle_nav(t, self.frame, i, vis.path_xy, vis.goal_xy)

    def _scan_world(self, out: StepOutput, vehicle: Vehicle) -> np.ndarray:
        """The scan's returns in the world, at the vehicle's (drawn) pose, levelled."""
        pos, quat = _estimate(out, vehicle)
        yaw = 2.0 * np.arctan2(quat[2], quat[3])
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        pts = out.scan.points_sensor() + self._lidar_offset
        return pts @ rot.T + pos


def _truth(out: StepOutput) -> tuple[np.ndarray, np.ndarray]:
    return out.truth.position_m, out.truth.quaternion_xyzw


def _estimate(out: StepOutput, vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    est = vehicle.estimator
    if est is not None and est.initialised:
        return estimated_pose_3d(est)
    return out.truth.position_m, out.truth.quaternion_xyzw
