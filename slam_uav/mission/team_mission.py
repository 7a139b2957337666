"""Several quadrotors exploring one world together, talking over a modelled radio.

:class:`TeamMission` is :class:`~slam_uav.mission.mission.Mission` with N airframes in the one
simulator (:meth:`~slam_uav.sim.simulator.Simulator.step_all`), each a full
:class:`~slam_uav.mission.vehicle.Vehicle` (airframe, sensors, altitude filter, controller,
estimator, planner, safety layer), and a :class:`~slam_uav.sim.radio.RadioChannel` between
them. Each physics step: every vehicle senses, the evaluators observe (per vehicle: contacts
and the true trajectory; the team: separation and the merged map's coverage), the radio
decides the fate of the messages on the air from the true positions and hands out what
arrived, every vehicle whose map frame is the shared world frame publishes what is due
(:class:`~slam_uav.team.link.TeamLink`), then every vehicle navigates and controls.

A vehicle's planner sees its teammates (:class:`~slam_uav.nav.base.TeamView`) from take-off
on and, once its estimator is aligned with the anchors, the shared map (its own and its
teammates' keyframe scans) instead of its estimator's own grid
(:mod:`slam_uav.mission.team_hook`).

Ends: ``coverage`` when the merged map is complete (the evaluator's verdict, as for one
vehicle), ``takeoff_failed`` when a vehicle cannot take off, ``explored`` (or the vehicles'
reasons joined by ``+``) when every planner has finished, ``timeout`` at the time limit.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from slam_uav.config import Config
from slam_uav.errors import UserError
from slam_uav.mission.evaluation import VehicleEvaluation
from slam_uav.mission.mission import Mission, MissionOutcome
from slam_uav.mission.recording import ProgressCallback, ProgressHook, recording_schedule
from slam_uav.mission.team_evaluation import TeamEvaluation
from slam_uav.mission.team_hook import TeamHook
from slam_uav.mission.team_recording import TeamRecordingHook
from slam_uav.mission.team_results import TeamParts, build_team_results
from slam_uav.mission.vehicle import Vehicle
from slam_uav.sim.radio import RadioChannel, RayWallCounter
from slam_uav.sim.simulator import Simulator, StepOutput, check_starts
from slam_uav.team.link import TeamLink
from slam_uav.viz.recorder import NullRecorder
from slam_uav.world.world_spec import WorldSpec


def spread_starts(spec: WorldSpec, n: int, first: int = 0) -> list[int]:
    """``n`` of the world's starts, ``first`` and then each time the start farthest (straight
    line, m) from those chosen: farthest-point sampling, ties to the lower index."""
    if n > len(spec.starts):
        raise UserError(f"world '{spec.name}' has {len(spec.starts)} starts, {n} vehicles asked")
    spec.check_start(first)
    xy = np.array([s.xy for s in spec.starts], dtype=float)
    chosen = [first]
    nearest = np.hypot(*(xy - xy[first]).T)
    while len(chosen) < n:
        nearest[chosen] = -1.0
        nxt = int(np.argmax(nearest))
        chosen.append(nxt)
        nearest = np.minimum(nearest, np.hypot(*(xy - xy[nxt]).T))
    return chosen


class TeamMission(Mission):
    """N vehicles from ``starts`` (world start indices), one planner each."""

    def __init__(
        self,
        spec: WorldSpec,
        nav: str,
        starts: Sequence[int],
        cfg: Config,
        recorder: NullRecorder | None = None,
        progress: ProgressCallback | None = None,
    ) -> None:
        starts = [int(s) for s in starts]
        check_starts(spec, starts)
        if nav == "tour":
            raise UserError("the scripted tour flies one vehicle: give a planner for a team")
        super().__init__(spec, nav, starts[0], cfg, recorder, progress)
        self.starts = starts

    def run(self) -> MissionOutcome:
        """Fly the team to the end (a reason from the termination rule)."""
        with self.open_episode() as episode:
            reason = None
            while reason is None:
                reason = episode.step()
            return episode.finish(reason)

    def open_episode(self) -> TeamEpisode:  # type: ignore[override]
        """The team built and ready to fly, one physics step per :meth:`TeamEpisode.step`."""
        wall_start = time.perf_counter()
        cfg, n = self.cfg, len(self.starts)
        sim = Simulator(self.spec, cfg, self.starts, cfg.seed)
        try:
            vehicles = [self._make_vehicle(sim, i) for i in range(n)]
            floor = list(sim.world.floor_link_names)
            evaluations = [
                VehicleEvaluation(
                    self.spec, s, floor, cfg.mission.coverage_complete, True, measure_coverage=False
                )
                for s in self.starts
            ]
            team_eval = TeamEvaluation(self.spec, self.starts, cfg)
            radio = self._radio(sim, n)
            hooks = [self._team_hook(i, vehicle, n) for i, vehicle in enumerate(vehicles)]
            progress = ProgressHook(
                self.progress, cfg.physics.rate_hz, wall_start, vehicles, team_eval.coverage
            )
            recording = TeamRecordingHook(
                self.recorder, recording_schedule(cfg), sim.quad.lidar_offset_m
            )
            recording.start(self.spec)
        except BaseException:
            sim.close()
            raise
        parts = TeamParts(vehicles, evaluations, team_eval, radio, [h.link for h in hooks])
        return TeamEpisode(self, sim, parts, hooks, recording, progress, wall_start)

    def _team_hook(self, i: int, vehicle: Vehicle, n: int) -> TeamHook:
        """Vehicle ``i``'s link to the team, installed as its planner-input hook."""
        launch = self.spec.starts[self.starts[i]]
        launch_pose = np.array([launch.x, launch.y, math.radians(launch.yaw_deg)])
        link = TeamLink(i, n, self.cfg.team, self.cfg.grid, self.cfg.slam.rebuild_threshold_m)
        hook = TeamHook(i, vehicle, link, launch_pose)
        vehicle.team = hook
        return hook

    def _radio(self, sim: Simulator, n: int) -> RadioChannel:
        """The channel, its walls counted by rays in the sensors' client."""
        if sim.ray_scene is not None:
            counter = RayWallCounter(sim.ray_scene.client, faces_per_solid=2)
        else:
            counter = RayWallCounter(sim.client, faces_per_solid=1)
        outage = None if sim.faults is None else sim.faults.comms_down  # comms_loss faults
        return RadioChannel(self.cfg.comms, n, counter, seed=self.cfg.seed, outage=outage)


