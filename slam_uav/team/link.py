"""One vehicle's side of the team protocol: what it sends, what it keeps of what it heard.

Every ``state_period_s`` a vehicle broadcasts a :class:`~slam_uav.team.messages.StateReport`
(its estimated pose, its claimed goal, and per vehicle how many of that vehicle's shared scans
it holds without a gap: the acknowledgement). Every ``share_period_s`` it broadcasts the
keyframes its estimator made since the last share, as
:class:`~slam_uav.team.messages.KeyframeScan` numbered 0, 1, 2, ... in the order shared (the
team's sequence numbers, not the estimator's indices), at their current poses, and a
:class:`~slam_uav.team.messages.PoseCorrections` of the shared keyframes whose pose moved more
than ``correction_min_m`` since it was last sent; every ``full_refresh_s`` all shared poses
again (a correction lost on the way is repaired by the next refresh).

Catch-up without loss or double integration: a teammate whose acknowledgement stays behind
the scans broadcast ``resend_after_s`` ago gets the missing ones again, unicast, up to
``resend_batch`` at a time and at their newest poses; the receiving
:class:`~slam_uav.team.map_sharing.SharedMap` integrates each (vehicle, number) once and
counts the rest as duplicates. The vehicle's own keyframes enter its shared map directly.

Scans are shared only by a vehicle whose map frame is the shared (UWB anchor) world frame
(``share_scans``); state reports are sent from take-off on (the mission gives their frame).
Frames: world, m / rad; times: sim s.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from slam_uav.config import GridConfig, TeamConfig
from slam_uav.team.map_sharing import SharedMap
from slam_uav.team.messages import KeyframeScan, PoseCorrections, StateReport, decode

Outgoing = tuple[int | None, bytes]
"""A message to send: destination vehicle (None: broadcast) and its bytes."""
MAX_POSES_PER_MESSAGE = 4096
"""Pose corrections are split into messages of at most this many keyframes (~115 kB)."""


@dataclass
class Teammate:
    """The last state report heard from one teammate."""

    t: float
    heard_t: float
    pose_xyyaw: tuple[float, float, float]
    goal_xy: tuple[float, float] | None
    held: tuple[int, ...]


@dataclass(frozen=True)
class OwnKeyframes:
    """The vehicle's keyframes as its estimator has them now (world frame)."""

    indices: np.ndarray  # (K,) estimator indices, ascending
    times_s: np.ndarray  # (K,)
    poses: np.ndarray  # (K, 3)
    points_of: Callable[[int], np.ndarray]  # estimator index -> (N, 2) body-frame returns


