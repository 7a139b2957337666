"""One headless mission: the only place that wires sim -> (estimation) -> nav -> controller.

Phases: the vehicle stands on its legs at the start pose, takes off to cruise altitude on the
position controller, then the navigation algorithm steers it until it reports done or the
sim-time limit ends the run. Each physics step the simulator returns the sensor messages that
fell due; the altitude filter runs on IMU + sonar, the controller at its own rate, the
navigation at ``NAV_RATE_HZ``. Ground truth goes to evaluation (collisions, trajectory,
distance) and to the recording under ``world/truth``, nowhere else, with one documented
exception below.

Localisation: until the SLAM stage exists, the ``tour`` navigation (a scripted evaluation
path, not an exploration algorithm) and the controller's horizontal position/velocity use the
true planar state: ``results.json`` says so in ``localisation: "truth"``. Attitude and body
rates for the inner loops come from the true attitude (an AHRS stand-in) and the IMU gyro.
"""

from __future__ import annotations

import math
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from slam_uav import __version__
from slam_uav.config import Config
from slam_uav.errors import UserError
from slam_uav.eval.collisions import CollisionCounter
from slam_uav.eval.slam_metrics import slam_block
from slam_uav.eval.trajectory import TrajectoryLog, path_length_m
from slam_uav.eval.truth_map import clearance_field, min_clearance_along, truth_raster
from slam_uav.io.atomic import atomic_write_text
from slam_uav.io.map_server import write_map
from slam_uav.io.tum import write_tum
from slam_uav.nav.tour import TourFollower
from slam_uav.sim.altitude_filter import AltitudeFilter
from slam_uav.sim.controller import FlightController, FlightState
from slam_uav.sim.rate import RateTimer
from slam_uav.sim.simulator import Simulator, StepOutput
from slam_uav.sim.world_spec import WorldSpec, load_world_spec
from slam_uav.slam.estimator import Estimator
from slam_uav.types import Pose2, PoseEstimate, PositionCommand, Setpoint
from slam_uav.viz.recorder import NullRecorder, RerunRecorder

NAVS = ("tour",)
NAV_RATE_HZ = 20.0
TRAJECTORY_RATE_HZ = 40.0
PATH_DECIMATION = 20  # the recorded path keeps every 20th trajectory sample (2 Hz)


@dataclass
class MissionOutcome:
    """What a finished run measured (truth-based figures are evaluation outputs)."""

    results: dict[str, Any]
    trajectory_gt: TrajectoryLog
    collision_events: list[tuple[float, str]] = field(default_factory=list)
    estimator: Estimator | None = None
    tag_offset_m: np.ndarray | None = None  # UWB tag mount, body frame (for evaluation)


def tour_waypoints(spec: WorldSpec, start_index: int, clearance_m: float = 0.45) -> np.ndarray:
    """The world's tour as flown from a start pose, (N, 2) world xy, m.

    Tours are written from start 0. From another start the vehicle joins the tour at the
    nearest waypoint it can reach in a straight line with ``clearance_m`` (checked on the
    world's geometry: the tour is a scripted path, not an exploration algorithm), flies the
    tour backwards to its beginning and then all of it, so the whole floor is still swept.
    """
    pts = np.array([spec.starts[0].xy, *spec.tour], dtype=float)
    if start_index == 0:
        return pts
    here = np.array(spec.starts[start_index].xy, dtype=float)
    raster = truth_raster(spec)
    field = clearance_field(raster)
    order = np.argsort(np.hypot(*(pts - here).T), kind="stable")
    for i in order:
        if min_clearance_along(raster, np.array([here, pts[i]]), field=field).min() >= clearance_m:
            return np.vstack([here, pts[i::-1], pts[1:]])
    raise UserError(
        f"start {start_index} of world '{spec.name}' sees no tour waypoint in a straight line"
    )


