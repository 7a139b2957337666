"""Recording as a hook the mission's loop calls after each step (and at its end).

The hook sends to the recorder (:mod:`slam_uav.viz.recorder`; a ``NullRecorder`` when no .rrd
is written) at the rates of the ``recording`` config section: the true and estimated poses, the
scans and UWB ranges, scalars, the paths, keyframes, loop closures and covariance, the
planner's visuals, the coverage the evaluator measured and the occupancy grid. The truth goes
to the recording under ``world/truth`` only (evaluation).

:class:`ProgressHook` reports to a progress callback once per simulated second: a
:class:`MissionStatus` (sim time, real-time factor, coverage, the vehicles' state).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from slam_uav.config import Config
from slam_uav.mission.evaluation import CoverageEvaluator, VehicleEvaluation
from slam_uav.mission.schedule import Schedule
from slam_uav.mission.vehicle import Vehicle
from slam_uav.sim.simulator import StepOutput
from slam_uav.slam.estimator import Estimator
from slam_uav.slam.health import STATES
from slam_uav.viz.recorder import NullRecorder
from slam_uav.world.world_spec import WorldSpec

PATH_DECIMATION = 20  # the recorded path keeps every 20th trajectory sample (2 Hz)


def recording_schedule(cfg: Config) -> Schedule:
    """The recording streams' rates (0: stream off)."""
    rc = cfg.recording
    return Schedule(
        cfg.physics.rate_hz,
        {
            "pose": rc.pose_rate_hz,
            "scalars": rc.scalars_rate_hz,
            "path": rc.path_rate_hz,
            "lidar": rc.lidar_rate_hz,
            "uwb": rc.uwb_rate_hz,
            "grid": cfg.slam.grid_log_rate_hz,
        },
    )


class RecordingHook:
    """Logs one vehicle's run to ``recorder``; :meth:`after_step` each step."""

    def __init__(self, recorder: NullRecorder, schedule: Schedule) -> None:
        self.recorder = recorder
        self.schedule = schedule
        self.frame = 0  # the recording's frame counter, one per pose sample
        self._coverage_logged_t: float | None = None

    def start(self, spec: WorldSpec, lidar_offset_m: np.ndarray) -> None:
        self.recorder.log_world(spec.solids(), spec.anchors)
        self.recorder.set_lidar_mount(lidar_offset_m)

    def after_step(self, out: StepOutput, vehicle: Vehicle, evaluation: VehicleEvaluation):
        if not self.recorder.enabled:
            return
        self.log_coverage(evaluation)
        due = self.schedule.due
        k = out.step
        if due("pose", k):
            self.frame += 1
            self._log_poses(out, vehicle.estimator)
        self._log_sensors(out)
        if due("scalars", k):
            self._log_scalars(out, vehicle)
        est = vehicle.estimator
        live = est is not None and est.initialised
        if due("path", k) and len(evaluation.trajectory) > 1:
            xyz = evaluation.trajectory.xyz[::PATH_DECIMATION]
            self.recorder.log_truth_path(out.t, xyz, self.frame)
            if live:
                record_estimator(self.recorder, out.t, self.frame, est)
        if live and due("grid", k):
            grid = est.grid
            self.recorder.log_occupancy(
                out.t, self.frame, grid.values(), grid.origin_xy_m, grid.resolution_m
            )
        if due("path", k):
            vis = vehicle.planner.visuals()
            self.recorder.log_nav(out.t, self.frame, vis.frontiers_xy, vis.path_xy, vis.goal_xy)

    def log_coverage(self, evaluation: VehicleEvaluation) -> None:
        """The evaluator's newest coverage measurement, once."""
        latest = evaluation.latest
        if not self.recorder.enabled or latest is None or latest[0] == self._coverage_logged_t:
            return
        self._coverage_logged_t = latest[0]
        self.recorder.log_scalars(latest[0], self.frame, {"coverage": latest[1]})

    def _log_poses(self, out: StepOutput, est: Estimator | None) -> None:
        rec, t, truth = self.recorder, out.t, out.truth
        rec.log_truth_pose(t, self.frame, truth.position_m, truth.quaternion_xyzw)
        if est is not None and est.initialised:
            pos, quat = estimated_pose_3d(est)
        else:  # nothing estimated yet: the estimated frame carries the truth
            pos, quat = truth.position_m, truth.quaternion_xyzw
        rec.log_est_pose(t, self.frame, pos, quat)

    def _log_sensors(self, out: StepOutput) -> None:
        rec, due, k = self.recorder, self.schedule.due, out.step
        if out.scan is not None and due("lidar", k):
            rec.log_scan(out.scan.t, self.frame, out.scan.points_sensor())  # when it was taken
        if out.uwb is not None and out.uwb.ranges and due("uwb", k):
            anchors = np.array([r.anchor_position_m for r in out.uwb.ranges])
            los = np.array([r.los for r in out.uwb.ranges])
            rec.log_uwb(out.t, self.frame, out.uwb_tag_m, anchors, los)

    def _log_scalars(self, out: StepOutput, vehicle: Vehicle) -> None:
        v = out.truth.velocity_mps
        values = {
            "altitude_m": vehicle.altitude.altitude_m,
            "altitude_true_m": float(out.truth.position_m[2]),
            "speed_mps": float(math.hypot(v[0], v[1])),
        }
        for i, w in enumerate(vehicle.sim.quad.rotor_speeds_rads):
            values[f"rotor_speed_{i}_rads"] = float(w)
        if vehicle.failsafe is not None:
            values["health_state"] = float(STATES.index(vehicle.failsafe.monitor.state))
        if vehicle.estimator is not None and vehicle.estimator.relocalise_state is not None:
            values["health_relocalise_state"] = vehicle.estimator.relocalise_state
        ranges = vehicle.estimator.range_stats() if vehicle.estimator is not None else None
        if ranges is not None and ranges.innovations_m:
            recent = np.asarray(ranges.innovations_m[-50:])
            values["uwb_innovation_median_m"] = float(np.median(recent))
            values["uwb_innovation_p90_abs_m"] = float(np.percentile(np.abs(recent), 90))
            values["uwb_ranges_rejected_nlos"] = float(ranges.rejected_nlos)
            values["uwb_ranges_rejected_gate"] = float(ranges.rejected_gate)
        self.recorder.log_scalars(out.t, self.frame, values)


