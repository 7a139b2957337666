import pytest

from slam_uav.sim.rate import RateTimer


def _fires(timer: RateTimer, steps: int) -> list[int]:
    return [k for k in range(steps) if timer.due(k)]


def test_exact_divisor_fires_every_period():
    timer = RateTimer(40.0, 240)
    assert timer.period_steps == 6
    assert timer.actual_rate_hz == 40.0
    assert _fires(timer, 25) == [0, 6, 12, 18, 24]


def test_no_drift_over_long_runs():
    timer = RateTimer(10.0, 240)
    fired = _fires(timer, 240 * 1000)
    assert len(fired) == 10 * 1000
    assert all(b - a == 24 for a, b in zip(fired, fired[1:], strict=False))


def test_non_divisor_rounds_to_integer_period():
    timer = RateTimer(50.0, 240)  # 4.8 steps -> 5
    assert timer.period_steps == 5
    assert timer.actual_rate_hz == pytest.approx(48.0)
    assert timer.period_s == pytest.approx(5 / 240)
    assert RateTimer(96.0, 240).period_steps == 3  # 2.5 rounds half up


def test_rate_above_physics_fires_every_step():
    timer = RateTimer(1000.0, 240)
    assert timer.period_steps == 1
    assert timer.actual_rate_hz == 240.0
    assert _fires(timer, 4) == [0, 1, 2, 3]


@pytest.mark.parametrize("rate, physics", [(0.0, 240), (-1.0, 240), (10.0, 0), (float("nan"), 240)])
def test_bad_rates_raise(rate, physics):
    with pytest.raises(ValueError):
        RateTimer(rate, physics)
