"""The rates a mission runs its parts at, on the one physics clock."""

from __future__ import annotations

from collections.abc import Mapping

from slam_uav.sim.rate import RateTimer


class Schedule:
    """Named rates: :meth:`due` says whether a part runs on a physics step.

    Each rate is an integer period of physics steps (:class:`~slam_uav.sim.rate.RateTimer`:
    exact, never drifting, firing on step 0); a rate of ``None`` or ``0`` never fires (a
    recording stream switched off).

    Args:
        physics_hz: the physics step rate, Hz.
        rates_hz: part name -> requested rate, Hz.
    """

    def __init__(self, physics_hz: float, rates_hz: Mapping[str, float | None]) -> None:
        self.physics_hz = float(physics_hz)
        self._timers = {
            name: RateTimer(hz, physics_hz) if hz else None for name, hz in rates_hz.items()
        }

    def due(self, name: str, step: int) -> bool:
        """True when part ``name`` runs on physics step ``step`` (counted from 0)."""
        timer = self._timers[name]
        return timer is not None and timer.due(step)

    def rate_hz(self, name: str) -> float:
        """The rate part ``name`` really runs at, Hz (an integer period of physics steps)."""
        timer = self._timers[name]
        if timer is None:
            raise ValueError(f"part '{name}' is switched off")
        return timer.actual_rate_hz
