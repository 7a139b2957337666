"""One headless mission: the only place that wires sim -> estimation -> nav -> controller.

Modelled on dm_control's Physics / Task / Environment: the simulator is the physics, each
:class:`~slam_uav.mission.vehicle.Vehicle` flies one airframe in it, the task is the
evaluation (:mod:`slam_uav.mission.evaluation`) and the termination rule
(:mod:`slam_uav.mission.termination`), and :meth:`Mission.run` is the environment's loop:
each physics step the simulator returns the sensor messages that fell due; every vehicle
senses, the evaluator observes, every vehicle navigates (take-off, then its planner at
``NAV_RATE_HZ``) and controls (its rotors at the controller rate), then the hooks run
(recording, progress). The run ends when the termination rule gives a reason; the results
are built from the parts afterwards (:mod:`slam_uav.mission.results`).

Ground truth goes to evaluation (collisions, trajectory, distance, coverage) and to the
recording under ``world/truth``, nowhere else, except the scripted tour's localisation
(:mod:`slam_uav.mission.localisation`).

Completion: with a planner, ``completed`` is the evaluator's verdict on the map the run
writes: its coverage of the reachable free area (from the ground-truth raster the planners
never see) is at least ``coverage_complete``, whatever ended the run; ``reason`` says what did
(a planner's ``explored`` on a map below the threshold is ``completed: false``). A map never
aligned with the world (the estimator's ``map_frame`` is ``odometry``) cannot be judged: its
coverage is null, not completed. The tour completes when its last waypoint is reached.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from slam_uav.config import Config
from slam_uav.errors import UserError
from slam_uav.eval.trajectory import TrajectoryLog
from slam_uav.mission.evaluation import VehicleEvaluation
from slam_uav.mission.failsafe import Failsafe
from slam_uav.mission.localisation import EstimateLocalisation, TruthLocalisation
from slam_uav.mission.recording import (
    ProgressCallback,
    ProgressHook,
    RecordingHook,
    recording_schedule,
)
from slam_uav.mission.results import RunIdentity, build_results, git_commit
from slam_uav.mission.schedule import Schedule
from slam_uav.mission.termination import Termination
from slam_uav.mission.vehicle import Vehicle
from slam_uav.nav import registry
from slam_uav.nav.base import Planner
from slam_uav.nav.safety import SafetyLayer
from slam_uav.nav.tour import TourPlanner
from slam_uav.sim.altitude_filter import AltitudeFilter
from slam_uav.sim.controller import FlightController
from slam_uav.sim.simulator import Simulator, StepOutput
from slam_uav.slam.estimator import Estimator
from slam_uav.types import Pose2
from slam_uav.viz.recorder import NullRecorder
from slam_uav.world.truth_map import clearance_field, min_clearance_along, truth_raster
from slam_uav.world.world_spec import WorldSpec

PLANNERS = ("wall", "explore", "target")  # the built-ins; more: nav.registry
NAVS = ("tour", *PLANNERS)
NAV_RATE_HZ = 20.0
TRAJECTORY_RATE_HZ = 40.0


@dataclass
class MissionOutcome:
    """What a finished run measured (truth-based figures are evaluation outputs)."""

    results: dict[str, Any]
    trajectory_gt: TrajectoryLog
    collision_events: list[tuple[float, str]] = field(default_factory=list)
    estimator: Estimator | None = None
    tag_offset_m: np.ndarray | None = None  # UWB tag mount, body frame (for evaluation)
    team: Any = None  # a team run's parts (mission.team_results.TeamParts)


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


class MissionHook(Protocol):
    """Something the loop calls: once when the episode opens, after every physics step (after
    the recording) and once with the results when it is over."""

    def start(self, spec: WorldSpec, sim: Simulator) -> None: ...

    def after_step(self, out: StepOutput, vehicle: Vehicle, evaluation: VehicleEvaluation): ...

    def finish(self, results: dict[str, Any]) -> None: ...


class Mission:
    """A configured run; :meth:`run` flies it to the end and returns the outcome."""

    def __init__(
        self,
        spec: WorldSpec,
        nav: str,
        start: int,
        cfg: Config,
        recorder: NullRecorder | None = None,
        progress: ProgressCallback | None = None,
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
        self.schedule = Schedule(
            cfg.physics.rate_hz,
            {
                "control": cfg.controller.rate_hz,
                "nav": NAV_RATE_HZ,
                "trajectory": TRAJECTORY_RATE_HZ,
                "coverage": 1.0 / cfg.mission.coverage_period_s,
            },
        )
        self.termination = Termination(cfg.mission.time_limit_for(spec.name))
        #: more hooks the loop calls after each step (e.g. a ROS 2 bag writer)
        self.hooks: list[MissionHook] = []

    @property
    def scripted(self) -> bool:
        """The scripted tour (flown on the truth), not an exploration planner."""
        return self.planner_cls is None

    def run(self) -> MissionOutcome:
        """Fly the mission to the end (a reason from the termination rule)."""
        with self.open_episode() as episode:
            reason = None
            while reason is None:
                reason = episode.step()
            return episode.finish(reason)

    def open_episode(self) -> Episode:
        """The mission built and ready to fly, one physics step per :meth:`Episode.step`
        (close it, or use it as a context manager, to release the simulator)."""
        wall_start = time.perf_counter()
        sim = Simulator(self.spec, self.cfg, self.start, self.cfg.seed)
        try:
            vehicle = self._make_vehicle(sim)
            evaluation = VehicleEvaluation(
                self.spec,
                self.start,
                list(sim.world.floor_link_names),
                self.cfg.mission.coverage_complete,
                judge_coverage=not self.scripted,
            )
            recording = RecordingHook(self.recorder, recording_schedule(self.cfg))
            recording.start(self.spec, sim.quad.lidar_offset_m)
            for hook in self.hooks:
                hook.start(self.spec, sim)
            progress = ProgressHook(
                self.progress, self.cfg.physics.rate_hz, wall_start, [vehicle], evaluation.coverage
            )
        except BaseException:
            sim.close()
            raise
        return Episode(self, sim, vehicle, evaluation, recording, progress, wall_start)

    def _make_vehicle(self, sim: Simulator, index: int = 0) -> Vehicle:
        """Airframe ``index``'s flight stack: its localisation depends on what it flies."""
        cfg, rig = self.cfg, sim.rigs[index]
        quad = rig.quad
        controller = FlightController(cfg.controller, quad.params, cfg.physics.gravity_mps2)
        altitude = AltitudeFilter.from_config(
            cfg, quad.sonar_offset_m, float(rig.state.position_m[2])
        )
        planner = self._make_planner()
        safety = None if self.scripted else SafetyLayer(cfg.nav.safety)
        estimator = self._make_estimator(sim) if cfg.slam.enabled else None
        if self.scripted:
            s = self.spec.starts[self.start]
            start_pose = Pose2(s.x, s.y, math.radians(s.yaw_deg))
            localisation = TruthLocalisation(start_pose, cfg.grid)
        else:
            assert estimator is not None  # planners need slam.enabled (checked in __init__)
            localisation = EstimateLocalisation(estimator, quad.lidar_offset_m)
        vehicle = Vehicle(
            sim,
            localisation,
            planner,
            controller,
            altitude,
            estimator,
            safety,
            cruise_altitude_m=cfg.mission.cruise_altitude_m,
            takeoff_timeout_s=cfg.mission.takeoff_timeout_s,
            imu_dt_s=1.0 / cfg.imu.rate_hz,
            index=index,
            scan_filter=cfg.scan_filter,
        )
        if cfg.health.enabled and estimator is not None and not self.scripted:
            vehicle.failsafe = Failsafe(cfg.health)
        return vehicle

    def _make_planner(self) -> Planner:
        m = self.cfg.mission
        if self.planner_cls is not None:
            label = f"planner '{self.nav_name}'"
            return registry.build(self.planner_cls, self.cfg.nav, m.cruise_altitude_m, label)
        waypoints = tour_waypoints(self.spec, self.start)
        return TourPlanner(waypoints, m.cruise_altitude_m, m.tour_speed_mps, m.waypoint_tolerance_m)

    def _make_estimator(self, sim: Simulator) -> Estimator:
        """The live estimator, given what the vehicle knows: anchor positions and its mounts."""
        anchors = {a.id: np.asarray(a.position, dtype=float) for a in self.spec.anchors}
        quad = sim.quad
        drag = np.asarray(self.cfg.quadrotor.linear_drag_n_per_mps[:2]) / quad.params.mass_kg
        return Estimator(
            self.cfg,
            anchors,
            quad.lidar_offset_m,
            quad.sonar_offset_m,
            quad.uwb_tag_offset_m,
            drag_per_mass_per_s=drag,
        )

    def _identity(self) -> RunIdentity:
        start = self.spec.starts[self.start]
        return RunIdentity(
            world=self.spec.name,
            nav=self.nav_name,
            start=self.start,
            seed=self.cfg.seed,
            time_limit_s=self.termination.time_limit_s,
            coverage_complete=self.cfg.mission.coverage_complete,
            start_xy=start.xy,
            scripted=self.scripted,
        )


