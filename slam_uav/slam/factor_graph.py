"""GTSAM iSAM2 pose graph: Pose2 keyframes, odometry, UWB range and loop-closure factors.

This module and :mod:`~slam_uav.slam.graph_window` (the bounded graph's marginalisation) are
the only ones of the package that import ``gtsam``.

Frames and states
-----------------
* Keyframe ``k`` is the planar body pose ``x_k = (x, y, yaw)`` in the world frame (REP-103,
  m and rad) under key ``X(k)``. GTSAM's Pose2 retraction is used everywhere:
  ``retract(xi) = (t + R(yaw) @ xi[:2], yaw + xi[2])``, so a tangent vector (and a marginal
  covariance straight out of GTSAM) is expressed in the keyframe's *body* axes.
* Optional range-calibration states, one per anchor ``j`` (scalars, ``gtsam`` doubles):
  ``B(j)`` an additive range bias, m, and ``S(j)`` a range scale error (dimensionless),
  each with a zero-mean Gaussian prior. The range model is::

      r = (1 + s_j) * || (t + R(yaw) @ l, z_tag) - a_j || + b_j + noise

  with ``l`` the tag's lever arm in the keyframe body frame (m), ``z_tag`` the tag height
  above the floor (m) and ``a_j`` the anchor's 3D world position (m). The height difference is
  always kept: a 3D range is never used as a 2D one.

Noise models
------------
Range factors use an isotropic sigma ``cfg.range_sigma_m`` wrapped in the M-estimator
``cfg.robust_kernel`` (``huber``/``cauchy``/``tukey`` with width ``cfg.robust_k`` in sigmas,
or ``none``); loop closures use the same kernel on a diagonal model. Odometry between factors
and the first-pose prior are plain Gaussians.

Solvers
-------
:meth:`PoseGraph.update` is one iSAM2 step (relinearisation threshold/skip from the config,
per state type: see ``_isam_params``). :meth:`PoseGraph.smoothed` is a batch
Levenberg-Marquardt over every factor (:func:`levenberg_marquardt`, driven from Python because
GTSAM's C++ optimizer is ~10x slower with Python ``CustomFactor`` callbacks on this build).

Bounded mode
------------
With ``window_keyframes`` set, once iSAM2 holds more than ``window_keyframes +
retire_batch_keyframes`` keyframes the oldest are retired in one step (:meth:`PoseGraph.update`,
:mod:`~slam_uav.slam.graph_window`): marginalised out of a fresh iSAM2 that keeps the newest
``window_keyframes``, their poses archived. Every query (:meth:`~PoseGraph.pose`,
:meth:`~PoseGraph.poses`, :attr:`~PoseGraph.indices`, ...) still covers every keyframe; a graph
that never outgrows the bound is exactly the unbounded one.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass

import gtsam
import numpy as np
from gtsam.symbol_shorthand import B, S, X

from slam_uav.config import FactorGraphConfig
from slam_uav.slam.graph_window import KeyframeArchive, marginalize

__all__ = [
    "GraphSize",
    "PoseGraph",
    "RangeResiduals",
    "levenberg_marquardt",
    "make_range_factor",
    "range_model",
    "robust_noise",
]

_KERNELS = {
    "huber": gtsam.noiseModel.mEstimator.Huber,
    "cauchy": gtsam.noiseModel.mEstimator.Cauchy,
    "tukey": gtsam.noiseModel.mEstimator.Tukey,
}


# --------------------------------------------------------------------------- range model


def range_model(
    pose_xy_yaw: np.ndarray,
    anchor_xyz: np.ndarray,
    tag_height_m: float,
    lever_arm_xy: np.ndarray,
    bias_m: float = 0.0,
    scale_error: float = 0.0,
) -> tuple[float, np.ndarray, float, float]:
    """Predicted range (m) and its Jacobians.

    Returns ``(r, H_pose (1, 3), dr/db, dr/ds)``: ``H_pose`` is w.r.t. the Pose2 tangent
    ``(xi_x, xi_y, xi_yaw)`` of GTSAM's retraction (body-frame translation, then yaw), ``dr/db``
    is 1 and ``dr/ds`` is the geometric 3D distance. At a zero horizontal distance the
    horizontal gradient is set to zero (the range is then stationary in x, y).
    """
    x, y, yaw = float(pose_xy_yaw[0]), float(pose_xy_yaw[1]), float(pose_xy_yaw[2])
    c, s = np.cos(yaw), np.sin(yaw)
    lx, ly = float(lever_arm_xy[0]), float(lever_arm_xy[1])
    # tag position in the world frame
    px = x + c * lx - s * ly
    py = y + s * lx + c * ly
    dx, dy = px - anchor_xyz[0], py - anchor_xyz[1]
    dz = tag_height_m - anchor_xyz[2]
    dist = float(np.sqrt(dx * dx + dy * dy + dz * dz))
    gain = 1.0 + scale_error
    h_pose = np.zeros((1, 3))
    if dist > 1e-12:
        ux, uy = gain * dx / dist, gain * dy / dist
        # d(tag)/d(xi_xy) = R(yaw); d(tag)/d(xi_yaw) = R(yaw) @ [-ly, lx]
        h_pose[0, 0] = ux * c + uy * s
        h_pose[0, 1] = -ux * s + uy * c
        h_pose[0, 2] = ux * (-s * lx - c * ly) + uy * (c * lx - s * ly)
    return gain * dist + bias_m, h_pose, 1.0, dist


def robust_noise(base: gtsam.noiseModel.Base, kernel: str, k: float) -> gtsam.noiseModel.Base:
    """Wrap ``base`` in the M-estimator ``kernel`` (width ``k`` in sigmas); ``none`` keeps it."""
    if kernel == "none":
        return base
    try:
        estimator = _KERNELS[kernel].Create(k)
    except KeyError:
        raise ValueError(f"unknown robust kernel '{kernel}'") from None
    return gtsam.noiseModel.Robust.Create(estimator, base)


def make_range_factor(
    pose_key: int,
    anchor_xyz: np.ndarray,
    range_m: float,
    tag_height_m: float,
    lever_arm_xy: np.ndarray,
    noise: gtsam.noiseModel.Base,
    bias_key: int | None = None,
    scale_key: int | None = None,
) -> gtsam.CustomFactor:
    """A 1D ``CustomFactor`` on ``pose_key`` (Pose2) and optional ``bias_key``/``scale_key``.

    Error ``= predicted - measured`` (m), see :func:`range_model`; the keys are ordered
    ``[pose, bias?, scale?]`` and the Jacobians are analytic.
    """
    anchor = np.asarray(anchor_xyz, dtype=float).reshape(3).copy()
    lever = np.asarray(lever_arm_xy, dtype=float).reshape(2).copy()
    r_meas, z_tag = float(range_m), float(tag_height_m)
    keys = [pose_key] + [k for k in (bias_key, scale_key) if k is not None]
    has_bias, has_scale = bias_key is not None, scale_key is not None

    def error(this: gtsam.CustomFactor, values: gtsam.Values, jac: list | None) -> np.ndarray:
        pose = values.atPose2(pose_key)
        bias = values.atDouble(bias_key) if has_bias else 0.0
        scale = values.atDouble(scale_key) if has_scale else 0.0
        pred, h_pose, h_bias, h_scale = range_model(
            np.array([pose.x(), pose.y(), pose.theta()]), anchor, z_tag, lever, bias, scale
        )
        if jac is not None:
            jac[0] = h_pose
            i = 1
            if has_bias:
                jac[i] = np.array([[h_bias]])
                i += 1
            if has_scale:
                jac[i] = np.array([[h_scale]])
        return np.array([pred - r_meas])

    return gtsam.CustomFactor(noise, keys, error)


# --------------------------------------------------------------------------- diagnostics


@dataclass(frozen=True)
class RangeResiduals:
    """Per range factor, at one estimate (arrays of equal length, factor insertion order).

    ``residual_m`` is measured minus predicted range (m, positive when the radio reads long),
    ``whitened`` is ``residual_m / range_sigma_m`` and ``weight`` the robust kernel's weight
    (1 = full influence, smaller = downweighted; all ones without a kernel).
    """

    index: np.ndarray
    anchor_id: np.ndarray
    range_m: np.ndarray
    residual_m: np.ndarray
    whitened: np.ndarray
    weight: np.ndarray

    def downweighted(self, below: float = 0.999) -> int:
        """Number of ranges whose robust weight is below ``below``."""
        return int(np.count_nonzero(self.weight < below))


@dataclass(frozen=True)
class GraphSize:
    """How big the pose graph is: ``keyframes`` ever added, ``graph_keyframes`` still
    variables of iSAM2 and ``factors`` in iSAM2 (removed ones not counted)."""

    keyframes: int
    graph_keyframes: int
    factors: int


@dataclass(frozen=True)
class _RangeRecord:
    index: int
    anchor_id: int
    range_m: float
    factor: gtsam.CustomFactor


# --------------------------------------------------------------------------- pose graph


class PoseGraph:
    """Incremental (iSAM2) planar pose graph with UWB ranges to known 3D anchors.

    Add the first pose, then keyframes (odometry between consecutive keyframes), ranges and
    loop closures; call :meth:`update` to fold everything pending into iSAM2 (one incremental
    step, roughly constant time). Keyframe indices are integers that strictly increase.

    ``anchors`` maps anchor id (integer >= 0) to its world position ``(3,)``, m.
    ``estimate_range_scale`` adds one range scale-error state per anchor with a zero-mean prior
    of ``range_scale_prior_sigma`` (dimensionless); it is a constructor option because
    :class:`FactorGraphConfig` has no field for it (yet). Bias states follow
    ``cfg.estimate_range_bias`` / ``cfg.range_bias_prior_sigma_m``.

    ``relinearize_window`` (keyframes, ``None`` = off) freezes the linearisation point of
    keyframes more than that many keyframes behind the newest one (iSAM2 ``noRelinKeys``);
    they are still optimised, on their last linearisation. Without it, relinearising an old
    keyframe re-eliminates the Bayes tree from that keyframe up to the root, and once that is
    65 % of the variables iSAM2 falls back to a batch step that relinearises every factor: a
    spike of O(K) Python range-factor calls. :meth:`smoothed` relinearises everything anyway.

    ``window_keyframes`` (``None`` = unbounded) and ``retire_batch_keyframes`` bound the
    graph (module docstring, "Bounded mode"): iSAM2 then holds between ``window_keyframes``
    and ``window_keyframes + retire_batch_keyframes`` keyframes, whatever the mission's length.
    """

    def __init__(
        self,
        cfg: FactorGraphConfig,
        anchors: Mapping[int, np.ndarray],
        *,
        estimate_range_scale: bool = False,
        range_scale_prior_sigma: float = 0.05,
        relinearize_window: int | None = None,
        window_keyframes: int | None = None,
        retire_batch_keyframes: int = 100,
    ) -> None:
        self.cfg = cfg
        self._anchors = {int(j): np.asarray(a, dtype=float).reshape(3) for j, a in anchors.items()}
        if any(j < 0 for j in self._anchors):
            raise ValueError("anchor ids must be >= 0 (they become gtsam symbol indices)")
        self._estimate_scale = bool(estimate_range_scale)
        self._scale_prior_sigma = float(range_scale_prior_sigma)
        self._isam = gtsam.ISAM2(_isam_params(cfg))
        self._pose_cache: dict[int, np.ndarray] = {}
        self._all = gtsam.NonlinearFactorGraph()
        self._new_factors = gtsam.NonlinearFactorGraph()
        self._new_values = gtsam.Values()
        self._pending: dict[int, np.ndarray] = {}  # initial guesses not yet in iSAM2
        self._times: dict[int, float] = {}
        self._last_index: int | None = None
        self._ranges: list[_RangeRecord] = []
        self._calibrated: set[int] = set()  # anchors whose calibration states exist
        self._range_noise = robust_noise(
            gtsam.noiseModel.Isotropic.Sigma(1, cfg.range_sigma_m), cfg.robust_kernel, cfg.robust_k
        )
        self._kernel = (
            None
            if cfg.robust_kernel == "none"
            else _KERNELS[cfg.robust_kernel].Create(cfg.robust_k)
        )
        self._smoothed: gtsam.Values | None = None
        if relinearize_window is not None and relinearize_window < 1:
            raise ValueError("relinearize_window must be >= 1 keyframe (or None)")
        self._relin_window = relinearize_window
        if window_keyframes is not None and window_keyframes < 2:
            raise ValueError("window_keyframes must be >= 2 keyframes (or None)")
        if retire_batch_keyframes < 1:
            raise ValueError("retire_batch_keyframes must be >= 1")
        self._window, self._retire_batch = window_keyframes, retire_batch_keyframes
        self._archive = KeyframeArchive()  # retired keyframes, poses frozen
        self._retired_new: list[int] = []  # retired since the last take_retired()
        self._range_count = 0
        self.rebase_ms: list[float] = []  # wall time of each retirement step (in update_ms)
        self._order: list[int] = []  # iSAM2's keyframe indices in insertion (= index) order
        self._frozen = gtsam.KeyList()  # keys whose linearisation point is frozen
        self._num_frozen = 0
        self.update_ms: list[float] = []
        self.last_result: gtsam.ISAM2Result | None = None  # of the latest iSAM2 step

    # ------------------------------------------------------------------ building the graph

    @property
    def num_keyframes(self) -> int:
        """Keyframes added so far (in iSAM2 and retired)."""
        return len(self._times) + len(self._archive)

    @property
    def num_ranges(self) -> int:
        """Range factors added so far (in iSAM2 and retired)."""
        return self._range_count

    def size(self) -> GraphSize:
        """The graph's size now (:class:`GraphSize`)."""
        factors = self._isam.getFactorsUnsafe().nrFactors() + self._new_factors.nrFactors()
        return GraphSize(self.num_keyframes, len(self._order), int(factors))

    def take_retired(self) -> list[int]:
        """Keyframes retired from iSAM2 since the last call, in index order (then forgotten)."""
        out, self._retired_new = self._retired_new, []
        return out

    def is_retired(self, index: int) -> bool:
        """Keyframe ``index`` has left iSAM2 (its pose is frozen)."""
        return index in self._archive

    @property
    def indices(self) -> np.ndarray:
        """Keyframe indices in increasing order (retired ones first)."""
        return np.concatenate([self._archive.indices, np.array(self._order, dtype=np.int64)])

    def times(self) -> np.ndarray:
        """Keyframe times (s) in index order."""
        live = np.array([self._times[i] for i in self._order], dtype=float)
        return np.concatenate([self._archive.times, live])

    def odometry_sigmas(self, delta_xy_yaw: np.ndarray) -> np.ndarray:
        """Default between-factor sigmas ``(m, m, rad)`` for a step: base + per-metre growth."""
        step_m = float(np.hypot(delta_xy_yaw[0], delta_xy_yaw[1]))
        sxy = self.cfg.odom_sigma_xy_m + self.cfg.odom_sigma_per_m * step_m
        return np.array([sxy, sxy, self.cfg.odom_sigma_yaw_rad])

    def add_first_pose(
        self,
        t: float,
        xy_yaw: np.ndarray,
        sigmas: np.ndarray | None = None,
        index: int = 0,
    ) -> None:
        """Anchor the graph: keyframe ``index`` at world pose ``xy_yaw`` with a Gaussian prior.

        ``sigmas`` (m, m, rad) are in the pose's body axes (GTSAM's tangent); the default is
        ``cfg.prior_sigma_xy_m`` / ``cfg.prior_sigma_yaw_rad``.
        """
        if self._last_index is not None:
            raise ValueError("the first pose has already been added")
        if sigmas is None:
            sxy, syaw = self.cfg.prior_sigma_xy_m, self.cfg.prior_sigma_yaw_rad
            sigmas = np.array([sxy, sxy, syaw])
        pose = _pose(xy_yaw)
        noise = gtsam.noiseModel.Diagonal.Sigmas(np.asarray(sigmas, dtype=float))
        self._add(gtsam.PriorFactorPose2(X(index), pose, noise))
        self._insert_pose(index, t, pose)

    def add_keyframe(
        self,
        index: int,
        t: float,
        delta_xy_yaw: np.ndarray,
        sigmas: np.ndarray | None = None,
    ) -> np.ndarray:
        """Add keyframe ``index`` at time ``t`` (s), ``delta_xy_yaw`` after the previous one.

        The increment is expressed in the previous keyframe's body frame (m, m, rad); its
        sigmas default to :meth:`odometry_sigmas`. The initial guess composes the increment
        onto the previous keyframe's current estimate; it is returned as ``(3,)``.
        """
        prev = self._require_previous(index)
        delta = _pose(delta_xy_yaw)
        if sigmas is None:
            sigmas = self.odometry_sigmas(delta_xy_yaw)
        noise = gtsam.noiseModel.Diagonal.Sigmas(np.asarray(sigmas, dtype=float))
        self._add(gtsam.BetweenFactorPose2(X(prev), X(index), delta, noise))
        guess = _pose(self.pose(prev)).compose(delta)
        self._insert_pose(index, t, guess)
        return _array(guess)

    def add_range(
        self,
        index: int,
        anchor_id: int,
        range_m: float,
        tag_height_m: float,
        lever_arm_xy: np.ndarray = (0.0, 0.0),
    ) -> None:
        """A UWB range (m) from the tag at keyframe ``index`` to anchor ``anchor_id``.

        ``tag_height_m`` is the tag's height above the floor when the range was taken (m);
        ``lever_arm_xy`` the tag's position in the keyframe's body frame at that time (m): the
        tag mounting offset plus any motion since the keyframe.
        """
        if index not in self._times:
            raise KeyError(f"keyframe {index} does not exist (or is retired)")
        anchor_id = int(anchor_id)
        if anchor_id not in self._anchors:
            raise KeyError(f"unknown anchor {anchor_id}")
        bias_key, scale_key = self._calibration_keys(anchor_id)
        factor = make_range_factor(
            X(index),
            self._anchors[anchor_id],
            range_m,
            tag_height_m,
            np.asarray(lever_arm_xy, dtype=float),
            self._range_noise,
            bias_key,
            scale_key,
        )
        self._add(factor)
        self._ranges.append(_RangeRecord(index, anchor_id, float(range_m), factor))
        self._range_count += 1

    def add_loop_closure(
        self,
        i: int,
        j: int,
        delta_xy_yaw: np.ndarray,
        sigmas: np.ndarray | None = None,
    ) -> None:
        """Relative pose of keyframe ``j`` in keyframe ``i``'s frame (m, m, rad), robust noise.

        ``sigmas`` default to the loop-closure-free odometry model of the config; the robust
        kernel is ``cfg.robust_kernel`` (a wrong closure is downweighted, not trusted).

        When one of the two is retired, the closure becomes a prior on the other at the
        retired keyframe's archived pose composed with the measurement (the map is taken as
        known); both retired: ``ValueError``.
        """
        for k in (i, j):
            if k not in self._times and k not in self._archive:
                raise KeyError(f"keyframe {k} does not exist")
        if sigmas is None:
            sigmas = self.odometry_sigmas(delta_xy_yaw)
        base = gtsam.noiseModel.Diagonal.Sigmas(np.asarray(sigmas, dtype=float))
        noise = robust_noise(base, self.cfg.robust_kernel, self.cfg.robust_k)
        delta = _pose(delta_xy_yaw)
        if i in self._archive and j in self._archive:
            raise ValueError(f"keyframes {i} and {j} are both retired")
        if i in self._archive:
            at = _pose(self._archive.pose(i)).compose(delta)
            self._add(gtsam.PriorFactorPose2(X(j), at, noise))
        elif j in self._archive:
            at = _pose(self._archive.pose(j)).compose(delta.inverse())
            self._add(gtsam.PriorFactorPose2(X(i), at, noise))
        else:
            self._add(gtsam.BetweenFactorPose2(X(i), X(j), delta, noise))

    # ------------------------------------------------------------------ solving

    def update(self, extra_iterations: int = 0) -> float:
        """Fold the pending factors and values into iSAM2: one incremental update.

        ``extra_iterations`` runs further (empty) iSAM2 steps. Returns the wall time, ms.
        """
        start = time.perf_counter()
        params = self._update_params()
        self.last_result = self._isam.update(self._new_factors, self._new_values, params)
        for _ in range(extra_iterations):
            self.last_result = self._isam.update(
                gtsam.NonlinearFactorGraph(), gtsam.Values(), params
            )
        self._new_factors = gtsam.NonlinearFactorGraph()
        self._new_values = gtsam.Values()
        self._pending.clear()
        self._smoothed = None
        self._pose_cache.clear()
        if self._window is not None and len(self._order) > self._window + self._retire_batch:
            self._retire(len(self._order) - self._window)
        ms = (time.perf_counter() - start) * 1e3
        self.update_ms.append(ms)
        return ms

    def _retire(self, count: int) -> None:
        """Retire the ``count`` oldest keyframes of iSAM2 (module docstring, "Bounded mode"):
        marginalise them at the current estimate into a fresh iSAM2 of the rest."""
        start = time.perf_counter()
        gone, self._order = self._order[:count], self._order[count:]
        estimate = self._isam.calculateEstimate()
        reduced = marginalize(self._all, estimate, [X(i) for i in gone])
        for i in gone:
            self._archive.add(i, self._times.pop(i), _array(estimate.atPose2(X(i))))
            estimate.erase(X(i))
        self._all = reduced.graph()
        self._isam = gtsam.ISAM2(_isam_params(self.cfg))
        self._frozen, self._num_frozen = gtsam.KeyList(), 0
        self.last_result = self._isam.update(self._all, estimate, self._update_params())
        first = self._order[0]
        self._ranges = [r for r in self._ranges if r.index >= first]
        self._retired_new.extend(gone)
        self.rebase_ms.append((time.perf_counter() - start) * 1e3)

    def pose(self, index: int) -> np.ndarray:
        """Current estimate of keyframe ``index`` ``(x m, y m, yaw rad)``, world frame.

        For a keyframe not yet passed to :meth:`update` this is its initial guess.
        """
        if index in self._pending:
            return self._pending[index].copy()
        if index in self._archive:
            return self._archive.pose(index)
        if index not in self._times:
            raise KeyError(f"keyframe {index} does not exist")
        # the flight controller asks for the newest keyframe at 120 Hz; iSAM2 changes only
        # in update(), which clears this
        cached = self._pose_cache.get(index)
        if cached is None:
            cached = self._pose_cache[index] = _array(self._isam.calculateEstimatePose2(X(index)))
        return cached.copy()

    def poses(self) -> np.ndarray:
        """All keyframe estimates ``(K, 3)`` in index order (the iSAM2 estimate; retired
        keyframes at their archived poses)."""
        return self._poses_from(self._current_values())

    def covariance(self, index: int, frame: str = "world") -> np.ndarray:
        """Marginal covariance ``(3, 3)`` of keyframe ``index`` (m^2, m*rad, rad^2).

        GTSAM returns it in the keyframe's body axes (its tangent). ``frame="world"`` rotates
        the position block into world x, y (``A @ P @ A.T`` with ``A = diag(R(yaw), 1)``);
        ``frame="body"`` returns GTSAM's matrix. Only for keyframes already updated and still
        in iSAM2.
        """
        if index in self._pending or index not in self._times:
            raise KeyError(f"keyframe {index} has no marginal yet (call update first)")
        cov = np.asarray(self._isam.marginalCovariance(X(index)), dtype=float)
        if frame == "body":
            return cov
        if frame != "world":
            raise ValueError("frame must be 'world' or 'body'")
        yaw = self.pose(index)[2]
        a = np.eye(3)
        a[:2, :2] = _rot(yaw)
        return a @ cov @ a.T

    def smoothed(self, max_iterations: int = 100) -> np.ndarray:
        """Batch Levenberg-Marquardt over the whole graph, started from the iSAM2 estimate.

        Returns the smoothed poses ``(K, 3)`` in index order; the solution is kept for
        :meth:`range_bias`, :meth:`residuals` and :meth:`total_error` with ``smoothed=True``.
        In bounded mode it smooths what iSAM2 holds (retired keyframes stay archived).
        """
        self._smoothed = levenberg_marquardt(self._all, self._current_values(), max_iterations)
        return self._poses_from(self._smoothed)

    def total_error(self, smoothed: bool = False) -> float:
        """The graph's nonlinear cost ``sum 0.5 * rho(whitened^2)`` at an estimate."""
        return float(self._all.error(self._values(smoothed)))

    def range_bias(self, anchor_id: int, smoothed: bool = False) -> float | None:
        """Estimated additive range bias of ``anchor_id`` (m), ``None`` when not estimated."""
        return self._calibration(B, anchor_id, smoothed)

    def range_scale_error(self, anchor_id: int, smoothed: bool = False) -> float | None:
        """Estimated range scale error ``s`` (``r = (1 + s) d + b``), ``None`` if not estimated."""
        return self._calibration(S, anchor_id, smoothed)

    def residuals(self, smoothed: bool = False) -> RangeResiduals:
        """Range residuals at the iSAM2 (or smoothed) estimate, for diagnostics."""
        values = self._values(smoothed)
        n = len(self._ranges)
        residual = np.empty(n)
        for k, rec in enumerate(self._ranges):
            residual[k] = -float(rec.factor.unwhitenedError(values)[0])
        whitened = residual / self.cfg.range_sigma_m
        if self._kernel is None:
            weight = np.ones(n)
        else:
            weight = np.array([self._kernel.weight(abs(w)) for w in whitened])
        return RangeResiduals(
            index=np.array([r.index for r in self._ranges], dtype=int),
            anchor_id=np.array([r.anchor_id for r in self._ranges], dtype=int),
            range_m=np.array([r.range_m for r in self._ranges], dtype=float),
            residual_m=residual,
            whitened=whitened,
            weight=weight,
        )

    # ------------------------------------------------------------------ internals

    def _add(self, factor: gtsam.NonlinearFactor) -> None:
        self._new_factors.add(factor)
        self._all.add(factor)
        self._smoothed = None

    def _update_params(self) -> gtsam.ISAM2UpdateParams:
        params = gtsam.ISAM2UpdateParams()
        if self._relin_window is not None:
            while self._num_frozen < len(self._order) - self._relin_window:
                self._frozen.push_back(X(self._order[self._num_frozen]))
                self._num_frozen += 1
            params.noRelinKeys = self._frozen
        return params

    def _insert_pose(self, index: int, t: float, pose: gtsam.Pose2) -> None:
        self._order.append(index)
        self._new_values.insert(X(index), pose)
        self._pending[index] = _array(pose)
        self._times[index] = float(t)
        self._last_index = index
        self._smoothed = None

    def _require_previous(self, index: int) -> int:
        if self._last_index is None:
            raise ValueError("add_first_pose must come before add_keyframe")
        if index <= self._last_index:
            raise ValueError(f"keyframe index {index} must exceed {self._last_index}")
        return self._last_index

    def _calibration_keys(self, anchor_id: int) -> tuple[int | None, int | None]:
        """Keys of the anchor's bias/scale states, created (with priors) on first use."""
        with_bias, with_scale = self.cfg.estimate_range_bias, self._estimate_scale
        if anchor_id not in self._calibrated:
            self._calibrated.add(anchor_id)
            if with_bias:
                self._add_scalar(B(anchor_id), self.cfg.range_bias_prior_sigma_m)
            if with_scale:
                self._add_scalar(S(anchor_id), self._scale_prior_sigma)
        return (B(anchor_id) if with_bias else None, S(anchor_id) if with_scale else None)

    def _add_scalar(self, key: int, prior_sigma: float) -> None:
        noise = gtsam.noiseModel.Isotropic.Sigma(1, prior_sigma)
        self._add(gtsam.PriorFactorDouble(key, 0.0, noise))
        self._new_values.insert(key, 0.0)

    def _calibration(self, symbol, anchor_id: int, smoothed: bool) -> float | None:
        key = symbol(int(anchor_id))
        values = self._values(smoothed)
        return float(values.atDouble(key)) if values.exists(key) else None

    def _current_values(self) -> gtsam.Values:
        """iSAM2 estimate plus the initial guesses of anything still pending."""
        values = self._isam.calculateEstimate()
        values.insert(self._new_values)
        return values

    def _values(self, smoothed: bool) -> gtsam.Values:
        if smoothed:
            if self._smoothed is None:
                raise RuntimeError("call smoothed() first")
            return self._smoothed
        return self._current_values()

    def _poses_from(self, values: gtsam.Values) -> np.ndarray:
        live = np.array([_array(values.atPose2(X(i))) for i in self._order]).reshape(-1, 3)
        return np.vstack([self._archive.poses, live])