def team_end_reason(vehicles: Sequence[Vehicle]) -> str | None:
    """``takeoff_failed`` at once; else, once every vehicle has finished, their reasons."""
    reasons = [v.end_reason for v in vehicles]
    if "takeoff_failed" in reasons:
        return "takeoff_failed"
    if any(r is None for r in reasons):
        return None
    return "+".join(sorted(set(reasons)))  # type: ignore[arg-type]


class TeamEpisode:
    """A team mission in flight: :meth:`step` advances every vehicle one physics step through
    the loop's stages (sense, evaluate, exchange, navigate, control, recording) and returns the
    reason the run ends, or None; :meth:`finish` builds the outcome."""

    def __init__(
        self,
        mission: TeamMission,
        sim: Simulator,
        parts: TeamParts,
        hooks: Sequence[TeamHook],
        recording: TeamRecordingHook,
        progress: ProgressHook,
        wall_start: float,
    ) -> None:
        self.mission, self.sim, self.parts, self.hooks = mission, sim, parts, hooks
        self.recording, self.progress, self.wall_start = recording, progress, wall_start
        self.last_outs: list[StepOutput] = []

    @property
    def vehicles(self) -> list[Vehicle]:
        return self.parts.vehicles

    def step(self) -> str | None:
        """One physics step of every vehicle; the reason the run ends, or None."""
        mission, parts = self.mission, self.parts
        schedule, end = mission.schedule, mission.termination
        vehicles, evaluations, team_eval = parts.vehicles, parts.evaluations, parts.team
        outs = self.last_outs = self.sim.step_all()
        t, k = outs[0].t, outs[0].step
        for i, (vehicle, evaluation) in enumerate(zip(vehicles, evaluations, strict=True)):
            vehicle.sense(outs[i])
            evaluation.observe(outs[i], vehicle, schedule)
        team_eval.observe(outs, vehicles, schedule)
        if team_eval.map_complete:
            return "coverage"
        self._exchange(t, k, outs)
        for vehicle, evaluation, out in zip(vehicles, evaluations, outs, strict=True):
            vehicle.navigate(out, schedule)
            evaluation.after_navigation(t, vehicle)
        if reason := team_end_reason(vehicles):
            return reason
        for vehicle, out in zip(vehicles, outs, strict=True):
            vehicle.control(out, schedule)
        self.recording.after_step(outs, vehicles, evaluations, team_eval)
        self.progress.after_step(outs[0], time.perf_counter)
        return end.after_step(t)

    def _exchange(self, t: float, k: int, outs: Sequence[StepOutput]) -> None:
        """The radio's deliveries to every vehicle, then what each sends (at the nav rate)."""
        radio, hooks = self.parts.radio, self.hooks
        radio.step(t, [o.truth.position_m for o in outs])
        for i, hook in enumerate(hooks):
            got = radio.receive(t, i)
            if got:
                hook.link.receive(t, [d.payload for d in got])
                self.recording.note_deliveries(got, outs)
        if not self.mission.schedule.due("nav", k):
            return
        for i, hook in enumerate(hooks):
            for dst, payload in hook.publish(t):
                radio.send(t, i, dst, payload)

    def finish(self, reason: str) -> MissionOutcome:
        """The outcome of a team run that ended for ``reason``."""
        mission, sim, parts = self.mission, self.sim, self.parts
        wall = time.perf_counter() - self.wall_start
        results = build_team_results(
            mission._identity(), mission.starts, parts, reason, sim.t, wall
        )
        self.recording.finish(sim.t, parts.team)
        return MissionOutcome(
            results,
            parts.evaluations[0].trajectory,
            [e for ev in parts.evaluations for e in ev.collisions.events],
            parts.vehicles[0].estimator,
            sim.quad.uwb_tag_offset_m,
            team=parts,
        )

    def close(self) -> None:
        self.sim.close()

    def __enter__(self) -> TeamEpisode:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
