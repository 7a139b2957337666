"""Bounding a long mission's pose graph: old keyframes leave iSAM2, their information stays.

iSAM2's cost per update depends on what an update touches, and a loop closure to an old
keyframe re-eliminates the Bayes tree from that keyframe up to the root (and past 65 % of the
variables iSAM2 relinearises every factor: the Python range factors of the whole mission).
:class:`~slam_uav.slam.factor_graph.PoseGraph` therefore keeps only a window of the newest
keyframes as variables once the graph has grown past it, the way a fixed-lag smoother does:

* the factors that touch a *retired* keyframe are linearised at the current estimate and the
  retired keyframes are eliminated from them (:func:`marginalize`): what is left is a Gaussian
  factor on the *separator* (the kept keyframes and calibration states those factors also
  touched), kept as a ``LinearContainerFactor`` (relinearised to first order at its own
  linearisation point). Nothing the retired keyframes knew about the window is lost;
* a retired keyframe's pose is frozen at its estimate then (:class:`KeyframeArchive`): with
  UWB ranges pinning the position, a keyframe a window's length old no longer moves;
* a later loop closure to a retired keyframe becomes a prior on the new keyframe at the
  archived pose composed with the registration (localisation against the map).

Keys are GTSAM integer keys; poses ``(x m, y m, yaw rad)`` in the world frame; times sim s.
"""

from __future__ import annotations

from collections.abc import Iterable

import gtsam
import numpy as np

__all__ = ["KeyframeArchive", "Marginalized", "marginalize"]


class KeyframeArchive:
    """Retired keyframes: index, time (s) and the pose (world frame) frozen at retirement.

    Stored in growable numpy arrays (32 bytes a keyframe), in increasing index order.
    """

    def __init__(self) -> None:
        self._n = 0
        self._index = np.zeros(0, dtype=np.int64)
        self._t = np.zeros(0)
        self._pose = np.zeros((0, 3))
        self._row: dict[int, int] = {}

    def __len__(self) -> int:
        return self._n

    def __contains__(self, index: object) -> bool:
        return index in self._row

    def add(self, index: int, t: float, pose: np.ndarray) -> None:
        """Archive keyframe ``index`` (newer than every archived one) at ``pose``."""
        if self._n and index <= self._index[self._n - 1]:
            raise ValueError(f"keyframe {index} is not newer than the archive")
        if self._n == len(self._index):
            size = max(64, 2 * self._n)
            self._index = np.resize(self._index, size)
            self._t = np.resize(self._t, size)
            self._pose = np.resize(self._pose, (size, 3))
        self._index[self._n], self._t[self._n] = index, t
        self._pose[self._n] = pose
        self._row[int(index)] = self._n
        self._n += 1

    def pose(self, index: int) -> np.ndarray:
        """The archived pose ``(3,)`` of keyframe ``index`` (a copy); ``KeyError`` if absent."""
        return self._pose[self._row[int(index)]].copy()

    @property
    def indices(self) -> np.ndarray:
        return self._index[: self._n].copy()

    @property
    def times(self) -> np.ndarray:
        return self._t[: self._n].copy()

    @property
    def poses(self) -> np.ndarray:
        return self._pose[: self._n].copy()


class Marginalized:
    """What :func:`marginalize` leaves: the ``kept`` factors (no retired key) and the
    ``marginals`` (``LinearContainerFactor`` on the separator), with how many factors were
    ``dropped`` (folded into the marginals)."""

    def __init__(self, kept: list, marginals: list, dropped: int) -> None:
        self.kept, self.marginals, self.dropped = kept, marginals, dropped

    def graph(self) -> gtsam.NonlinearFactorGraph:
        """The kept factors and the marginals as one graph (kept first, insertion order)."""
        out = gtsam.NonlinearFactorGraph()
        for f in (*self.kept, *self.marginals):
            out.add(f)
        return out


def marginalize(
    factors: gtsam.NonlinearFactorGraph, estimate: gtsam.Values, retired: Iterable[int]
) -> Marginalized:
    """Eliminate the ``retired`` keys from ``factors`` at ``estimate`` (Schur complement).

    The factors touching a retired key are linearised at ``estimate`` and the retired keys
    eliminated from them (GTSAM's partial sequential elimination, in the order given); the
    remaining Gaussian factors, on the kept keys those factors reached, are wrapped as
    ``LinearContainerFactor`` with the estimate of their keys as linearisation point.
    """
    retired_keys = [int(k) for k in retired]
    gone = set(retired_keys)
    kept, touching = [], gtsam.NonlinearFactorGraph()
    for i in range(factors.size()):
        f = factors.at(i)
        if f is None:
            continue
        if gone.isdisjoint(f.keys()):
            kept.append(f)
        else:
            touching.add(f)
    if touching.size() == 0:
        return Marginalized(kept, [], 0)
    ordering = gtsam.Ordering()
    for k in retired_keys:
        ordering.push_back(k)
    _, rest = touching.linearize(estimate).eliminatePartialSequential(ordering)
    marginals = []
    for j in range(rest.size()):
        g = rest.at(j)
        if g is None or not g.keys():
            continue
        point = estimate.extract(list(g.keys()))  # the linearisation point of its keys
        marginals.append(gtsam.LinearContainerFactor(g, point))
    return Marginalized(kept, marginals, touching.size())
