"""bench nav rows, CSV columns and table carry the exploration metrics for every planner."""

from __future__ import annotations

from slam_uav.eval import nav_bench

OLD_FIELDS = [
    "world", "nav", "start", "seed", "completed", "reason", "distance_m", "sim_time_s",
    "coverage", "collisions", "stops", "ate_rmse_m", "map_precision", "map_recall",
    "safety_interventions", "min_obstacle_distance_m", "plan_ms_median", "wall_time_s",
    "real_time_factor",
]  # fmt: skip
NEW_FIELDS = [
    "t90_s", "t95_s", "coverage_per_m", "coverage_per_s", "replans", "replan_ms_median",
    "replan_ms_p95",
]  # fmt: skip
TEAM_FIELDS = [
    "vehicles", "min_separation_m", "overlap_rate", "comms_bytes_sent", "comms_messages_dropped",
]  # fmt: skip
"""Issue 16's columns, appended after issue 15's."""


def run(nav: str, start: int, t95: float | None, replans: dict | None) -> dict:
    """A finished mission as bench's runner returns it (numbers made up)."""
    results = {
        "completed": t95 is not None, "reason": "coverage" if t95 else "timeout",
        "distance_m": 10.0, "sim_time_s": 50.0, "coverage": 0.96 if t95 else 0.6,
        "collisions": 0, "stops": 2, "ate_rmse_m": 0.02, "commit": "abc",
        "coverage_series": [[10.0, 0.5], [20.0, 0.9], [30.0, 0.96 if t95 else 0.6]],
        "nav_stats": {}, "t90_s": 20.0 if t95 else None, "t95_s": t95,
        "coverage_per_m": 0.096 if t95 else 0.06, "coverage_per_s": 0.0192,
        **(replans or dict.fromkeys(("replans", "replan_ms_median", "replan_ms_p95"))),
    }  # fmt: skip
    return {"case": {"world": "small", "nav": nav, "start": start, "seed": 0}, "results": results}


def test_new_columns_are_appended_after_the_existing_ones():
    assert nav_bench.CSV_FIELDS == OLD_FIELDS + NEW_FIELDS + TEAM_FIELDS


def test_rows_hold_the_metrics_and_the_table_shows_them():
    target = {"replans": 12, "replan_ms_median": 2.0, "replan_ms_p95": 8.0}
    runs = [
        run("target", 0, 30.0, target),
        run("target", 1, 40.0, {**target, "replans": 14, "replan_ms_p95": 10.0}),
        run("target", 2, None, {**target, "replans": 10}),
        run("wall", 0, None, None),
        run("tsp", 0, 25.0, {"replans": 3, "replan_ms_median": 5.0, "replan_ms_p95": 6.0}),
    ]
    rows = [nav_bench.row_of(r) for r in runs]
    assert [r["t95_s"] for r in rows] == [30.0, 40.0, None, None, 25.0]
    assert rows[0]["replans"] == 12 and rows[3]["replans"] is None
    assert set(NEW_FIELDS) <= set(rows[0])
    table = nav_bench.table_markdown(rows, "abc")
    header = next(line for line in table.splitlines() if line.startswith("| algorithm |"))
    assert header.endswith(
        "| how runs ended | T_90 s | T_95 s | coverage %/m | coverage %/s | replans |"
        " replan ms median / p95 |"
    )
    lines = {line.split(" | ")[0]: line for line in table.splitlines() if line.startswith("| ")}
    # T_95: mean ± sd over the two runs that reached it, and how many did
    # coverage per m: 9.6, 9.6 and 6.0 %; per s 1.92 % in each
    assert lines["| target-based"].endswith(
        "| 20.0 ± 0.0 (2/3) | 35.0 ± 7.1 (2/3) | 8.40 ± 2.08 | 1.92 ± 0.00 | 12.0 ± 2.0 |"
        " 2.0 / 8.0 |"
    )
    assert lines["| wall following"].endswith("| – (0/1) | – (0/1) | 6.00 | 1.92 | – | – |")
    assert lines["| tsp"].endswith(  # a new planner is listed
        "| 20.0 (1/1) | 25.0 (1/1) | 9.60 | 1.92 | 3.0 | 5.0 / 6.0 |"
    )


def test_a_run_stored_before_the_keys_existed_gets_them_computed():
    old = run("target", 0, 30.0, None)
    for key in NEW_FIELDS:
        del old["results"][key]
    old["results"]["nav_stats"] = {"replans": 25, "plan_ms_median": 3.0}
    row = nav_bench.row_of(old)
    assert row["t90_s"] == 20.0 and row["t95_s"] == 30.0
    assert row["coverage_per_m"] == 0.096 and row["coverage_per_s"] == 0.0192
    assert row["replans"] == 25 and row["replan_ms_median"] is None
    assert row["plan_ms_median"] == 3.0
