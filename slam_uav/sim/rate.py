"""Integer-period scheduling of sensors on the one physics clock."""

from __future__ import annotations

import math


class RateTimer:
    """Fires every ``period_steps`` physics steps, starting at step 0.

    ``period_steps = max(1, floor(physics_hz / rate_hz + 0.5))`` (round half up), so the timer
    is exact in integers and never drifts; the rate actually delivered is
    :attr:`actual_rate_hz` (e.g. 40 Hz on a 240 Hz clock is every 6th step, exactly 40 Hz;
    50 Hz on 240 Hz becomes every 5th step, 48 Hz).

    Args:
        rate_hz: requested sensor rate, Hz (> 0).
        physics_hz: physics step rate, Hz (> 0).
    """

    __slots__ = ("rate_hz", "physics_hz", "period_steps")

    def __init__(self, rate_hz: float, physics_hz: float) -> None:
        if not (rate_hz > 0.0 and math.isfinite(rate_hz)):
            raise ValueError(f"rate_hz must be positive and finite, got {rate_hz}")
        if not (physics_hz > 0.0 and math.isfinite(physics_hz)):
            raise ValueError(f"physics_hz must be positive and finite, got {physics_hz}")
        self.rate_hz = float(rate_hz)
        self.physics_hz = float(physics_hz)
        self.period_steps = max(1, math.floor(physics_hz / rate_hz + 0.5))

    def due(self, step_index: int) -> bool:
        """True on physics steps ``0, period, 2*period, ...`` (``step_index`` counts from 0)."""
        return step_index % self.period_steps == 0

    @property
    def actual_rate_hz(self) -> float:
        """Rate the timer really fires at, Hz: ``physics_hz / period_steps``."""
        return self.physics_hz / self.period_steps

    @property
    def period_s(self) -> float:
        """Time between firings, s: ``period_steps / physics_hz``."""
        return self.period_steps / self.physics_hz

    def __repr__(self) -> str:
        return (
            f"RateTimer(rate_hz={self.rate_hz:g}, physics_hz={self.physics_hz:g}, "
            f"period_steps={self.period_steps})"
        )
