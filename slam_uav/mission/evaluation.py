"""The evaluator's side of a mission: what the truth says about each vehicle's run.

Uses the world's ground-truth raster, the true trajectory and the contacts (evaluation only:
nothing here reaches a planner or an estimator's inputs). Per vehicle it keeps the collisions,
the true trajectory, the stop events (an exploration planner's destinations reached) and the
coverage series.

Coverage: every ``coverage_period_s`` the live map's coverage of the reachable free area is
measured. In an exploration (``judge_coverage``) a live map that reaches
``coverage_complete`` is first settled (rebuilt from the keyframe scans at the smoothed poses,
:meth:`~slam_uav.slam.estimator.Estimator.settle_map`) and judged again, so the verdict holds
for the map the run writes; if it still does, :attr:`VehicleEvaluation.map_complete` is set
(the termination rule ends the run). A scripted tour is never judged by coverage.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from slam_uav.eval.collisions import CollisionCounter
from slam_uav.eval.map_quality import coverage as map_coverage
from slam_uav.eval.trajectory import TrajectoryLog, path_length_m
from slam_uav.mission.schedule import Schedule
from slam_uav.mission.vehicle import Vehicle
from slam_uav.sim.simulator import StepOutput
from slam_uav.world.truth_map import reachable_free, truth_raster
from slam_uav.world.world_spec import WorldSpec


class CoverageEvaluator:
    """The evaluator's view of the map: coverage of the reachable free space over time."""

    def __init__(self, spec: WorldSpec, start_index: int, more_starts: Sequence[int] = ()) -> None:
        """``more_starts``: a team's other starts, whose reachable areas join the first's."""
        self.raster = truth_raster(spec)
        self._start_xy = spec.starts[start_index].xy
        self.start_xy = self._start_xy
        self._reachable = reachable_free(self.raster, self._start_xy)
        for s in more_starts:
            self._reachable |= reachable_free(self.raster, spec.starts[s].xy)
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

    @property
    def reachable(self) -> np.ndarray:
        """The truth raster's free cells that count (reachable from the start(s))."""
        return self._reachable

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


class VehicleEvaluation:
    """Collisions, true trajectory, stop events and coverage of one vehicle's run."""

    def __init__(
        self,
        spec: WorldSpec,
        start_index: int,
        floor_links: list[str],
        coverage_complete: float,
        judge_coverage: bool,
        measure_coverage: bool = True,
    ) -> None:
        """``measure_coverage`` False: no coverage series of this vehicle's own map (a team's
        coverage is its merged map's, :mod:`slam_uav.mission.team_evaluation`)."""
        self.collisions = CollisionCounter(floor_links)
        self.trajectory = TrajectoryLog()
        self.coverage = CoverageEvaluator(spec, start_index)
        self.stop_events: list[dict[str, float]] = []
        self.map_complete = False
        self.latest: tuple[float, float] | None = None  # (t s, coverage) of the last measurement
        self._threshold = coverage_complete
        self._judge = judge_coverage
        self._measure = measure_coverage
        self._stops_seen = 0

    def observe(self, out: StepOutput, vehicle: Vehicle, schedule: Schedule) -> None:
        """After the vehicle sensed this step: contacts, the true pose, the map's coverage."""
        k, t = out.step, out.t
        self.collisions.update(t, out.contacts, vehicle.airborne)
        if schedule.due("trajectory", k):
            self.trajectory.append(t, out.truth.position_m, out.truth.quaternion_xyzw)
        est = vehicle.estimator
        if not (schedule.due("coverage", k) and est is not None and est.initialised):
            return
        if not self._measure:
            return
        cov = self.coverage.measure(t, est.grid)
        if self._judge and cov >= self._threshold:
            est.settle_map()  # judge the map the run would write (rebuilt at the smoothed poses)
            cov = self.coverage.measure(t, est.grid, replace_last=True)
            self.map_complete = cov >= self._threshold
        self.latest = (t, float(cov))

    def after_navigation(self, t: float, vehicle: Vehicle) -> None:
        """A stop event for each destination the exploration planner reached this step."""
        stops = vehicle.planner.stops
        if not self._judge or stops == self._stops_seen:
            return
        self._stops_seen = stops
        self.stop_events.append(
            {
                "t": round(t, 3),
                "distance_m": round(path_length_m(self.trajectory.xyz), 3),
                "coverage": self.coverage.last,
            }
        )

    def written_map_coverage(self, t: float, vehicle: Vehicle) -> float | None:
        """Coverage of the map the run writes (after the estimator finished), or None when it
        cannot be judged (no estimator, or a map never aligned with the world)."""
        est = vehicle.estimator
        if est is None or not est.initialised:
            return None
        series = self.coverage.series
        if series and series[-1][0] >= t:  # measured at this moment already
            return self.coverage.judge(est.grid)
        return self.coverage.measure(t, est.grid)
