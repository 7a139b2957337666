"""The run's fault schedule: which faults are in effect at a time, what they do, what they did.

The ``faults`` config section (:class:`~slam_uav.config.FaultEvent` and its kinds, also from
``--fault KIND@T[:ARGS]``) lists timed events. :class:`FaultSchedule` turns each into an
:class:`ActiveFault` that the :class:`~slam_uav.sim.simulator.Simulator` consults:

* before each physics step that starts at ``t`` (:meth:`FaultSchedule.before_step`): the
  airframe faults (``motor_degradation``, ``wind``) set each quadrotor's thrust losses and the
  air's velocity (:meth:`~slam_uav.sim.quadrotor.Quadrotor.set_disturbance`);
* on the sensor messages delivered at ``t`` (:meth:`FaultSchedule.filter_messages`): the
  sensor faults drop or change them where a real driver would (a LIDAR blackout sends no
  scans, an anchor outage leaves its anchors' ranges out of the epoch, ...). The sensor
  models draw exactly what they draw in a clean run, so outside a fault's window every
  message is the clean run's, bit for bit;
* by the team's radio (:meth:`FaultSchedule.comms_down`, ``comms_loss``).

A fault is in effect on ``t_s <= t < end_s`` (sim s). Randomness: one stream for all faults,
``SeedSequence(seed, spawn_key=(FAULT_STREAM_KEY,))`` (a branch of the run's seed no sensor
stream uses, whatever the number of vehicles), spawned once per event in config order and
again per vehicle where a fault draws per vehicle; no fault configured, no draw. Each fault
records whether it ``fired`` (was in effect on something it acts on: a message, a physics
step, a radio message) and how often it ``applied`` (messages changed or dropped, vehicle
physics steps disturbed, radio messages dropped) for ``results.json``'s ``faults``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import Any, ClassVar, Protocol

import numpy as np

from slam_uav.config import (
    AnchorOutageFault,
    CommsLossFault,
    FaultEvent,
    ImuBiasStepFault,
    LidarBlackoutFault,
    LidarDegradedFault,
    MotorDegradationFault,
    SonarDropoutFault,
    UwbMultipathBurstFault,
    WindFault,
)
from slam_uav.errors import UserError
from slam_uav.types import Altitude, ImuSample, LidarScan, UwbEpoch, UwbRange

FAULT_STREAM_KEY = 0xFA17
"""The spawn key of the faults' random stream under the run's seed (sensor streams use
``0 .. 4 * vehicles - 1``)."""


class Disturbable(Protocol):
    """What an airframe fault acts on (a :class:`~slam_uav.sim.quadrotor.Quadrotor`)."""

    def set_disturbance(self, thrust_loss: Sequence[float], wind_mps: Sequence[float]): ...


class ActiveFault:
    """One configured event in flight: its window, its streams, its counters.

    ``message``: the StepOutput field it acts on (None: not a sensor fault); ``airframe``:
    it disturbs the physics (:meth:`disturb`); ``per_vehicle_streams``: it draws from one
    stream per vehicle (``streams``, spawned from its own)."""

    message: ClassVar[str | None] = None
    airframe: ClassVar[bool] = False
    per_vehicle_streams: ClassVar[bool] = False

    def __init__(self, event: FaultEvent, rng: np.random.Generator, n_vehicles: int) -> None:
        self.event = event
        self.t_s, self.end_s = float(event.t_s), event.end_s
        self.vehicle: int | None = getattr(event, "vehicle", None)
        if self.vehicle is not None and self.vehicle >= n_vehicles:
            raise UserError(
                f"fault {event.kind}@{event.t_s:g}: vehicle {self.vehicle}, but the run flies "
                f"{n_vehicles}"
            )
        self.rng = rng
        if self.per_vehicle_streams:
            self.streams = rng.spawn(n_vehicles)
        self.fired = False
        self.applied = 0

    def in_window(self, t: float) -> bool:
        return self.t_s <= t < self.end_s

    def acts_on(self, t: float, vehicle: int) -> bool:
        return self.in_window(t) and (self.vehicle is None or self.vehicle == vehicle)

    def note(self) -> None:
        self.fired = True
        self.applied += 1

    def apply(self, msg: Any, vehicle: int) -> Any:
        """The message as the fault leaves it (None: not delivered)."""
        return msg

    def advance(self, t: float, dt: float) -> None:
        """Once per physics step starting at ``t`` (s), before :meth:`disturb`."""

    def disturb(self, thrust_loss: list[float], wind_mps: list[float]) -> None:
        """Add this fault's share to a vehicle's thrust losses and wind (in place)."""

    def record(self) -> dict[str, Any]:
        """The ``results.json`` entry: kind, window, the kind's arguments, fired, applied."""
        end = None if math.isinf(self.end_s) else round(self.end_s, 6)
        return {
            "kind": self.event.kind,
            "t": self.t_s,
            "t_end": end,
            **self.event.args(),
            "fired": self.fired,
            "applied": self.applied,
        }


