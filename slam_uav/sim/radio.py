"""The radio link between vehicles: range, walls, latency, loss and bandwidth, message by message.

A sensor-like model of the channel (the messages themselves and what they carry are the
team's, :mod:`slam_uav.team`): every message is a ``bytes`` payload and is counted.

* **Send queue and bandwidth.** Each sender transmits one message after another at
  ``bandwidth_bps``: a message sent at ``t`` starts when the sender's previous one has left
  and is on the air for ``8 * len(payload) / bandwidth_bps`` s. A message that does not fit
  in the sender's queue (``queue_limit_bytes`` waiting) is dropped at once.
* **Link budget** at the end of the transmission, from the senders' and receivers' true
  positions then: the straight line may cross ``k`` walls (counted by ``walls_between``, a
  ray test against the world in the simulator), each costing ``wall_attenuation`` dB, so the
  range is ``range_m * 10 ** (-k * W / (10 * path_loss_exponent))``
  (:class:`~slam_uav.config.CommsConfig` says where the defaults come from). Out of range:
  dropped.
* **Loss**: in range, a message is lost with ``loss_probability`` (the channel's own seeded
  generator, one draw per receiver), else delivered ``latency_s`` after it left the air.
* **Outage** (a ``comms_loss`` fault, :mod:`slam_uav.sim.faults`): a message that would
  leave the air or arrive while ``outage(end, arrival)`` says the link is down is dropped
  (``dropped_comms_loss``; counted only once it happened, so a clean run's counters are
  today's). Decided before the loss draw, which it does not take.

A broadcast (``dst=None``) is one transmission that each teammate receives or not on its own.
Delivery is in order of arrival time, ties in order of sending. Frames: world, m; times: sim
s.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from slam_uav.config import CommsConfig
from slam_uav.sim.collision_groups import SENSOR_RAY_MASK

WallCounter = Callable[[np.ndarray, np.ndarray], int]
"""``walls_between(a_xyz, b_xyz)``: how many walls the straight segment crosses."""
Outage = Callable[[float, float], bool]
"""``outage(t0, t1)``: whether the link is down at some time in ``[t0, t1]`` (sim s)."""
MAX_WALL_HITS = 32
"""Hits asked of one ray test at most (a link through more walls is long out of range)."""


class RayWallCounter:
    """``walls_between`` by ray tests in a pybullet client: every surface the segment meets
    (``reportHitNumber``), ``faces_per_solid`` to a solid. The ray scene's triangle mesh
    reports the face a ray enters a wall by and the one it leaves by (2); the physics
    client's primitive shapes report only the entry (1)."""

    def __init__(self, client: int, faces_per_solid: int) -> None:
        self.client = client
        self.faces_per_solid = faces_per_solid

    def __call__(self, a_xyz: np.ndarray, b_xyz: np.ndarray) -> int:
        a, b = np.asarray(a_xyz, dtype=float).tolist(), np.asarray(b_xyz, dtype=float).tolist()
        if a == b:
            return 0
        faces = 0
        for k in range(MAX_WALL_HITS):
            hit = p.rayTestBatch(
                [a],
                [b],
                reportHitNumber=k,
                collisionFilterMask=SENSOR_RAY_MASK,
                physicsClientId=self.client,
            )[0]
            if hit[0] < 0:
                break
            faces += 1
        return -(-faces // self.faces_per_solid)


@dataclass(frozen=True)
class Delivery:
    """A message as a receiver gets it: who sent it, when it was sent and arrived, s."""

    src: int
    dst: int
    sent_t: float
    arrival_t: float
    payload: bytes


@dataclass
class LinkStats:
    """What the channel carried: messages handed to it and their bytes (a broadcast is one
    message), and their fates, counted per receiver (delivered or dropped, and why)."""

    messages_sent: int = 0
    bytes_sent: int = 0
    messages_delivered: int = 0
    messages_dropped: int = 0
    dropped_out_of_range: int = 0
    dropped_lost: int = 0
    dropped_queue_full: int = 0
    dropped_comms_loss: int = 0

    def as_dict(self) -> dict[str, int]:
        """The counters; ``dropped_comms_loss`` only once a comms fault dropped something."""
        out = dict(self.__dict__)
        if not out["dropped_comms_loss"]:
            del out["dropped_comms_loss"]
        return out


@dataclass(order=True)
class _OnAir:
    end_t: float
    seq: int
    src: int = field(compare=False)
    dst: int | None = field(compare=False)
    sent_t: float = field(compare=False)
    payload: bytes = field(compare=False)


class RadioChannel:
    """The shared medium of ``n_vehicles`` radios; see the module docstring."""

    def __init__(
        self,
        cfg: CommsConfig,
        n_vehicles: int,
        walls_between: WallCounter,
        seed: int,
        outage: Outage | None = None,
    ) -> None:
        self.cfg = cfg
        self.outage = outage
        self.n = n_vehicles
        self.walls_between = walls_between
        self.rng = np.random.default_rng(seed)
        self.stats = LinkStats()
        self._free_at = [0.0] * n_vehicles  # when each sender's transmitter is free
        self._on_air: list[_OnAir] = []  # heap by end of transmission
        self._arrivals: list[tuple[float, int, int, Delivery]] = []  # by arrival, send order
        self._seq = 0

    def send(self, t: float, src: int, dst: int | None, payload: bytes) -> bool:
        """Queue ``payload`` from vehicle ``src`` to ``dst`` (None: every other vehicle) at
        sim time ``t``; False when the send queue was full (the message is dropped)."""
        size = len(payload)
        self.stats.messages_sent += 1
        self.stats.bytes_sent += size
        start = max(t, self._free_at[src])
        waiting_bytes = (start - t) * self.cfg.bandwidth_bps / 8.0
        if waiting_bytes + size > self.cfg.queue_limit_bytes:
            self._drop("dropped_queue_full")
            return False
        end = start + 8.0 * size / self.cfg.bandwidth_bps
        self._free_at[src] = end
        heapq.heappush(self._on_air, _OnAir(end, self._seq, src, dst, t, bytes(payload)))
        self._seq += 1
        return True

    def step(self, t: float, positions_xyz: Sequence[np.ndarray]) -> None:
        """Decide the fate of every message whose transmission ended by ``t``, with the
        vehicles' true positions now (world m, one (3,) per vehicle)."""
        while self._on_air and self._on_air[0].end_t <= t:
            msg = heapq.heappop(self._on_air)
            receivers = range(self.n) if msg.dst is None else (msg.dst,)
            for dst in receivers:
                if dst != msg.src:
                    self._link(msg, dst, positions_xyz)

    def receive(self, t: float, dst: int) -> list[Delivery]:
        """The messages vehicle ``dst`` has received by ``t`` (each once), oldest first."""
        mine, rest = [], []
        while self._arrivals and self._arrivals[0][0] <= t:
            item = heapq.heappop(self._arrivals)
            (mine if item[3].dst == dst else rest).append(item)
        for item in rest:
            heapq.heappush(self._arrivals, item)
        return [d for *_, d in mine]

    def in_flight(self) -> int:
        """Messages handed to the channel whose fate is not decided yet (queued or on the
        air; a broadcast counts once)."""
        return len(self._on_air)

    def in_range(self, a_xyz: np.ndarray, b_xyz: np.ndarray) -> bool:
        """Whether the link budget closes between two positions (world m)."""
        a, b = np.asarray(a_xyz, dtype=float), np.asarray(b_xyz, dtype=float)
        d = float(np.linalg.norm(b - a))
        if d > self.cfg.range_m:
            return False  # walls only shorten the range: no ray test needed
        walls = self.walls_between(a, b) if self.cfg.wall_attenuation > 0.0 else 0
        exponent = -walls * self.cfg.wall_attenuation / (10.0 * self.cfg.path_loss_exponent)
        return d <= self.cfg.range_m * math.pow(10.0, exponent)

    def _link(self, msg: _OnAir, dst: int, positions_xyz: Sequence[np.ndarray]) -> None:
        if not self.in_range(positions_xyz[msg.src], positions_xyz[dst]):
            self._drop("dropped_out_of_range")
            return
        arrival = msg.end_t + self.cfg.latency_s
        if self.outage is not None and self.outage(msg.end_t, arrival):
            self._drop("dropped_comms_loss")
            return
        if self.rng.random() < self.cfg.loss_probability:
            self._drop("dropped_lost")
            return
        delivery = Delivery(msg.src, dst, msg.sent_t, arrival, msg.payload)
        heapq.heappush(self._arrivals, (arrival, msg.seq, dst, delivery))
        self.stats.messages_delivered += 1

    def _drop(self, reason: str) -> None:
        self.stats.messages_dropped += 1
        setattr(self.stats, reason, getattr(self.stats, reason) + 1)
