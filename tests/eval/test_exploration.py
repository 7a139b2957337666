"""Exploration metrics (slam_uav.eval.exploration) on hand-made coverage series and stats."""

from __future__ import annotations

import pytest

from slam_uav.eval.exploration import (
    EXPLORATION_KEYS,
    exploration_metrics,
    exploration_of_results,
    replan_metrics,
    time_to_coverage,
)

SERIES = [[2.0, 0.3], [4.0, 0.85], [6.0, 0.91], [8.0, 0.94], [10.0, 0.96], [12.0, 0.97]]


def test_time_to_coverage_is_the_first_sample_at_or_above_the_level():
    assert time_to_coverage(SERIES, 0.90) == 6.0
    assert time_to_coverage(SERIES, 0.95) == 10.0
    assert time_to_coverage(SERIES, 0.30) == 2.0  # exactly at the level counts


def test_exactly_at_the_threshold_counts_and_a_later_dip_does_not_move_it():
    series = [[1.0, 0.5], [3.0, 0.9], [5.0, 0.89], [7.0, 0.95], [9.0, 0.94]]
    m = exploration_metrics(series, 0.94, 10.0, 9.0)
    assert m["t90_s"] == 3.0 and m["t95_s"] == 7.0


def test_a_level_never_reached_is_none():
    series = [[2.0, 0.5], [4.0, 0.89999], [6.0, 0.8]]
    m = exploration_metrics(series, 0.8, 4.0, 6.0)
    assert m["t90_s"] is None and m["t95_s"] is None
    assert time_to_coverage(SERIES, 0.98) is None


def test_the_settled_value_the_series_holds_decides():
    # the live map read 0.951 at t = 8, the settled re-measure of that moment 0.948: the
    # series holds 0.948, so T_95 is the next sample's time
    series = [[6.0, 0.93], [8.0, 0.948], [10.0, 0.952]]
    assert time_to_coverage(series, 0.95) == 10.0


def test_an_empty_series_and_no_coverage_give_none():
    m = exploration_metrics([], None, 12.0, 30.0)
    assert set(m) == set(EXPLORATION_KEYS)
    assert all(v is None for v in m.values())


def test_coverage_per_metre_and_per_second():
    m = exploration_metrics(SERIES, 0.9, 20.0, 40.0)
    assert m["coverage_per_m"] == pytest.approx(0.045)
    assert m["coverage_per_s"] == pytest.approx(0.0225)
    assert exploration_metrics(SERIES, 1.0, 3.0, 7.0)["coverage_per_m"] == 0.333333  # 6 digits


def test_zero_distance_or_time_gives_none_not_infinity():
    m = exploration_metrics([[0.0, 0.2]], 0.2, 0.0, 0.0)
    assert m["coverage_per_m"] is None and m["coverage_per_s"] is None
    m = exploration_metrics([[0.0, 0.2]], 0.0, 5.0, 10.0)
    assert m["coverage_per_m"] == 0.0 and m["coverage_per_s"] == 0.0


def test_replans_come_from_the_planner_stats_or_are_none():
    stats = {"replans": 7, "replan_ms_median": 1.5, "replan_ms_p95": 4.25, "plan_ms_median": 9}
    assert replan_metrics(stats) == {"replans": 7, "replan_ms_median": 1.5, "replan_ms_p95": 4.25}
    for reactive in ({"escapes": 0, "unstuck": 1}, {}, None):
        assert replan_metrics(reactive) == dict.fromkeys(
            ("replans", "replan_ms_median", "replan_ms_p95")
        )
    # a planner that replanned zero times reports no timing: the count is 0, the times None
    assert replan_metrics({"replans": 0}) == {
        "replans": 0,
        "replan_ms_median": None,
        "replan_ms_p95": None,
    }


def test_results_keys_win_and_a_stored_older_run_is_computed():
    old = {
        "coverage_series": SERIES,
        "coverage": 0.97,
        "distance_m": 10.0,
        "sim_time_s": 12.0,
        "nav_stats": {"replans": 3},
    }
    got = exploration_of_results(old)
    assert got["t90_s"] == 6.0 and got["t95_s"] == 10.0
    assert got["coverage_per_m"] == 0.097 and got["replans"] == 3
    assert got["replan_ms_median"] is None
    new = {**old, **dict.fromkeys(EXPLORATION_KEYS), "t95_s": 99.0}
    got = exploration_of_results(new)
    assert got["t95_s"] == 99.0 and got["t90_s"] is None and got["replans"] is None
