"""The evaluator's side of a team run: the merged map, the vehicles' separation, the overlap.

Uses the truth (the world raster, the true positions) for evaluation only.

* **Merged map**: every ``coverage_period_s`` each aligned vehicle's keyframe scans go into
  one :class:`~slam_uav.team.map_sharing.SharedMap` at that vehicle's current estimates (no
  radio: the map the team knows between them, whatever reached whom). Its coverage of the
  reachable free area (reachable from any start) is the team's coverage series; at
  ``coverage_complete`` the merged map is rebuilt at the newest poses and judged again, and
  the run ends (``coverage``) if it still holds.
* **Separation**: the smallest distance between two vehicles' true centres (3D, m) at the
  trajectory rate, from take-off on (before, they stand at their starts).
* **Overlap rate** (Explore-Bench): of the reachable floor some vehicle's own map knows free,
  the fraction more than one vehicle's own scans cover.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from slam_uav.config import Config
from slam_uav.eval.map_quality import known_free_at
from slam_uav.mission.evaluation import CoverageEvaluator
from slam_uav.mission.schedule import Schedule
from slam_uav.mission.vehicle import Vehicle
from slam_uav.sim.simulator import StepOutput
from slam_uav.slam.estimator import Estimator
from slam_uav.team.map_sharing import SharedMap
from slam_uav.team.messages import KeyframeScan, PoseCorrections
from slam_uav.world.world_spec import WorldSpec


class TeamEvaluation:
    """Merged-map coverage, minimum separation and overlap of a team run."""

    def __init__(self, spec: WorldSpec, starts: Sequence[int], cfg: Config) -> None:
        self.coverage = CoverageEvaluator(spec, starts[0], starts[1:])
        self.raster = self.coverage.raster
        self.start_xy = self.coverage.start_xy
        self.reachable = self.coverage.reachable
        self.merged = SharedMap(cfg.grid, cfg.slam.rebuild_threshold_m)
        self._merged_keys: list[set[int]] = [set() for _ in starts]
        self._threshold = cfg.mission.coverage_complete
        self.map_complete = False
        self.min_separation_m = float("inf")
        self.min_separation_t: float | None = None

    def observe(
        self, outs: Sequence[StepOutput], vehicles: Sequence[Vehicle], schedule: Schedule
    ) -> None:
        k, t = outs[0].step, outs[0].t
        if schedule.due("trajectory", k) and any(v.airborne for v in vehicles):
            self._separation(outs)
        if not schedule.due("coverage", k):
            return
        if not self.merge(vehicles):
            return
        cov = self.measure(t)
        if cov >= self._threshold:
            self.merged.rebuild()  # judge the map at the newest poses
            cov = self.measure(t, replace_last=True)
            self.map_complete = cov >= self._threshold

    def _separation(self, outs: Sequence[StepOutput]) -> None:
        pos = np.array([o.truth.position_m for o in outs])
        d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=-1)
        d[np.diag_indices(len(pos))] = np.inf
        if float(d.min()) < self.min_separation_m:
            self.min_separation_m, self.min_separation_t = float(d.min()), outs[0].t

    def merge(self, vehicles: Sequence[Vehicle]) -> bool:
        """Every aligned vehicle's new keyframe scans and current poses into the merged map;
        False while no vehicle is aligned with the world."""
        any_aligned = False
        for i, vehicle in enumerate(vehicles):
            est = vehicle.estimator
            if est is None or not est.initialised:
                continue
            any_aligned = True
            add_estimator_keyframes(self.merged, i, est, self._merged_keys[i])
        return any_aligned

    @property
    def series(self) -> list[list[float]]:
        return self.coverage.series

    @property
    def last(self) -> float:
        return self.coverage.last

    def measure(self, t: float, replace_last: bool = False) -> float:
        """The merged map's coverage now, into the series."""
        return self.coverage.measure(t, self.merged.grid, replace_last)

    def overlap_rate(self, grids: Sequence) -> float | None:
        """Fraction of the reachable floor known free in some vehicle's own map that more
        than one knows free (None when none knows any)."""
        rows, cols = np.nonzero(self.reachable)
        centres = self.raster.cell_to_world(np.stack((rows, cols), axis=-1))
        seen = np.zeros(len(rows), dtype=int)
        for g in grids:
            seen += known_free_at(g.values(), g.origin_xy_m, g.resolution_m, centres)
        explored = int((seen >= 1).sum())
        return None if explored == 0 else round(float((seen >= 2).sum()) / explored, 5)


def add_estimator_keyframes(
    shared: SharedMap, vehicle: int, est: Estimator, integrated: set[int]
) -> None:
    """Keyframes of ``est`` not in ``integrated`` into ``shared`` (keyed by the estimator's
    indices), then every keyframe's current pose as a correction."""
    traj = est.trajectory()
    for i, t_kf, pose in zip(traj.indices.tolist(), traj.times_s, traj.poses, strict=True):
        if i not in integrated:
            integrated.add(i)
            pts = est.keyframe_points(i)
            shared.add(KeyframeScan(vehicle, i, float(t_kf), tuple(map(float, pose)), pts))
    if len(traj.indices):
        shared.correct(PoseCorrections(vehicle, traj.indices, traj.poses))