def git_commit() -> str | None:
    """Commit of the source tree this code runs from, if it is a git checkout."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _yaw_of(rotation: np.ndarray) -> float:
    return math.atan2(rotation[1, 0], rotation[0, 0])


class Mission:
    """A configured run; :meth:`run` flies it to the end and returns the outcome."""

    def __init__(
        self,
        spec: WorldSpec,
        nav: str,
        start: int,
        cfg: Config,
        recorder: NullRecorder | None = None,
        progress: Callable[[float, float], None] | None = None,
    ) -> None:
        if nav not in NAVS:
            raise UserError(f"unknown nav '{nav}' (known: {', '.join(NAVS)})")
        spec.check_start(start)
        self.spec, self.nav_name, self.start, self.cfg = spec, nav, start, cfg
        self.recorder = recorder if recorder is not None else NullRecorder()
        self.progress = progress

    def _make_estimator(self, sim: Simulator) -> Estimator:
        """The live estimator, given what the vehicle knows: anchor positions and its mounts."""
        anchors = {a.id: np.asarray(a.position, dtype=float) for a in self.spec.anchors}
        quad = sim.quad
        return Estimator(
            self.cfg, anchors, quad.lidar_offset_m, quad.sonar_offset_m, quad.uwb_tag_offset_m
        )

    def _make_nav(self, sim: Simulator) -> TourFollower:
        m = self.cfg.mission
        return TourFollower(
            tour_waypoints(self.spec, self.start),
            m.cruise_altitude_m,
            m.tour_speed_mps,
            m.waypoint_tolerance_m,
        )

    def _log_static(self, sim: Simulator) -> None:
        self.recorder.log_world(self.spec.solids(), self.spec.anchors)
        self.recorder.set_lidar_mount(sim.quad.lidar_offset_m)

    def run(self) -> MissionOutcome:
        cfg = self.cfg
        wall_start = time.perf_counter()
        with Simulator(self.spec, cfg, self.start, cfg.seed) as sim:
            outcome = self._fly(sim, wall_start)
        return outcome

    def _fly(self, sim: Simulator, wall_start: float) -> MissionOutcome:
        cfg = self.cfg
        g = cfg.physics.gravity_mps2
        hz = cfg.physics.rate_hz
        controller = FlightController(cfg.controller, sim.quad.params, g)
        altitude = AltitudeFilter.from_config(
            cfg, sim.quad.sonar_offset_m, float(sim.state.position_m[2])
        )
        nav = self._make_nav(sim)
        estimator = self._make_estimator(sim) if cfg.slam.enabled else None
        collisions = CollisionCounter(self.spec_floor_links(sim))
        trajectory = TrajectoryLog()
        timers = {
            "control": RateTimer(cfg.controller.rate_hz, hz),
            "nav": RateTimer(NAV_RATE_HZ, hz),
            "traj": RateTimer(TRAJECTORY_RATE_HZ, hz),
            "pose": RateTimer(cfg.recording.pose_rate_hz, hz),
            "scalars": RateTimer(cfg.recording.scalars_rate_hz, hz),
            "path": RateTimer(cfg.recording.path_rate_hz, hz),
            "progress": RateTimer(1.0, hz),
            "grid": (
                RateTimer(cfg.slam.grid_log_rate_hz, hz) if cfg.slam.grid_log_rate_hz > 0 else None
            ),
        }
        rc = cfg.recording
        lidar_timer = RateTimer(rc.lidar_rate_hz, hz) if rc.lidar_rate_hz > 0 else None
        uwb_timer = RateTimer(rc.uwb_rate_hz, hz) if rc.uwb_rate_hz > 0 else None
        dt_ctrl = 1.0 / timers["control"].actual_rate_hz
        dt_imu = 1.0 / cfg.imu.rate_hz
        self._log_static(sim)

        start = self.spec.starts[self.start]
        yaw0 = math.radians(start.yaw_deg)
        cruise = cfg.mission.cruise_altitude_m
        setpoint: Setpoint = PositionCommand(start.x, start.y, cruise, yaw0)
        phase = "takeoff"
        airborne = False
        takeoff_time: float | None = None
        gyro = np.zeros(3)
        max_rotor = 0.0
        saturated_steps = 0
        control_steps = 0
        reason = "timeout"
        completed = False
        max_time = cfg.mission.max_time_s
        frame = 0

        while True:
            out = sim.step()
            k, t = out.step, out.t
            if out.imu is not None:
                gyro = out.imu.angular_rate_rps
                altitude.predict(out.imu.specific_force_mps2, out.rotation, dt_imu)
            if out.altitude is not None:
                altitude.update_sonar(out.altitude.range_m, out.rotation)
            if estimator is not None:
                feed_estimator(estimator, out)
            collisions.update(t, out.contacts, airborne)
            if timers["traj"].due(k):
                trajectory.append(t, out.truth.position_m, out.truth.quaternion_xyzw)

            if timers["nav"].due(k):
                if phase == "takeoff":
                    if (
                        abs(altitude.altitude_m - cruise) < 0.05
                        and abs(altitude.vertical_speed_mps) < 0.1
                    ):
                        phase, airborne, takeoff_time = "navigate", True, t
                    elif t > cfg.mission.takeoff_timeout_s:
                        reason = "takeoff_failed"
                        break
                if phase == "navigate":
                    setpoint = nav.setpoint(self._localise(out, altitude))
                    if nav.done:
                        completed, reason = True, "tour_complete"
                        break

            if timers["control"].due(k):
                truth = out.truth
                state = FlightState(
                    position_m=np.array(
                        [truth.position_m[0], truth.position_m[1], altitude.altitude_m]
                    ),
                    velocity_mps=np.array(
                        [truth.velocity_mps[0], truth.velocity_mps[1], altitude.vertical_speed_mps]
                    ),
                    rotation=out.rotation,
                    body_rate_rps=gyro,
                )
                omega = controller.update(setpoint, state, dt_ctrl)
                sim.command_rotor_speeds(omega)
                control_steps += 1
                saturated_steps += controller.saturated
                max_rotor = max(max_rotor, float(omega.max()))

            frame = self._record(
                out, timers, lidar_timer, uwb_timer, frame, trajectory, sim, altitude, estimator
            )
            if timers["progress"].due(k) and self.progress is not None:
                wall = time.perf_counter() - wall_start
                self.progress(t, t / wall if wall > 0 else 0.0)
            if t >= max_time:
                break

        wall = time.perf_counter() - wall_start
        sim_time = sim.t
        slam, coverage = (None, None)
        if estimator is not None:
            estimator.finish()
            slam, coverage = slam_block(
                estimator,
                trajectory,
                sim.quad.uwb_tag_offset_m,
                truth_raster(self.spec),
                start.xy,
            )
        results: dict[str, Any] = {
            "world": self.spec.name,
            "nav": self.nav_name,
            "start": self.start,
            "seed": cfg.seed,
            "completed": completed,
            "reason": reason,
            "sim_time_s": round(sim_time, 6),
            "distance_m": round(path_length_m(trajectory.xyz), 4),
            "coverage": coverage,
            "collisions": collisions.count,
            "stops": nav.waypoints_reached,
            "ate_rmse_m": None if slam is None else slam["ate_fused_m"],
            "wall_time_s": round(wall, 3),
            "real_time_factor": round(sim_time / wall, 3) if wall > 0 else None,
            "slam": slam,
            "localisation": "truth",
            "takeoff_time_s": None if takeoff_time is None else round(takeoff_time, 4),
            "max_rotor_speed_rads": round(max_rotor, 3),
            "rotor_saturation_fraction": round(saturated_steps / max(control_steps, 1), 6),
            "collision_events": [
                {"t": round(te, 4), "link": name} for te, name in collisions.events
            ],
            "version": __version__,
            "commit": git_commit(),
        }
        return MissionOutcome(
            results, trajectory, collisions.events, estimator, sim.quad.uwb_tag_offset_m
        )

    @staticmethod
    def spec_floor_links(sim: Simulator) -> list[str]:
        return list(sim.world.floor_link_names)

    @staticmethod
    def _localise(out: StepOutput, altitude: AltitudeFilter) -> PoseEstimate:
        """Planar pose for the tour follower: the true one (see the module docstring)."""
        pos = out.truth.position_m
        return PoseEstimate(
            t=out.t,
            pose=Pose2(float(pos[0]), float(pos[1]), _yaw_of(out.rotation)),
            altitude_m=altitude.altitude_m,
        )

    def _record(
        self, out, timers, lidar_timer, uwb_timer, frame, trajectory, sim, altitude, estimator
    ) -> int:
        rec, k, t = self.recorder, out.step, out.t
        if not rec.enabled:
            return frame
        if timers["pose"].due(k):
            frame += 1
            rec.log_truth_pose(t, frame, out.truth.position_m, out.truth.quaternion_xyzw)
            if estimator is not None and estimator.initialised:
                pos, quat = estimated_pose_3d(estimator)
            else:  # nothing estimated yet: the estimated frame carries the truth
                pos, quat = out.truth.position_m, out.truth.quaternion_xyzw
            rec.log_est_pose(t, frame, pos, quat)
        if out.scan is not None and lidar_timer is not None and lidar_timer.due(k):
            rec.log_scan(t, frame, out.scan.points_sensor())
        if out.uwb is not None and out.uwb.ranges and uwb_timer is not None and uwb_timer.due(k):
            anchors = np.array([r.anchor_position_m for r in out.uwb.ranges])
            los = np.array([r.los for r in out.uwb.ranges])
            rec.log_uwb(t, frame, out.uwb_tag_m, anchors, los)
        if timers["scalars"].due(k):
            v = out.truth.velocity_mps
            values = {
                "altitude_m": altitude.altitude_m,
                "altitude_true_m": float(out.truth.position_m[2]),
                "speed_mps": float(math.hypot(v[0], v[1])),
            }
            for i, w in enumerate(sim.quad.rotor_speeds_rads):
                values[f"rotor_speed_{i}_rads"] = float(w)
            if estimator is not None and estimator.innovations_m:
                recent = np.asarray(estimator.innovations_m[-50:])
                values["uwb_innovation_median_m"] = float(np.median(recent))
                values["uwb_innovation_p90_abs_m"] = float(np.percentile(np.abs(recent), 90))
                values["uwb_ranges_rejected_nlos"] = float(estimator.ranges_nlos)
                values["uwb_ranges_rejected_gate"] = float(estimator.ranges_gated)
            rec.log_scalars(t, frame, values)
        if timers["path"].due(k) and len(trajectory) > 1:
            rec.log_truth_path(t, trajectory.xyz[::PATH_DECIMATION], frame)
            if estimator is not None and estimator.initialised:
                record_estimator(rec, t, frame, estimator)
        if (
            estimator is not None
            and estimator.initialised
            and timers["grid"] is not None
            and timers["grid"].due(k)
        ):
            grid = estimator.grid
            rec.log_occupancy(t, frame, grid.values(), grid.origin_xy_m, grid.resolution_m)
        return frame


def feed_estimator(est: Estimator, out: StepOutput) -> None:
    """Hand the estimator this step's sensor messages (never the truth in ``out``)."""
    if out.imu is not None:
        est.on_imu(out.imu)
    if out.altitude is not None:
        est.on_altitude(out.altitude)
    if out.scan is not None:  # before UWB: a range then finds the odometry at its own time
        est.on_scan(out.scan)
    if out.uwb is not None:
        est.on_uwb(out.uwb)


