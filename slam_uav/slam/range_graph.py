"""Range-only SLAM's factor graph: a :class:`~slam_uav.slam.factor_graph.PoseGraph` built for
uncalibrated radios and fed a :class:`~slam_uav.slam.range_plan.RangePlan` keyframe by keyframe.

Each keyframe gets the odometry motion from the previous one (its body frame), each range a
range factor on its keyframe with its lever arm; beacons and tag are at one height (the Plaza
format is planar): ``dz = 0``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from slam_uav.config import FactorGraphConfig, ReplayConfig
from slam_uav.slam import se2
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.range_plan import RangePlan

__all__ = ["Progress", "feed_graph", "range_graph"]

Progress = Callable[[int, int], None]
"""``progress(done, total)``: keyframes fed so far and in all."""


def range_graph(
    cfg: FactorGraphConfig, anchors: Mapping[int, np.ndarray], opts: ReplayConfig
) -> PoseGraph:
    """An empty graph: ``cfg``'s noise, per-beacon scale states as ``opts`` says; ``anchors``
    beacon id -> ``(3,)`` world position, m."""
    return PoseGraph(
        cfg,
        anchors,
        estimate_range_scale=opts.estimate_range_scale,
        range_scale_prior_sigma=opts.range_scale_prior_sigma,
        relinearize_window=opts.relinearize_window,
    )


def feed_graph(
    graph: PoseGraph,
    plan: RangePlan,
    start_pose: np.ndarray,
    start_sigmas: np.ndarray,
    last_step: int | None = None,
    progress: Progress | None = None,
) -> np.ndarray:
    """Run keyframes ``0..last_step`` through ``graph``, one iSAM2 update per keyframe.

    ``start_pose`` ``(3,)`` world pose of keyframe 0 (m, m, rad), ``start_sigmas`` ``(3,)`` its
    prior's sigmas (body axes). Returns the online (filtered) estimate of each keyframe right
    after its own update, ``(n, 3)``. Ranges are added at the step they become available.
    """
    last = len(plan.kf_t) - 1 if last_step is None else int(last_step)
    deltas = se2.between(plan.kf_odom[:-1], plan.kf_odom[1:])
    order = np.argsort(plan.range_step, kind="stable")
    bounds = np.searchsorted(plan.range_step[order], np.arange(last + 2))
    online = np.empty((last + 1, 3))
    for k in range(last + 1):
        if k == 0:
            graph.add_first_pose(plan.kf_t[0], start_pose, sigmas=start_sigmas)
        else:
            graph.add_keyframe(k, plan.kf_t[k], deltas[k - 1])
        for m in order[bounds[k] : bounds[k + 1]]:
            graph.add_range(
                int(plan.range_kf[m]),
                int(plan.range_beacon[m]),
                plan.range_m[m],
                0.0,
                plan.range_lever[m],
            )
        graph.update()
        online[k] = graph.pose(k)
        if progress is not None:
            progress(k + 1, last + 1)
    return online