def levenberg_marquardt(
    graph: gtsam.NonlinearFactorGraph,
    initial: gtsam.Values,
    max_iterations: int = 100,
    relative_tol: float = 1e-6,
    lambda_initial: float = 1e-5,
) -> gtsam.Values:
    """Levenberg-Marquardt (damping ``lambda * I``) written on GTSAM's linear solver.

    The same algorithm as ``gtsam.LevenbergMarquardtOptimizer`` with identity damping, but
    driven from Python: on this build the C++ optimizer runs ~10x slower than its own
    ``linearize`` + ``optimize`` pieces when the graph holds Python ``CustomFactor``s (measured
    0.8 s against 0.09 s per Gauss-Newton step for 1000 poses and 4000 ranges). Stops when the
    cost changes by less than ``relative_tol`` (relative) or after ``max_iterations``.
    """
    values = initial
    cost = graph.error(values)
    dims = _tangent_dims(values)
    lam = lambda_initial
    for _ in range(max_iterations):
        linear = graph.linearize(values)
        while True:
            damped = linear.clone()
            for key, dim in dims:
                damped.add(key, np.sqrt(lam) * np.eye(dim), np.zeros(dim), _unit(dim))
            trial = values.retract(damped.optimize())
            trial_cost = graph.error(trial)
            if trial_cost <= cost:
                break
            lam *= 10.0
            if lam > 1e10:
                return values
        converged = cost - trial_cost <= relative_tol * max(cost, 1e-12)
        values, cost = trial, trial_cost
        lam = max(lam / 10.0, 1e-12)
        if converged:
            break
    return values