class Episode:
    """A mission in flight: the simulator and the parts of :meth:`Mission.open_episode`.

    :meth:`step` advances one physics step through the loop's stages (sense, evaluate,
    navigate, control, hooks) and returns the termination rule's reason, or None to go on;
    :meth:`finish` builds the outcome. A Gymnasium environment steps it between its actions.
    """

    def __init__(
        self,
        mission: Mission,
        sim: Simulator,
        vehicle: Vehicle,
        evaluation: VehicleEvaluation,
        recording: RecordingHook,
        progress: ProgressHook,
        wall_start: float,
    ) -> None:
        self.mission, self.sim = mission, sim
        self.vehicle, self.evaluation = vehicle, evaluation
        self.recording, self.progress = recording, progress
        self.wall_start = wall_start
        self.last_out: StepOutput | None = None

    def step(self) -> str | None:
        """One physics step; the reason the run ends, or None."""
        mission, vehicle, evaluation = self.mission, self.vehicle, self.evaluation
        schedule, end = mission.schedule, mission.termination
        out = self.last_out = self.sim.step()
        vehicle.sense(out)
        evaluation.observe(out, vehicle, schedule)
        if reason := end.after_evaluation([evaluation]):
            return reason
        vehicle.navigate(out, schedule)
        evaluation.after_navigation(out.t, vehicle)
        if reason := end.after_navigation([vehicle]):
            return reason
        vehicle.control(out, schedule)
        self.recording.after_step(out, vehicle, evaluation)
        for hook in mission.hooks:
            hook.after_step(out, vehicle, evaluation)
        self.progress.after_step(out, time.perf_counter)
        return end.after_step(out.t)

    def finish(self, reason: str) -> MissionOutcome:
        """The outcome of a run that ended for ``reason`` (the simulator stays open)."""
        sim, vehicle, evaluation = self.sim, self.vehicle, self.evaluation
        self.recording.log_coverage(evaluation)  # a run ended by the evaluator: its last figure
        wall = time.perf_counter() - self.wall_start
        results = build_results(self.mission._identity(), vehicle, evaluation, reason, sim.t, wall)
        for hook in self.mission.hooks:
            hook.finish(results)
        return MissionOutcome(
            results,
            evaluation.trajectory,
            evaluation.collisions.events,
            vehicle.estimator,
            sim.quad.uwb_tag_offset_m,
        )

    def close(self) -> None:
        self.sim.close()

    def __enter__(self) -> Episode:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
