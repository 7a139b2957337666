"""One headless mission: the only place that wires sim -> estimation -> nav -> controller.

Phases: the vehicle stands on its legs at the start pose, takes off to cruise altitude on the
position controller, then the navigation algorithm steers it until it reports done, the
evaluator finds the map complete, or the sim-time limit ends the run. Each physics step the
simulator returns the sensor messages that fell due; the altitude filter runs on IMU + sonar,
the controller at its own rate, the navigation at ``NAV_RATE_HZ``. Ground truth goes to
evaluation (collisions, trajectory, distance, coverage) and to the recording under
``world/truth``, nowhere else, with the documented exceptions below.

Localisation (``results.json`` says which in ``localisation``):

* The planners (``wall``, ``explore``, ``target``) fly on the estimate: they see the
  estimator's pose, grid and the latest scan in its map frame, and the controller's
  horizontal position, velocity and heading come from the estimator
  (:meth:`~slam_uav.slam.estimator.Estimator.flight_estimate`). ``"estimate"``.
* The ``tour`` (a scripted evaluation path for the SLAM benchmark, not an exploration
  algorithm) flies on the true planar state: ``"truth"``.
* In both, roll/pitch and body rates for the inner attitude loops come from the true
  attitude (an AHRS stand-in) and the IMU gyro; with the estimate, the heading is replaced by
  the estimated one.

Completion: with a planner, ``completed`` is the evaluator's verdict on the map the run
writes: its coverage of the reachable free area (from the ground-truth raster the planners
never see) is at least ``coverage_complete``, whatever ended the run; ``reason`` says what did
(a planner's ``explored`` on a map below the threshold is ``completed: false``). Every
``coverage_period_s`` the evaluator measures the live map and ends the run (``coverage``)
once it reaches the threshold; a live map that does is first settled (rebuilt from the
keyframe scans at the smoothed poses,
:meth:`~slam_uav.slam.estimator.Estimator.settle_map`) and judged again, so the verdict holds
for the map the run writes. A map never aligned with the world (the estimator's
``map_frame`` is ``odometry``) cannot be judged: its coverage is null, not completed. The tour
completes when its last waypoint is reached.
"""

from __future__ import annotations

import functools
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
from slam_uav.eval.map_quality import coverage as map_coverage
from slam_uav.eval.slam_metrics import slam_block
from slam_uav.eval.trajectory import TrajectoryLog, path_length_m
from slam_uav.io.atomic import atomic_write_text
from slam_uav.io.map_server import write_map
from slam_uav.io.tum import write_tum
from slam_uav.nav import registry
from slam_uav.nav.base import NavInput, Planner, ScanView, transform_xy
from slam_uav.nav.safety import SafetyLayer
from slam_uav.nav.tour import TourFollower
from slam_uav.sim.altitude_filter import AltitudeFilter
from slam_uav.sim.controller import FlightController, FlightState
from slam_uav.sim.rate import RateTimer
from slam_uav.sim.simulator import Simulator, StepOutput
from slam_uav.slam.estimator import Estimator
from slam_uav.types import Pose2, PoseEstimate, PositionCommand, Setpoint, VelocityCommand
from slam_uav.viz.recorder import NullRecorder, RerunRecorder
from slam_uav.world.truth_map import (
    clearance_field,
    min_clearance_along,
    reachable_free,
    truth_raster,
)
from slam_uav.world.world_source import resolve_world
from slam_uav.world.world_spec import WorldSpec

PLANNERS = ("wall", "explore", "target")  # the built-ins; more: nav.registry
NAVS = ("tour", *PLANNERS)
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