def _tangent_dims(values: gtsam.Values) -> list[tuple[int, int]]:
    zeros = values.zeroVectors()
    keys = list(values.keys())  # gtsam.Values is not iterable
    return [(int(k), int(zeros.at(k).shape[0])) for k in keys]


def _unit(dim: int) -> gtsam.noiseModel.Unit:
    return gtsam.noiseModel.Unit.Create(dim)


# Relinearisation thresholds per state type. A range is exactly linear in its bias, so a bias
# is never relinearised (that would redo every range factor of the anchor and re-eliminate the
# whole Bayes tree, which holds the bias at its root: an O(K) spike). A scale error enters as
# (1 + s) * d(x): linearised at a stale s the model misses only s * J * dx, below 5 mm for a
# 5 % scale step and a pose step under the 0.1 relinearisation threshold; 5 % keeps those
# full re-eliminations to the first few updates.
_BIAS_RELINEARIZE = 1e9
_SCALE_RELINEARIZE = 0.05


def _isam_params(cfg: FactorGraphConfig) -> gtsam.ISAM2Params:
    thresholds = gtsam.ISAM2ThresholdMap()
    thresholds.insert(("x", np.full(3, cfg.relinearize_threshold)))
    thresholds.insert(("b", np.array([_BIAS_RELINEARIZE])))
    thresholds.insert(("s", np.array([_SCALE_RELINEARIZE])))
    params = gtsam.ISAM2Params()
    params.setRelinearizeThreshold(thresholds)
    params.relinearizeSkip = cfg.relinearize_skip
    return params


def _pose(xy_yaw: np.ndarray) -> gtsam.Pose2:
    v = np.asarray(xy_yaw, dtype=float).reshape(3)
    return gtsam.Pose2(float(v[0]), float(v[1]), float(v[2]))


def _array(pose: gtsam.Pose2) -> np.ndarray:
    return np.array([pose.x(), pose.y(), pose.theta()])


def _rot(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])