def _yaw_quaternions(yaw: np.ndarray) -> np.ndarray:
    """(N, 4) xyzw quaternions of rotations about z."""
    yaw = np.asarray(yaw, dtype=float)
    q = np.zeros((*yaw.shape, 4))
    q[..., 2] = np.sin(yaw / 2)
    q[..., 3] = np.cos(yaw / 2)
    return q


def estimated_pose_3d(est: Estimator) -> tuple[np.ndarray, np.ndarray]:
    """Estimated body position (x, y, sonar height) and its yaw-only quaternion."""
    pose = est.current_pose()
    return np.array([pose[0], pose[1], est.height_m]), _yaw_quaternions(pose[2])


def record_estimator(rec, t: float, frame: int, est: Estimator) -> None:
    """Keyframe path, loop-closure edges and the 3-sigma position ellipse."""
    poses = est.graph.poses()
    z = est.height_m if np.isfinite(est.height_m) else 0.0
    pts = np.column_stack((poses[:, :2], np.full(len(poses), z)))
    rec.log_est_path(t, pts, frame)
    rec.log_keyframes(t, frame, pts)
    index_of = {int(i): n for n, i in enumerate(est.graph.indices)}
    edges = [
        (pts[index_of[a]], pts[index_of[b]])
        for a, b in est.log.loop_edges
        if a in index_of and b in index_of
    ]
    rec.log_loop_closures(t, frame, np.array(edges).reshape(-1, 2, 3))
    cov = est.estimate().covariance
    if np.all(np.isfinite(cov)):
        rec.log_covariance_ellipse(t, frame, pts[-1], cov[:2, :2])


