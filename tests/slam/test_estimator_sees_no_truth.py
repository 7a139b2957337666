"""Ground truth must not reach estimation: the estimator runs on messages whose truth-side
fields raise when touched, and the result is the same as on the plain messages."""

from __future__ import annotations

import numpy as np

from slam_uav.config import load_config
from slam_uav.mission import Mission
from slam_uav.mission import vehicle as mission_mod
from slam_uav.types import UwbEpoch
from slam_uav.world.world_spec import load_world_spec


class Forbidden:
    """Stands in for a value the estimator must never read."""

    def __init__(self, what: str) -> None:
        self.what = what

    def __getattr__(self, name):
        raise AssertionError(f"the estimator read {self.what}.{name}")

    def __array__(self, *args, **kwargs):
        raise AssertionError(f"the estimator read {self.what}")


class GuardedRange:
    """A UWB range whose simulator-only ``los`` flag raises."""

    def __init__(self, r) -> None:
        self.t, self.anchor_id, self.range_m = r.t, r.anchor_id, r.range_m
        self.anchor_position_m = r.anchor_position_m

    @property
    def los(self):
        raise AssertionError("the estimator read UwbRange.los")


class GuardedStep:
    """A step output with only the sensor messages readable."""

    def __init__(self, out) -> None:
        self.imu, self.altitude, self.scan = out.imu, out.altitude, out.scan
        self.uwb = (
            None
            if out.uwb is None
            else UwbEpoch(out.uwb.t, tuple(GuardedRange(r) for r in out.uwb.ranges))
        )

    def __getattr__(self, name):
        raise AssertionError(f"the estimator read StepOutput.{name}")


def _run(guard: bool, monkeypatch) -> dict:
    original = mission_mod.feed_estimator
    if guard:
        monkeypatch.setattr(
            mission_mod, "feed_estimator", lambda est, out: original(est, GuardedStep(out))
        )
    cfg = load_config(None, ["seed=2", "mission.max_time_s=25"])
    res = Mission(load_world_spec("small"), "tour", 0, cfg).run().results
    monkeypatch.setattr(mission_mod, "feed_estimator", original)
    return res


def test_estimator_runs_on_sensor_messages_only(monkeypatch):
    guarded = _run(True, monkeypatch)
    plain = _run(False, monkeypatch)
    assert guarded["slam"]["keyframes"] > 10
    for key in ("ate_fused_m", "ate_odometry_m", "keyframes", "ranges"):
        assert guarded["slam"][key] == plain["slam"][key]
    assert np.isfinite(guarded["slam"]["ate_fused_m"])