class AnchorOutage(ActiveFault):
    """The chosen anchors' ranges are left out of every epoch in the window."""

    message = "uwb"

    def __init__(self, event: AnchorOutageFault, rng, n_vehicles, anchor_ids=()) -> None:
        super().__init__(event, rng, n_vehicles)
        ids = sorted(int(a) for a in anchor_ids)
        if event.anchor_ids is not None:
            unknown = sorted(set(event.anchor_ids) - set(ids))
            if unknown:
                raise UserError(f"fault anchor_outage: no anchor {unknown[0]} in this world")
            self.anchors = sorted(set(event.anchor_ids))
        else:
            fraction = 0.5 if event.fraction is None else event.fraction
            k = min(len(ids), math.floor(fraction * len(ids) + 0.5))
            self.anchors = sorted(ids[i] for i in rng.choice(len(ids), size=k, replace=False))
        self._out = frozenset(self.anchors)

    def apply(self, msg: UwbEpoch, vehicle: int) -> UwbEpoch:
        return UwbEpoch(msg.t, tuple(r for r in msg.ranges if r.anchor_id not in self._out))

    def record(self) -> dict[str, Any]:
        return {**super().record(), "anchor_ids": list(self.anchors)}


class UwbMultipathBurst(ActiveFault):
    """Every range ``+ bias_m``; with ``outlier_probability`` an NLOS-like excess on top."""

    message = "uwb"
    per_vehicle_streams = True
    event: UwbMultipathBurstFault

    def apply(self, msg: UwbEpoch, vehicle: int) -> UwbEpoch:
        cfg, rng, n = self.event, self.streams[vehicle], len(msg.ranges)
        outlier = rng.random(n) < cfg.outlier_probability
        excess = rng.uniform(cfg.outlier_bias_min_m, cfg.outlier_bias_max_m, n)
        extra = cfg.bias_m + np.where(outlier, excess, 0.0)
        pairs = zip(msg.ranges, extra.tolist(), outlier.tolist(), strict=True)
        return UwbEpoch(msg.t, tuple(_longer(r, e, o) for r, e, o in pairs))


def _longer(r: UwbRange, extra_m: float, outlier: bool) -> UwbRange:
    return replace(r, range_m=r.range_m + extra_m, los=r.los and not outlier)


class LidarBlackout(ActiveFault):
    """No scans delivered (the ranges are still cast and drawn: the clean run's stream)."""

    message = "scan"

    def apply(self, msg: LidarScan, vehicle: int) -> None:
        return None


class LidarDegraded(ActiveFault):
    """Beams dropped (``inf``) and spurious short returns, drawn per vehicle and scan."""

    message = "scan"
    per_vehicle_streams = True
    event: LidarDegradedFault

    def apply(self, msg: LidarScan, vehicle: int) -> LidarScan:
        cfg, rng = self.event, self.streams[vehicle]
        r = np.array(msg.ranges_m, dtype=float)
        n = r.size
        drop = rng.random(n) < cfg.drop_fraction
        glint = rng.random(n) < cfg.spurious_fraction
        hi = max(cfg.spurious_max_m, msg.range_min_m)
        near = rng.uniform(msg.range_min_m, hi, n)
        r = np.where(glint, np.minimum(r, near), r)  # the first echo wins
        r[drop] = np.inf
        r.setflags(write=False)
        return replace(msg, ranges_m=r)


class ImuBiasStep(ActiveFault):
    """Constant biases on the IMU's readings (body frame)."""

    message = "imu"

    def __init__(self, event: ImuBiasStepFault, rng, n_vehicles) -> None:
        super().__init__(event, rng, n_vehicles)
        self.gyro = np.array(event.gyro_bias_rps, dtype=float)
        self.accel = np.array(event.accel_bias_mps2, dtype=float)

    def apply(self, msg: ImuSample, vehicle: int) -> ImuSample:
        return ImuSample(
            msg.t, msg.specific_force_mps2 + self.accel, msg.angular_rate_rps + self.gyro
        )


class SonarDropout(ActiveFault):
    """No echo (``inf``) or no reading at all."""

    message = "altitude"

    def apply(self, msg: Altitude, vehicle: int) -> Altitude | None:
        if self.event.mode == "silent":  # type: ignore[attr-defined]
            return None
        return Altitude(msg.t, math.inf)


class MotorDegradation(ActiveFault):
    """One rotor's thrust constant ``(1 - fraction) kf``."""

    airframe = True

    def disturb(self, thrust_loss: list[float], wind_mps: list[float]) -> None:
        ev: MotorDegradationFault = self.event  # type: ignore[assignment]
        i = ev.rotor
        thrust_loss[i] = 1.0 - (1.0 - thrust_loss[i]) * (1.0 - ev.fraction)


class Wind(ActiveFault):
    """Steady wind plus horizontal Gauss-Markov gusts (one process per event: the same air
    for every vehicle it blows on)."""

    airframe = True

    def __init__(self, event: WindFault, rng, n_vehicles) -> None:
        super().__init__(event, rng, n_vehicles)
        self.steady = event.steady_mps()
        self.gust = GaussMarkov(event.gust_std_mps, event.gust_tau_s, 2, rng)
        self.velocity = list(self.steady)

    def advance(self, t: float, dt: float) -> None:
        if self.in_window(t):
            gx, gy = self.gust.step(dt)
            sx, sy, sz = self.steady
            self.velocity = [sx + gx, sy + gy, sz]

    def disturb(self, thrust_loss: list[float], wind_mps: list[float]) -> None:
        for i in range(3):
            wind_mps[i] += self.velocity[i]


