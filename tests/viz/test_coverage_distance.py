"""Coverage against distance flown: the figure's numbers from a nav run's series and path."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from slam_uav.viz.figures import coverage_against_distance, plot_nav_coverage_distance


def _run(nav: str, start: int, speed_mps: float) -> dict:
    t = np.arange(0, 41) / 4.0  # 10 s of path at 4 Hz, flying along x
    path = [[speed_mps * ti, 0.0] for ti in t]
    series = [[1.0, 0.2], [5.0, 0.6], [9.0, 0.9]]
    return {"case": {"world": "w", "nav": nav, "start": start},
            "results": {"coverage_series": series}, "path_xy": path}  # fmt: skip


def test_distance_at_each_coverage_sample_is_the_path_flown_by_then():
    dist, cov = coverage_against_distance(_run("target", 0, speed_mps=0.5))
    np.testing.assert_allclose(dist, [0.5, 2.5, 4.5])
    np.testing.assert_allclose(cov, [0.2, 0.6, 0.9])


def test_a_run_without_samples_gives_nothing_and_the_figure_still_draws():
    empty = {"case": {"world": "w", "nav": "tsp", "start": 0},
             "results": {"coverage_series": []}, "path_xy": []}  # fmt: skip
    assert coverage_against_distance(empty)[0].size == 0
    runs = [_run("target", 0, 0.5), _run("target", 1, 1.0), empty]
    assert isinstance(plot_nav_coverage_distance(runs, "w"), Figure)
