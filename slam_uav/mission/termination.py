"""Why a run ends: the termination rule, consulted after each stage of a physics step.

The stages of a step run in order (sense, evaluate, navigate, control, record) and the rule
is asked after the evaluation, after the navigation and at the end of the step, so a run ends
on the very step its reason arose and nothing after that stage runs on it:

* ``coverage`` (after the evaluation): the evaluator found a vehicle's settled map complete;
* ``takeoff_failed`` or the planner's ``done_reason`` (after the navigation), e.g.
  ``explored`` or ``tour_complete``;
* ``timeout`` (at the end of the step): the sim-time limit is reached;
* ``interrupted`` (at the end of the step): a stop was requested (SIGINT or SIGTERM to
  ``slam-uav run``, :mod:`slam_uav.mission.interrupt`).
"""

from __future__ import annotations

from collections.abc import Sequence

from slam_uav.mission.evaluation import VehicleEvaluation
from slam_uav.mission.interrupt import INTERRUPTED, StopRequest
from slam_uav.mission.vehicle import Vehicle


class Termination:
    """Returns the reason the run ends now, or None to go on."""

    def __init__(self, time_limit_s: float, stop: StopRequest | None = None) -> None:
        self.time_limit_s = time_limit_s
        #: read at the end of every step (None: nothing can ask the run to stop)
        self.stop = stop

    def after_evaluation(self, evaluations: Sequence[VehicleEvaluation]) -> str | None:
        return "coverage" if any(e.map_complete for e in evaluations) else None

    def after_navigation(self, vehicles: Sequence[Vehicle]) -> str | None:
        return next((v.end_reason for v in vehicles if v.end_reason is not None), None)

    def after_step(self, t: float) -> str | None:
        if t >= self.time_limit_s:
            return "timeout"
        return INTERRUPTED if self.stop is not None and self.stop.requested else None