def write_outputs(outcome: MissionOutcome, out_dir: Path) -> None:
    """results.json, the trajectories and the estimated map, each written atomically."""
    import json

    traj = outcome.trajectory_gt
    write_tum(out_dir / "trajectory_gt.tum", traj.t, traj.xyz, traj.quat_xyzw)
    est = outcome.estimator
    if est is not None and est.initialised and est.graph.num_keyframes:
        poses = est.graph.poses()
        heights = np.array([est.keyframe_height(int(i)) for i in est.graph.indices])
        xyz = np.column_stack((poses[:, :2], heights))
        write_tum(
            out_dir / "trajectory_est.tum", est.graph.times(), xyz, _yaw_quaternions(poses[:, 2])
        )
        grid = est.grid
        write_map(out_dir, grid.values(), grid.origin_xy_m, grid.resolution_m)
    atomic_write_text(out_dir / "results.json", json.dumps(outcome.results, indent=2) + "\n")


def prepare_output_dir(out_dir: Path) -> None:
    """Create the output directory and prove it is writable, before any work is done."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / ".write_probe"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise UserError(f"output directory {out_dir} is not writable: {exc.strerror}") from None


def run_mission(
    world: str,
    nav: str,
    start: int,
    cfg: Config,
    out_dir: Path,
    rrd_path: Path | None,
    progress: Callable[[float, float], None] | None = None,
) -> MissionOutcome:
    """Validate inputs, fly one mission, write its outputs into ``out_dir``."""
    spec = load_world_spec(world)
    mission = Mission(spec, nav, start, cfg, progress=progress)  # validates before any write
    prepare_output_dir(out_dir)
    if rrd_path is not None:
        prepare_output_dir(rrd_path.parent)
        mission.recorder = RerunRecorder(
            rrd_path, recording_id=f"{spec.name}-{nav}-{start}-{cfg.seed}"
        )
    with mission.recorder:
        outcome = mission.run()
    write_outputs(outcome, out_dir)
    return outcome
