"""How far apart two keyframes are *along the graph*: the drift a loop closure may correct.

A front end's error grows with the distance it has integrated (the classic odometry error
model: translation error a fraction of the distance travelled, heading error a rate per metre).
Between two keyframes of a pose graph the integration that separates them is the shortest path
through its edges: the odometry steps (their travel) and the accepted loop closures (no
travel: the closure ties the two ends directly). This is the Dijkstra projection of ATLAS
(Bosse et al. 2003) with a scalar drift model in place of the covariance: a candidate closure
whose relative pose disagrees with the estimate by more than the drift of that path allows is
not a revisit of the same place, however well its scans match (a repetitive building shows a
corridor at several spots, and a symmetric one also turned by 180 degrees).

Units: travel in metres; a step's travel is its length plus ``turn_travel_m_per_rad`` times
its turn (a robot turning on the spot integrates heading error too).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

LINK_TRAVEL_M = 1e-6
"""A closure's travel: zero in the model (csgraph drops explicit zeros, so a tiny positive)."""


class TravelGraph:
    """Keyframes ``0..K-1`` joined by odometry steps ``(k-1, k)`` and closures ``(c, k)``."""

    def __init__(self, turn_travel_m_per_rad: float) -> None:
        self.turn_travel_m_per_rad = turn_travel_m_per_rad
        self._rows: list[int] = []
        self._cols: list[int] = []
        self._travel: list[float] = []
        self.num_keyframes = 1

    def add_step(self, k: int, delta_xy_yaw: np.ndarray) -> None:
        """The odometry step from keyframe ``k - 1`` to ``k`` (``(dx, dy, dyaw)``, m, rad)."""
        travel = float(np.hypot(delta_xy_yaw[0], delta_xy_yaw[1]))
        travel += self.turn_travel_m_per_rad * abs(float(delta_xy_yaw[2]))
        self._edge(k - 1, k, max(travel, LINK_TRAVEL_M))
        self.num_keyframes = max(self.num_keyframes, k + 1)

    def add_link(self, c: int, k: int) -> None:
        """An accepted loop closure between keyframes ``c`` and ``k``."""
        self._edge(c, k, LINK_TRAVEL_M)

    def travel_from(self, k: int) -> np.ndarray:
        """The shortest travel (m) from keyframe ``k`` to every keyframe, ``(K,)``."""
        n = self.num_keyframes
        graph = coo_matrix((self._travel, (self._rows, self._cols)), shape=(n, n)).tocsr()
        return dijkstra(graph, directed=False, indices=k)

    def _edge(self, a: int, b: int, travel: float) -> None:
        self._rows.append(a)
        self._cols.append(b)
        self._travel.append(travel)