class CommsLoss(ActiveFault):
    """The radio is down (queried by :meth:`FaultSchedule.comms_down`)."""

    def overlaps(self, t0: float, t1: float) -> bool:
        return t0 < self.end_s and self.t_s <= t1


class GaussMarkov:
    """First-order Gauss-Markov process, ``dims`` independent axes with stationary std
    ``std`` (same unit as the output) and time constant ``tau_s``: ``x_{k+1} = a x_k +
    std sqrt(1 - a^2) n_k``, ``a = exp(-dt / tau)``, ``x_0 ~ N(0, std^2)`` at the first step.
    A zero std draws nothing and stays zero."""

    def __init__(self, std: float, tau_s: float, dims: int, rng: np.random.Generator) -> None:
        self.std, self.tau_s, self.rng = float(std), float(tau_s), rng
        self.x: np.ndarray | None = None
        self.dims = dims

    def step(self, dt: float) -> list[float]:
        """Advance by ``dt`` s; the new value per axis."""
        if self.std == 0.0:
            return [0.0] * self.dims
        if self.x is None:
            self.x = self.std * self.rng.standard_normal(self.dims)
        else:
            a = math.exp(-dt / self.tau_s)
            noise = self.rng.standard_normal(self.dims)
            self.x = a * self.x + self.std * math.sqrt(1.0 - a * a) * noise
        return self.x.tolist()


FAULT_TYPES: dict[type[FaultEvent], type[ActiveFault]] = {
    AnchorOutageFault: AnchorOutage,
    UwbMultipathBurstFault: UwbMultipathBurst,
    LidarBlackoutFault: LidarBlackout,
    LidarDegradedFault: LidarDegraded,
    ImuBiasStepFault: ImuBiasStep,
    SonarDropoutFault: SonarDropout,
    MotorDegradationFault: MotorDegradation,
    WindFault: Wind,
    CommsLossFault: CommsLoss,
}
"""Each configured kind and what it does in the simulator."""


class FaultSchedule:
    """The configured faults of a run of ``n_vehicles`` in a world with ``anchor_ids``;
    ``seed``: the run's seed (the faults' stream, see the module docstring)."""

    def __init__(
        self,
        events: Sequence[FaultEvent],
        n_vehicles: int,
        anchor_ids: Iterable[int],
        seed: int,
        dt_s: float,
    ) -> None:
        root = np.random.SeedSequence(seed, spawn_key=(FAULT_STREAM_KEY,))
        streams = [np.random.default_rng(s) for s in root.spawn(len(events))]
        anchors = list(anchor_ids)
        self.faults: list[ActiveFault] = []
        for event, rng in zip(events, streams, strict=True):
            cls = FAULT_TYPES[type(event)]
            extra = {"anchor_ids": anchors} if cls is AnchorOutage else {}
            self.faults.append(cls(event, rng, n_vehicles, **extra))  # type: ignore[arg-type]
        self.dt_s = float(dt_s)
        self._sensor = [f for f in self.faults if f.message is not None]
        self._airframe = [f for f in self.faults if f.airframe]
        self._comms = [f for f in self.faults if isinstance(f, CommsLoss)]

    def before_step(self, t: float, quads: Sequence[Disturbable]) -> None:
        """Set each airframe's thrust losses and wind for the physics step starting at ``t``
        (s); ``quads`` in vehicle order."""
        if not self._airframe:
            return
        for fault in self._airframe:
            fault.advance(t, self.dt_s)
        for i, quad in enumerate(quads):
            loss, wind = [0.0] * 4, [0.0, 0.0, 0.0]
            for fault in self._airframe:
                if fault.acts_on(t, i):
                    fault.disturb(loss, wind)
                    fault.note()
            quad.set_disturbance(loss, wind)

    def filter_messages(self, vehicle: int, t: float, msgs: dict[str, Any]) -> None:
        """Vehicle ``vehicle``'s messages delivered at ``t`` (s), as StepOutput fields, changed
        in place by the sensor faults in effect (a dropped scan takes its origin along)."""
        for fault in self._sensor:
            key = fault.message
            assert key is not None
            if msgs.get(key) is None or not fault.acts_on(t, vehicle):
                continue
            msgs[key] = fault.apply(msgs[key], vehicle)
            fault.note()
        if msgs.get("scan") is None:
            msgs["lidar_origin_m"] = None

    def comms_down(self, t0: float, t1: float) -> bool:
        """Whether a ``comms_loss`` is in effect at some time in ``[t0, t1]`` (s); counts the
        message the radio drops then."""
        for fault in self._comms:
            if fault.overlaps(t0, t1):
                fault.note()
                return True
        return False

    def records(self) -> list[dict[str, Any]]:
        """``results.json``'s ``faults``: one entry per configured event, in config order."""
        return [fault.record() for fault in self.faults]