@dataclass(frozen=True, slots=True)
class MissionStatus:
    """What the progress callback sees, once per simulated second."""

    t_s: float  #: sim time, s
    real_time_factor: float  #: sim seconds per wall-clock second so far
    #: the evaluator's latest coverage (0..1) of the vehicle's map (a team's: the merged map),
    #: None before the first measurement (no aligned map yet)
    coverage: float | None
    #: the vehicles' phase and planner state, e.g. ``navigating, 3 stops`` or ``done: explored``
    state: str


ProgressCallback = Callable[[MissionStatus], None]
"""``progress(status)``: a mission's progress report (:class:`MissionStatus`)."""


class ProgressHook:
    """Calls ``progress(MissionStatus)`` once per simulated second.

    ``vehicles`` are read for their phase and planner state, ``coverage`` (the evaluator whose
    series holds the own or merged map's coverage) for its latest measurement."""

    def __init__(
        self,
        progress: ProgressCallback | None,
        physics_hz: float,
        wall_start: float,
        vehicles: Sequence[Vehicle] = (),
        coverage: CoverageEvaluator | None = None,
    ) -> None:
        self._progress = progress
        self._schedule = Schedule(physics_hz, {"progress": 1.0})
        self._wall_start = wall_start
        self._vehicles = vehicles
        self._coverage = coverage

    def after_step(self, out: StepOutput, clock: Callable[[], float]) -> None:
        if self._progress is None or not self._schedule.due("progress", out.step):
            return
        wall = clock() - self._wall_start
        series = self._coverage.series if self._coverage is not None else []
        self._progress(
            MissionStatus(
                t_s=out.t,
                real_time_factor=out.t / wall if wall > 0 else 0.0,
                coverage=series[-1][1] if series else None,
                state=vehicles_state(self._vehicles),
            )
        )


def vehicles_state(vehicles: Sequence[Vehicle]) -> str:
    """The vehicles' phase (``takeoff``, ``navigating``, ``done: REASON``; a team's counted,
    e.g. ``2 navigating, 1 takeoff``) and, once airborne, the planners' stops (destinations
    reached, summed over the team)."""
    if not vehicles:
        return ""
    phases = [vehicle_phase(v) for v in vehicles]
    if len(phases) == 1:
        text = phases[0]
    else:
        text = ", ".join(f"{n} {p}" for p, n in Counter(phases).items())
    if any(v.airborne for v in vehicles):
        stops = sum(int(v.planner.stops) for v in vehicles)
        text += f", {stops} stop" + ("" if stops == 1 else "s")
    return text


def vehicle_phase(vehicle: Vehicle) -> str:
    """``takeoff``, ``navigating`` or ``done: REASON`` (the planner's or take-off's end)."""
    if vehicle.end_reason is not None:
        return f"done: {vehicle.end_reason}"
    return "navigating" if vehicle.airborne else "takeoff"


def yaw_quaternions(yaw: np.ndarray) -> np.ndarray:
    """(N, 4) xyzw quaternions of rotations about z."""
    yaw = np.asarray(yaw, dtype=float)
    q = np.zeros((*yaw.shape, 4))
    q[..., 2] = np.sin(yaw / 2)
    q[..., 3] = np.cos(yaw / 2)
    return q


def estimated_pose_3d(est: Estimator) -> tuple[np.ndarray, np.ndarray]:
    """Estimated body position (x, y, sonar height) and its yaw-only quaternion."""
    pose = est.current_pose()
    return np.array([pose[0], pose[1], est.height_m]), yaw_quaternions(pose[2])


def record_estimator(rec, t: float, frame: int, est: Estimator) -> None:
    """Keyframe path, loop-closure edges and the 3-sigma position ellipse."""
    keyframes = est.trajectory()
    poses = keyframes.poses
    z = est.height_m if np.isfinite(est.height_m) else 0.0
    pts = np.column_stack((poses[:, :2], np.full(len(poses), z)))
    rec.log_est_path(t, pts, frame)
    rec.log_keyframes(t, frame, pts)
    index_of = {int(i): n for n, i in enumerate(keyframes.indices)}
    edges = [
        (pts[index_of[a]], pts[index_of[b]])
        for a, b in est.loop_edges()
        if a in index_of and b in index_of
    ]
    rec.log_loop_closures(t, frame, np.array(edges).reshape(-1, 2, 3))
    cov = est.estimate().covariance
    if np.all(np.isfinite(cov)):
        rec.log_covariance_ellipse(t, frame, pts[-1], cov[:2, :2])
