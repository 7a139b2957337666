"""Exploration metrics of a mission: time to coverage, coverage per metre and per second, replans.

Pure functions of what a run measured (numbers in, numbers out; no files):

* ``t90_s``, ``t95_s`` — Explore-Bench's T_90 / T_95: the sim time (s) of the first sample of
  the coverage series with coverage ≥ 0.90 / 0.95, ``None`` if no sample reaches it. The series
  is the *live* map's coverage of the reachable free area, measured every
  ``mission.coverage_period_s`` (:mod:`slam_uav.mission.evaluation`), so the times have that
  resolution (a level crossed between two samples counts at the later one). Where the live map
  reached ``mission.coverage_complete`` the evaluator settled it and re-measured the same
  moment; the series holds the settled value, and so do these times. The series starts at the
  first measurement after the estimator initialised (``slam.initialised_at_s``): before that
  there is no map in the world frame, so a small world may reach both levels at its first
  sample and T_90 = T_95.
* ``coverage_per_m`` — the final coverage (of the map the run writes, results.json's
  ``coverage``) per metre of true path (``distance_m``); ``coverage_per_s`` — the same per sim
  second (``sim_time_s``). ``None`` when the coverage is unknown (no estimator, a map never
  aligned with the world) or the distance / time is zero.
* ``replans``, ``replan_ms_median``, ``replan_ms_p95`` — what the planner's ``stats()`` reports
  under these names; ``None`` for a planner that does not replan (the reactive ``wall`` and
  ``explore``, the scripted ``tour``: they report no ``replans``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

COVERAGE_LEVELS = {"t90_s": 0.90, "t95_s": 0.95}
"""Time-to-coverage keys and their coverage levels."""
REPLAN_KEYS = ("replans", "replan_ms_median", "replan_ms_p95")
"""The planner's ``stats()`` keys copied to the top level of results.json."""
EXPLORATION_KEYS = (*COVERAGE_LEVELS, "coverage_per_m", "coverage_per_s", *REPLAN_KEYS)
"""Every key :func:`exploration_metrics` returns, in results.json's order."""
RATE_DIGITS = 6
"""Decimals of ``coverage_per_m`` and ``coverage_per_s``."""


def time_to_coverage(series: Sequence[Sequence[float]], level: float) -> float | None:
    """Sim time of the first ``[t, coverage]`` sample with coverage ≥ ``level``, or None."""
    for t, cov in series:
        if cov is not None and cov >= level:
            return float(t)
    return None


def _per(coverage: float | None, amount: float | None) -> float | None:
    """``coverage / amount``, None where undefined (unknown coverage, no or zero amount)."""
    if coverage is None or amount is None or not math.isfinite(coverage):
        return None
    if not math.isfinite(amount) or amount <= 0.0:
        return None
    return round(coverage / amount, RATE_DIGITS)


def replan_metrics(stats: Mapping[str, Any] | None) -> dict[str, Any]:
    """``replans``, ``replan_ms_median``, ``replan_ms_p95`` from a planner's stats (None where
    it reports no such key)."""
    stats = stats or {}
    return {key: stats.get(key) for key in REPLAN_KEYS}


def exploration_metrics(
    series: Sequence[Sequence[float]],
    coverage: float | None,
    distance_m: float | None,
    sim_time_s: float | None,
    planner_stats: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """T_90, T_95, coverage per metre and per second, and the replans (see the module
    docstring) of a run whose coverage series is ``series`` (``[[t, coverage], ...]``) and
    whose final (written-map) coverage, true path length and sim time are given."""
    return {
        **{key: time_to_coverage(series, level) for key, level in COVERAGE_LEVELS.items()},
        "coverage_per_m": _per(coverage, distance_m),
        "coverage_per_s": _per(coverage, sim_time_s),
        **replan_metrics(planner_stats),
    }


def exploration_of_results(results: Mapping[str, Any]) -> dict[str, Any]:
    """The exploration metrics of a results.json dict: its own keys where it has them, else
    computed from what it holds (a run stored before these keys existed)."""
    computed = exploration_metrics(
        results.get("coverage_series") or [],
        results.get("coverage"),
        results.get("distance_m"),
        results.get("sim_time_s"),
        results.get("nav_stats"),
    )
    return {key: results[key] if key in results else computed[key] for key in EXPLORATION_KEYS}