class TeamLink:
    """Vehicle ``me`` of ``n``; see the module docstring."""

    def __init__(
        self, me: int, n: int, cfg: TeamConfig, grid_cfg: GridConfig, rebuild_shift_m: float
    ) -> None:
        self.me, self.n, self.cfg = me, n, cfg
        self.shared = SharedMap(grid_cfg, rebuild_shift_m)
        self.teammates: dict[int, Teammate] = {}
        self._seq_of: dict[int, int] = {}  # estimator index -> sequence number
        self._index_of: list[int] = []  # sequence number -> estimator index
        self._first_sent_t: list[float] = []  # when each was first broadcast
        self._kf_t: list[float] = []  # the keyframe's own time
        self._sent_pose: list[np.ndarray] = []  # pose last broadcast, per sequence number
        self._received: list[set[int]] = [set() for _ in range(n)]
        self._held = [0] * n  # contiguous prefix of each vehicle's sequence numbers held
        self._last_resend_t = [-np.inf] * n
        self._next_state_t = 0.0
        self._next_share_t = 0.0
        self._next_refresh_t = cfg.full_refresh_s
        self.resent = 0
        self.received_messages = 0

    # ------------------------------------------------------------------ sending

    def publish(
        self,
        t: float,
        pose_xyyaw: np.ndarray,
        goal_xy: np.ndarray | None,
        own: Callable[[], OwnKeyframes],
        share_scans: bool = True,
    ) -> list[Outgoing]:
        """The messages due at ``t``; ``own`` is called only when a share is due (never
        without ``share_scans``: a vehicle not yet in the shared frame only reports)."""
        out: list[Outgoing] = []
        if share_scans and t >= self._next_share_t:
            self._next_share_t = t + self.cfg.share_period_s
            kfs = own()
            out += self._share_new(t, kfs)
            out += self._corrections(t, kfs)
            out += self._resend(t, kfs)
        if t >= self._next_state_t:
            self._next_state_t = t + self.cfg.state_period_s
            self._held[self.me] = len(self._index_of)
            goal = None if goal_xy is None else (float(goal_xy[0]), float(goal_xy[1]))
            pose = tuple(float(v) for v in pose_xyyaw)
            report = StateReport(self.me, t, pose, goal, tuple(self._held))
            out.append((None, report.to_bytes()))
        return out

    def _share_new(self, t: float, kfs: OwnKeyframes) -> list[Outgoing]:
        out: list[Outgoing] = []
        for i, t_kf, pose in zip(kfs.indices.tolist(), kfs.times_s, kfs.poses, strict=True):
            if i in self._seq_of:
                continue
            seq = len(self._index_of)
            self._seq_of[i] = seq
            self._index_of.append(i)
            self._first_sent_t.append(t)
            self._kf_t.append(float(t_kf))
            self._sent_pose.append(np.asarray(pose, dtype=float).copy())
            msg = KeyframeScan(self.me, seq, float(t_kf), tuple(map(float, pose)), kfs.points_of(i))
            payload = msg.to_bytes()
            self.shared.add(decode(payload))  # as a teammate will have it (float32)
            out.append((None, payload))
        return out

    def _current_poses(self, kfs: OwnKeyframes) -> np.ndarray:
        """(S, 3) current pose of every shared keyframe, by sequence number."""
        pos = {i: k for k, i in enumerate(kfs.indices.tolist())}
        rows = [
            kfs.poses[pos[i]] if i in pos else self._sent_pose[s]
            for s, i in enumerate(self._index_of)
        ]
        return np.array(rows).reshape(-1, 3)

    def _corrections(self, t: float, kfs: OwnKeyframes) -> list[Outgoing]:
        if not self._index_of:
            return []
        now = self._current_poses(kfs)
        sent = np.array(self._sent_pose)
        if t >= self._next_refresh_t:
            self._next_refresh_t = t + self.cfg.full_refresh_s
            moved = np.ones(len(now), dtype=bool)
        else:
            moved = np.hypot(*(now[:, :2] - sent[:, :2]).T) > self.cfg.correction_min_m
        seqs = np.flatnonzero(moved)
        if len(seqs) == 0:
            return []
        for s in seqs.tolist():
            self._sent_pose[s] = now[s].copy()
        out: list[Outgoing] = []
        for first in range(0, len(seqs), MAX_POSES_PER_MESSAGE):
            part = seqs[first : first + MAX_POSES_PER_MESSAGE]
            msg = PoseCorrections(self.me, part, now[part])
            self.shared.correct(msg)
            out.append((None, msg.to_bytes()))
        return out

    def _resend(self, t: float, kfs: OwnKeyframes) -> list[Outgoing]:
        """Unicast the scans a teammate has not acknowledged in time (at their newest poses)."""
        out: list[Outgoing] = []
        shared = len(self._index_of)
        for j, mate in sorted(self.teammates.items()):
            have = mate.held[self.me] if self.me < len(mate.held) else 0
            if have >= shared or t - self._first_sent_t[have] < self.cfg.resend_after_s:
                continue
            if t - self._last_resend_t[j] < self.cfg.resend_after_s:
                continue
            self._last_resend_t[j] = t
            now = None
            for seq in range(have, min(shared, have + self.cfg.resend_batch)):
                if now is None:
                    now = self._current_poses(kfs)
                i = self._index_of[seq]
                pose = tuple(map(float, now[seq]))
                msg = KeyframeScan(self.me, seq, self._kf_t[seq], pose, kfs.points_of(i))
                out.append((j, msg.to_bytes()))
                self.resent += 1
        return out

    # ------------------------------------------------------------------ receiving

    def receive(self, t: float, payloads: list[bytes]) -> None:
        """Take the messages delivered by ``t`` (oldest first)."""
        for payload in payloads:
            msg = decode(payload)
            self.received_messages += 1
            if isinstance(msg, StateReport):
                self.teammates[msg.vehicle] = Teammate(
                    msg.t, t, msg.pose_xyyaw, msg.goal_xy, msg.held
                )
            elif isinstance(msg, KeyframeScan):
                self.shared.add(msg)
                self._note_received(msg.vehicle, msg.keyframe)
            else:
                self.shared.correct(msg)

    def _note_received(self, vehicle: int, seq: int) -> None:
        got = self._received[vehicle]
        got.add(seq)
        while self._held[vehicle] in got:
            got.discard(self._held[vehicle])
            self._held[vehicle] += 1

    # ------------------------------------------------------------------ what the planner sees

    def fresh_teammates(self, t: float) -> list[tuple[int, Teammate]]:
        """Teammates heard from within ``stale_after_s``, by id."""
        horizon = self.cfg.stale_after_s
        return [(j, m) for j, m in sorted(self.teammates.items()) if t - m.heard_t <= horizon]
