"""Which teammate flies to which goal: an assignment on path costs, with Burgard's discount.

Burgard et al. ("Coordinated multi-robot exploration", IEEE T-RO 2005) give each frontier a
utility that drops near goals already taken, and pick per robot the goal with the best utility
minus cost. With all vehicles choosing at once, that is an assignment problem: vehicle ``i``
going to goal ``j`` costs ``cost[i, j]`` (travel time, s; ``inf``: unreachable) minus
``utility_weight * utility[j]``, and :func:`scipy.optimize.linear_sum_assignment` gives the
cheapest one-to-one choice. So no two vehicles get the same goal while there are at least as
many reachable goals as vehicles; with fewer, the vehicles left over get None (they keep their
own plan or hold). The discount for goals chosen one after another is the planners' own
(:func:`slam_uav.nav.coordination.discounted_utility`).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

UNREACHABLE_COST = 1.0e9
"""Stand-in for an infinite cost inside the solver (an assignment to it is refused)."""


def assign_goals(
    cost: np.ndarray, utility: np.ndarray | None = None, utility_weight: float = 0.0
) -> list[int | None]:
    """Per vehicle (rows of ``cost``, (V, G)), the index of its goal, or None."""
    cost = np.asarray(cost, dtype=float).reshape(len(cost), -1)
    n_vehicles, n_goals = cost.shape
    if n_vehicles == 0 or n_goals == 0:
        return [None] * n_vehicles
    score = cost.copy()
    if utility is not None and utility_weight:
        score = score - utility_weight * np.asarray(utility, dtype=float)[None, :]
    reachable = np.isfinite(cost)
    score = np.where(reachable, score - score[reachable].min(initial=0.0), UNREACHABLE_COST)
    rows, cols = linear_sum_assignment(score)
    out: list[int | None] = [None] * n_vehicles
    for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
        if reachable[r, c]:
            out[r] = c
    return out
