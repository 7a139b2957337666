"""What teammates tell each other, as the bytes the radio carries.

Three kinds, each a frozen dataclass with :meth:`to_bytes` and read back by :func:`decode`:

* :class:`StateReport` — where a vehicle is (its estimate), the goal it has claimed and how
  many of each vehicle's shared scans it holds without a gap (``held``, the acknowledgement
  a sender resends a backlog by);
* :class:`KeyframeScan` — one keyframe's scan (its returns in the body frame, as the
  estimator keeps them for its own rebuilds) with the pose it was integrated at (map sharing
  sends scans, not grids, so that a receiver can re-integrate them when poses improve);
* :class:`PoseCorrections` — new poses of earlier keyframes after the sender's graph
  re-optimised.

Layout: one tag byte, a little-endian ``struct`` header, then the arrays' raw bytes (scan
points as float32 pairs, 8 bytes a return; poses as float64). Frames: the shared
(UWB anchor) world frame, m / rad; times are sim s.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

_STATE = struct.Struct("<BHdddd?ddB")  # tag, vehicle, t, x, y, yaw, has goal, goal x, y, n
_HELD = struct.Struct("<I")  # then one count per vehicle
_SCAN = struct.Struct("<BHIddddI")  # tag, vehicle, keyframe, t, x, y, yaw, points
_CORR = struct.Struct("<BHI")  # tag, vehicle, count
TAG_STATE, TAG_SCAN, TAG_CORRECTIONS = 1, 2, 3


@dataclass(frozen=True)
class StateReport:
    vehicle: int
    t: float
    pose_xyyaw: tuple[float, float, float]
    goal_xy: tuple[float, float] | None
    held: tuple[int, ...] = ()  # per vehicle id: its scans 0 .. held - 1 are all here

    def to_bytes(self) -> bytes:
        goal = self.goal_xy if self.goal_xy is not None else (0.0, 0.0)
        head = _STATE.pack(
            TAG_STATE,
            self.vehicle,
            self.t,
            *self.pose_xyyaw,
            self.goal_xy is not None,
            *goal,
            len(self.held),
        )
        return head + np.asarray(self.held, dtype="<u4").tobytes()


@dataclass(frozen=True, eq=False)
class KeyframeScan:
    vehicle: int
    keyframe: int
    t: float
    pose_xyyaw: tuple[float, float, float]
    points_body_xy: np.ndarray  # (N, 2) returns in the body frame, m (float32 on the air)

    def to_bytes(self) -> bytes:
        pts = np.ascontiguousarray(self.points_body_xy, dtype="<f4").reshape(-1, 2)
        head = _SCAN.pack(TAG_SCAN, self.vehicle, self.keyframe, self.t, *self.pose_xyyaw, len(pts))
        return head + pts.tobytes()


@dataclass(frozen=True, eq=False)
class PoseCorrections:
    vehicle: int
    keyframes: np.ndarray  # (K,) int
    poses_xyyaw: np.ndarray  # (K, 3) float

    def to_bytes(self) -> bytes:
        ids = np.ascontiguousarray(self.keyframes, dtype="<u4")
        poses = np.ascontiguousarray(self.poses_xyyaw, dtype="<f8").reshape(-1, 3)
        if len(ids) != len(poses):
            raise ValueError("one pose per keyframe")
        return _CORR.pack(TAG_CORRECTIONS, self.vehicle, len(ids)) + ids.tobytes() + poses.tobytes()


Message = StateReport | KeyframeScan | PoseCorrections


def decode(payload: bytes) -> Message:
    """The message ``payload`` holds; ValueError if it is not one."""
    if not payload:
        raise ValueError("empty message")
    tag = payload[0]
    try:
        if tag == TAG_STATE:
            _, vehicle, t, x, y, yaw, has_goal, gx, gy, n = _STATE.unpack_from(payload)
            if len(payload) != _STATE.size + _HELD.size * n:
                raise ValueError("state report length does not match its vehicle count")
            held = np.frombuffer(payload, dtype="<u4", count=n, offset=_STATE.size)
            goal = (gx, gy) if has_goal else None
            return StateReport(vehicle, t, (x, y, yaw), goal, tuple(int(h) for h in held))
        if tag == TAG_SCAN:
            _, vehicle, keyframe, t, x, y, yaw, n = _SCAN.unpack_from(payload)
            if len(payload) != _SCAN.size + 8 * n:
                raise ValueError("scan length does not match its point count")
            pts = np.frombuffer(payload, dtype="<f4", count=2 * n, offset=_SCAN.size)
            return KeyframeScan(vehicle, keyframe, t, (x, y, yaw), pts.reshape(n, 2).copy())
        if tag == TAG_CORRECTIONS:
            _, vehicle, k = _CORR.unpack_from(payload)
            if len(payload) != _CORR.size + 4 * k + 24 * k:
                raise ValueError("corrections length does not match their count")
            ids = np.frombuffer(payload, dtype="<u4", count=k, offset=_CORR.size)
            poses = np.frombuffer(payload, dtype="<f8", count=3 * k, offset=_CORR.size + 4 * k)
            return PoseCorrections(vehicle, ids.astype(np.int64), poses.reshape(k, 3).copy())
    except struct.error as exc:
        raise ValueError(f"truncated message: {exc}") from None
    raise ValueError(f"not a team message (tag {tag}, {len(payload)} bytes)")