@functools.cache
def git_commit() -> str | None:
    """Commit of the source tree this code runs from, if it is a git checkout, with
    ``+dirty`` when tracked files differ from it. Cached: the first call of a process fixes it
    (call it before long work so that later commits do not relabel what ran)."""

    def git(*args: str) -> str:
        out = subprocess.run(
            ["git", *args],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
        return out.stdout.strip()

    try:
        commit = git("rev-parse", "--short", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return None
    if not commit:
        return None
    return commit + ("+dirty" if dirty else "")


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
        # ``nav``: "tour" or a planner (a registered name or package.module:Class)
        self.planner_cls = None if nav == "tour" else registry.resolve(nav)
        registry.check_sections(cfg.nav, self.planner_cls)
        if self.planner_cls is not None:
            cfg.nav.section(self.planner_cls.name, self.planner_cls.config_type)  # validates
            if not cfg.slam.enabled:
                raise UserError(
                    f"nav '{nav}' flies on the SLAM estimate: slam.enabled must be true"
                )
        spec.check_start(start)
        if nav == "tour":
            spec.check_tour()
        git_commit()  # fixed now: what this run's results will name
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

    def _make_nav(self, sim: Simulator) -> TourFollower | Planner:
        m = self.cfg.mission
        if self.planner_cls is not None:
            label = f"planner '{self.nav_name}'"
            return registry.build(self.planner_cls, self.cfg.nav, m.cruise_altitude_m, label)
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
        hz = cfg.physics.rate_hz
        controller = FlightController(cfg.controller, sim.quad.params, cfg.physics.gravity_mps2)
        altitude = AltitudeFilter.from_config(
            cfg, sim.quad.sonar_offset_m, float(sim.state.position_m[2])
        )
        nav = self._make_nav(sim)
        planner = None if isinstance(nav, TourFollower) else nav
        safety = SafetyLayer(cfg.nav.safety)
        estimator = self._make_estimator(sim) if cfg.slam.enabled else None
        on_estimate = planner is not None
        collisions = CollisionCounter(self.spec_floor_links(sim))
        trajectory = TrajectoryLog()
        evaluator = CoverageEvaluator(self.spec, self.start)
        timers = {
            "control": RateTimer(cfg.controller.rate_hz, hz),
            "nav": RateTimer(NAV_RATE_HZ, hz),
            "traj": RateTimer(TRAJECTORY_RATE_HZ, hz),
            "pose": RateTimer(cfg.recording.pose_rate_hz, hz),
            "scalars": RateTimer(cfg.recording.scalars_rate_hz, hz),
            "path": RateTimer(cfg.recording.path_rate_hz, hz),
            "progress": RateTimer(1.0, hz),
            "coverage": RateTimer(1.0 / cfg.mission.coverage_period_s, hz),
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
        lidar_xy = np.asarray(sim.quad.lidar_offset_m, dtype=float)[:2]

        start = self.spec.starts[self.start]
        cruise = cfg.mission.cruise_altitude_m
        setpoint: Setpoint | None = (
            None
            if on_estimate
            else PositionCommand(start.x, start.y, cruise, math.radians(start.yaw_deg))
        )
        phase = "takeoff"
        airborne = False
        takeoff_time: float | None = None
        gyro = np.zeros(3)
        max_rotor = 0.0
        saturated_steps = 0
        control_steps = 0
        reason = "timeout"
        completed = False
        max_time = cfg.mission.time_limit_for(self.spec.name)
        frame = 0
        frame_version = 0
        last_scan = None
        stops_seen = 0
        stop_events: list[dict[str, float]] = []

        while True:
            out = sim.step()
            k, t = out.step, out.t
            if out.imu is not None:
                gyro = out.imu.angular_rate_rps
                altitude.predict(out.imu.specific_force_mps2, out.rotation, dt_imu)
            if out.altitude is not None:
                altitude.update_sonar(out.altitude.range_m, out.rotation)
            if out.scan is not None:
                last_scan = out.scan
            if estimator is not None:
                feed_estimator(estimator, out)
                if estimator.map_frame_version != frame_version:
                    frame_version = estimator.map_frame_version
                    moved = estimator.map_from_previous_frame
                    if planner is not None:
                        planner.reframe(moved)
                    if on_estimate:
                        controller.reframe(float(moved[2]))
                        if setpoint is not None:
                            setpoint = reframe_setpoint(setpoint, moved)
            collisions.update(t, out.contacts, airborne)
            if timers["traj"].due(k):
                trajectory.append(t, out.truth.position_m, out.truth.quaternion_xyzw)
            if timers["coverage"].due(k) and estimator is not None and estimator.initialised:
                cov = evaluator.measure(t, estimator.grid)
                if planner is not None and cov >= cfg.mission.coverage_complete:
                    # judge the map the run would write (rebuilt at the smoothed poses)
                    estimator.settle_map()
                    cov = evaluator.measure(t, estimator.grid, replace_last=True)
                if self.recorder.enabled:
                    self.recorder.log_scalars(t, frame, {"coverage": float(cov)})
                if planner is not None and cov >= cfg.mission.coverage_complete:
                    reason = "coverage"
                    break

            ready = estimator is not None and estimator.has_odometry
            if on_estimate and setpoint is None and ready:
                here = estimator.flight_estimate()  # hold where the take-off begins
                setpoint = PositionCommand(
                    float(here.xy_m[0]), float(here.xy_m[1]), cruise, here.yaw_rad
                )
            if timers["nav"].due(k) and setpoint is not None:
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
                    if planner is not None:
                        assert estimator is not None
                        inp = nav_input(estimator, last_scan, lidar_xy)
                        cmd = planner.step(inp)
                        setpoint = safety.filter(cmd, inp.pose, inp.scan, inp.grid)
                        if planner.stops != stops_seen:
                            stops_seen = planner.stops
                            stop_events.append(
                                {
                                    "t": round(t, 3),
                                    "distance_m": round(path_length_m(trajectory.xyz), 3),
                                    "coverage": evaluator.last,
                                }
                            )
                        if planner.done:
                            reason = planner.done_reason or "done"
                            break
                    else:
                        setpoint = nav.setpoint(self._localise(out, altitude))
                        if nav.done:
                            completed, reason = True, "tour_complete"
                            break

            if timers["control"].due(k) and setpoint is not None:
                state = self._flight_state(out, altitude, gyro, estimator if on_estimate else None)
                omega = controller.update(setpoint, state, dt_ctrl)
                sim.command_rotor_speeds(omega)
                control_steps += 1
                saturated_steps += controller.saturated
                max_rotor = max(max_rotor, float(omega.max()))

            frame = self._record(
                out, timers, lidar_timer, uwb_timer, frame, trajectory, sim, altitude, estimator
            )
            if planner is not None and self.recorder.enabled and timers["path"].due(k):
                vis = planner.visuals()
                self.recorder.log_nav(t, frame, vis.frontiers_xy, vis.path_xy, vis.goal_xy)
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
                evaluator.raster,
                start.xy,
            )
            if estimator.initialised:
                measured_now = evaluator.series and evaluator.series[-1][0] >= sim_time
                written = (
                    evaluator.judge(estimator.grid)
                    if measured_now
                    else evaluator.measure(sim_time, estimator.grid)
                )
                if planner is not None:  # the tour completes at its last waypoint
                    completed = written >= cfg.mission.coverage_complete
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
            "stops": planner.stops if planner is not None else nav.waypoints_reached,
            "ate_rmse_m": None if slam is None else slam["ate_fused_m"],
            "wall_time_s": round(wall, 3),
            "real_time_factor": round(sim_time / wall, 3) if wall > 0 else None,
            "slam": slam,
            "localisation": "estimate" if on_estimate else "truth",
            "time_limit_s": max_time,
            "coverage_series": evaluator.series,
            "stop_events": stop_events,
            "nav_stats": nav_stats(planner, safety, f"planner '{self.nav_name}'"),
            "map_frame": None if estimator is None else estimator.map_frame,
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
    def _flight_state(
        out: StepOutput, altitude: AltitudeFilter, gyro: np.ndarray, estimator: Estimator | None
    ) -> FlightState:
        """What the controller sees: the estimate's horizontal state when ``estimator`` is
        given (planners), the truth's otherwise (tour); see the module docstring."""
        if estimator is None:
            truth = out.truth
            return FlightState(
                position_m=np.array(
                    [truth.position_m[0], truth.position_m[1], altitude.altitude_m]
                ),
                velocity_mps=np.array(
                    [truth.velocity_mps[0], truth.velocity_mps[1], altitude.vertical_speed_mps]
                ),
                rotation=out.rotation,
                body_rate_rps=gyro,
            )
        here = estimator.flight_estimate()
        xy, yaw, vxy = here.xy_m, here.yaw_rad, here.velocity_mps
        # the AHRS stand-in's roll/pitch, turned to the estimated heading
        turn = yaw - _yaw_of(out.rotation)
        c, s = math.cos(turn), math.sin(turn)
        rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ out.rotation
        return FlightState(
            position_m=np.array([xy[0], xy[1], altitude.altitude_m]),
            velocity_mps=np.array([vxy[0], vxy[1], altitude.vertical_speed_mps]),
            rotation=rotation,
            body_rate_rps=gyro,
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
            rec.log_scan(out.scan.t, frame, out.scan.points_sensor())  # when it was taken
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
            ranges = estimator.range_stats() if estimator is not None else None
            if ranges is not None and ranges.innovations_m:
                recent = np.asarray(ranges.innovations_m[-50:])
                values["uwb_innovation_median_m"] = float(np.median(recent))
                values["uwb_innovation_p90_abs_m"] = float(np.percentile(np.abs(recent), 90))
                values["uwb_ranges_rejected_nlos"] = float(ranges.rejected_nlos)
                values["uwb_ranges_rejected_gate"] = float(ranges.rejected_gate)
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


class CoverageEvaluator:
    """The evaluator's view of the map: coverage of the reachable free space over time.

    Uses the world's ground-truth raster (evaluation only: nothing here reaches a planner).
    """

    def __init__(self, spec: WorldSpec, start_index: int) -> None:
        self.raster = truth_raster(spec)
        self._start_xy = spec.starts[start_index].xy
        self._reachable = reachable_free(self.raster, self._start_xy)
        self.series: list[list[float]] = []
        self.last: float = 0.0

    def measure(self, t: float, grid, replace_last: bool = False) -> float:
        """Coverage (0..1) of the estimated ``grid`` now; appended to :attr:`series` (or
        replacing its last entry, a measurement of the same moment before the map settled)."""
        cov = self.judge(grid)
        self.last = round(float(cov), 5)
        if replace_last and self.series:
            self.series.pop()
        self.series.append([round(t, 3), self.last])
        return cov

    def judge(self, grid) -> float:
        """Coverage (0..1) of the reachable free area that ``grid`` (world frame) knows free."""
        return map_coverage(
            grid.values(),
            grid.origin_xy_m,
            grid.resolution_m,
            self.raster,
            self._start_xy,
            reachable=self._reachable,
        )


def nav_input(est: Estimator, scan, lidar_offset_xy: np.ndarray) -> NavInput:
    """What a planner may know now: the estimator's outputs and the latest scan (map frame)."""
    e = est.estimate()
    return NavInput(
        t=e.t,
        pose=e.pose,
        covariance=e.covariance,
        altitude_m=e.altitude_m,
        scan=None if scan is None else ScanView.from_scan(scan, lidar_offset_xy),
        grid=est.grid,
        frame_settled=est.map_frame_settled,
    )


def reframe_setpoint(sp: Setpoint, old_in_new: np.ndarray) -> Setpoint:
    """A setpoint of the old map frame, expressed in the new one."""
    if isinstance(sp, PositionCommand):
        xy = transform_xy(old_in_new, np.array([sp.x_m, sp.y_m]))[0]
        yaw = None if sp.yaw_rad is None else sp.yaw_rad + float(old_in_new[2])
        return PositionCommand(float(xy[0]), float(xy[1]), sp.altitude_m, yaw)
    if sp.frame == "world":
        c, s = math.cos(old_in_new[2]), math.sin(old_in_new[2])
        vx, vy = c * sp.vx_mps - s * sp.vy_mps, s * sp.vx_mps + c * sp.vy_mps
        return VelocityCommand(vx, vy, sp.altitude_m, sp.yaw_rate_rps, sp.frame)
    return sp


def nav_stats(
    planner: Planner | None, safety: SafetyLayer, label: str = "planner"
) -> dict[str, Any] | None:
    """Safety-layer counters and the planner's own (:meth:`Planner.stats`) for results.json."""
    if planner is None:
        return None
    stats: dict[str, Any] = {
        "safety_interventions": safety.interventions,
        "min_obstacle_distance_m": (
            round(safety.min_obstacle_m, 4) if math.isfinite(safety.min_obstacle_m) else None
        ),
    }
    own = registry.check_stats(planner.stats(), label)
    taken = sorted(stats.keys() & own.keys())
    if taken:
        raise UserError(f"{label}: stats() names the safety layer's {', '.join(taken)}")
    stats.update(own)
    return stats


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


def write_outputs(outcome: MissionOutcome, out_dir: Path) -> None:
    """results.json, the trajectories and the estimated map, each written atomically."""
    import json

    traj = outcome.trajectory_gt
    write_tum(out_dir / "trajectory_gt.tum", traj.t, traj.xyz, traj.quat_xyzw)
    est = outcome.estimator
    keyframes = est.trajectory() if est is not None else None
    if keyframes is not None and len(keyframes):  # the map's frame (results: map_frame)
        poses = keyframes.poses
        xyz = np.column_stack((poses[:, :2], keyframes.heights_m))
        write_tum(
            out_dir / "trajectory_est.tum", keyframes.times_s, xyz, _yaw_quaternions(poses[:, 2])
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
    world: str | Path | WorldSpec,
    nav: str,
    start: int,
    cfg: Config,
    out_dir: Path,
    rrd_path: Path | None,
    progress: Callable[[float, float], None] | None = None,
) -> MissionOutcome:
    """Validate inputs, fly one mission, write its outputs into ``out_dir``.

    ``world`` is anything :func:`~slam_uav.world.world_source.resolve_world` accepts, or a
    spec ready to load (:func:`slam_uav.api.load_world`)."""
    spec = world if isinstance(world, WorldSpec) else resolve_world(world)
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
