"""Range-only SLAM back end for recorded datasets: odometry increments + ranges to known beacons.

The pipeline feeds the same :class:`~slam_uav.slam.factor_graph.PoseGraph` that the live
mission uses: odometry increments are integrated into a path (:mod:`.odometry_path`), the
shared keyframe selector picks Pose2 keyframes along it and each range becomes a range factor
on the keyframe nearest in time, the odometry motion between the two being the lever arm
(:mod:`.range_plan`); per-beacon bias (and scale) states absorb the radios' calibration errors
and a robust kernel the multipath (:mod:`.range_graph`). The start pose comes from the ranges
and the odometry alone (:func:`~slam_uav.slam.initializer.range_only_start`).

Frames: the odometry frame (the path's start, heading 0) and the beacons' world frame (m,
planar: beacons and tag at one height). The inputs hold no ground truth.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from slam_uav.config import FactorGraphConfig, ReplayConfig
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.initializer import RangeOnlyStart, range_only_start
from slam_uav.slam.odometry_path import OdometryPath, integrate_odometry
from slam_uav.slam.range_graph import Progress, feed_graph, range_graph
from slam_uav.slam.range_plan import RangePlan, make_plan

__all__ = ["RangeOnlyEstimate", "RangeOnlyInputs", "estimate_range_only"]


@dataclass(frozen=True)
class RangeOnlyInputs:
    """What the back end sees: odometry increments, ranges and the beacons' surveyed positions.

    ``odometry_t`` ``(N,)`` s, ``odometry_delta_m`` ``(N,)`` m along the heading,
    ``odometry_delta_heading_rad`` ``(N,)`` rad counter-clockwise; ``range_t`` ``(M,)`` s
    (sorted), ``range_beacon_id`` ``(M,)``, ``range_m`` ``(M,)`` m; ``beacons`` id -> world
    ``(2,)`` xy, m.
    """

    odometry_t: np.ndarray
    odometry_delta_m: np.ndarray
    odometry_delta_heading_rad: np.ndarray
    range_t: np.ndarray
    range_beacon_id: np.ndarray
    range_m: np.ndarray
    beacons: Mapping[int, np.ndarray]

    def anchors(self) -> dict[int, np.ndarray]:
        """Beacon id -> ``(3,)`` world position (z = 0, the tag's height), m."""
        return {j: np.array([xy[0], xy[1], 0.0]) for j, xy in self.beacons.items()}


@dataclass(frozen=True)
class RangeOnlyEstimate:
    """The back end's outputs. Poses ``(K, 3)`` (m, m, rad) of the plan's keyframes in the
    world frame: ``online`` each right after its own iSAM2 update, ``final_isam`` iSAM2's
    last estimate, ``smoothed`` the final batch solution. ``graph_config`` is the config the
    main graph ran with (range sigma calibrated when ``calibrate_range_sigma``)."""

    path: OdometryPath
    plan: RangePlan
    start: RangeOnlyStart
    graph: PoseGraph
    graph_config: FactorGraphConfig
    online: np.ndarray
    final_isam: np.ndarray
    smoothed: np.ndarray
    timing_s: dict[str, float] = field(default_factory=dict)  # init, online, smoothing


def estimate_range_only(
    inputs: RangeOnlyInputs,
    opts: ReplayConfig,
    cfg: FactorGraphConfig | None = None,
    progress: Progress | None = None,
) -> RangeOnlyEstimate:
    """Run the back end: path, plan, start pose, main graph fed keyframe by keyframe, smoothing.

    ``cfg`` defaults to ``opts.graph``; ``progress(done, total)`` is called once per keyframe.
    """
    cfg = opts.graph if cfg is None else cfg
    anchors = inputs.anchors()
    path = integrate_odometry(
        inputs.odometry_t,
        inputs.odometry_delta_m,
        inputs.odometry_delta_heading_rad,
        t_start=float(min(inputs.odometry_t[0], inputs.range_t[0])),
    )
    plan = make_plan(
        path, opts.keyframe_config(), inputs.range_t, inputs.range_beacon_id, inputs.range_m
    )
    t0 = time.perf_counter()
    start = range_only_start(plan, path, anchors, cfg, opts)
    init_s = time.perf_counter() - t0
    if opts.calibrate_range_sigma:
        sigma = max(cfg.range_sigma_m, start.range_sigma_m)
        cfg = cfg.model_copy(update={"range_sigma_m": sigma})
    graph = range_graph(cfg, anchors, opts)
    t0 = time.perf_counter()
    online = feed_graph(graph, plan, start.pose, start.sigmas, progress=progress)
    online_s = time.perf_counter() - t0
    final_isam = graph.poses()
    t0 = time.perf_counter()
    smoothed = graph.smoothed()
    smooth_s = time.perf_counter() - t0
    return RangeOnlyEstimate(
        path=path,
        plan=plan,
        start=start,
        graph=graph,
        graph_config=cfg,
        online=online,
        final_isam=final_isam,
        smoothed=smoothed,
        timing_s={"init": init_s, "online": online_s, "smoothing": smooth_s},
    )
