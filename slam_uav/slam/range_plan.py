"""Range-only SLAM's plan: keyframes along an odometry path and the ranges associated to them.

Keyframes are chosen by the shared :class:`~slam_uav.slam.odometry.KeyframeSelector` (the live
pipeline's rule), plus the path's last sample so that every range has a keyframe at or after
it. Each range goes to the keyframe nearest in time; the odometry motion between that keyframe
and the range's time is its *lever arm* (the tag's position in the keyframe's body frame).
Everything here is in the odometry frame (no world frame yet).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slam_uav.config import KeyframeConfig
from slam_uav.slam.odometry import KeyframeSelector
from slam_uav.slam.odometry_path import OdometryPath

__all__ = ["RangePlan", "keyframe_indices", "make_plan"]


@dataclass(frozen=True)
class RangePlan:
    """Keyframes and range association, all in the odometry frame (no world frame yet)."""

    kf_t: np.ndarray  # (K,) s
    kf_odom: np.ndarray  # (K, 3) keyframe poses in the odometry frame, m, m, rad
    range_kf: np.ndarray  # (M,) keyframe each range is associated with
    range_lever: np.ndarray  # (M, 2) tag position at the range time, keyframe body frame, m
    range_beacon: np.ndarray  # (M,) beacon id
    range_m: np.ndarray  # (M,) m
    range_t: np.ndarray  # (M,) s
    range_step: np.ndarray  # (M,) keyframe step at which the range is available


def keyframe_indices(path: OdometryPath, cfg: KeyframeConfig) -> np.ndarray:
    """Indices into ``path`` of the keyframes (sample 0 first, the last sample last)."""
    keep = KeyframeSelector.select_indices(cfg, path.t, path.pose)
    if keep[-1] != len(path.t) - 1:
        keep = np.append(keep, len(path.t) - 1)
    return keep


def make_plan(
    path: OdometryPath,
    cfg: KeyframeConfig,
    range_t: np.ndarray,
    range_beacon_id: np.ndarray,
    range_m: np.ndarray,
) -> RangePlan:
    """Pick keyframes and associate every range (times ``range_t`` s, sorted; beacon ids;
    ranges m) with the keyframe nearest in time."""
    kf = keyframe_indices(path, cfg)
    kf_t, kf_odom = path.t[kf], path.pose[kf]
    rt = range_t
    hi = np.clip(np.searchsorted(kf_t, rt), 1, len(kf_t) - 1)
    lo = hi - 1
    nearest = np.where(np.abs(rt - kf_t[lo]) <= np.abs(kf_t[hi] - rt), lo, hi)
    if len(kf_t) == 1:
        nearest = np.zeros_like(rt, dtype=int)
    tag = path.xy_at(rt)
    pose = kf_odom[nearest]
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    dx, dy = tag[:, 0] - pose[:, 0], tag[:, 1] - pose[:, 1]
    lever = np.column_stack((c * dx + s * dy, -s * dx + c * dy))
    # a range is available at the first keyframe at or after its time
    step = np.clip(np.searchsorted(kf_t, rt, side="left"), 0, len(kf_t) - 1)
    return RangePlan(
        kf_t=kf_t,
        kf_odom=kf_odom,
        range_kf=nearest.astype(int),
        range_lever=lever,
        range_beacon=range_beacon_id.astype(int),
        range_m=range_m.astype(float),
        range_t=rt.astype(float),
        range_step=np.maximum(step, nearest).astype(int),
    )
