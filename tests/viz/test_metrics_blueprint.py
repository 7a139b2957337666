"""One plot per quantity group; the mission's scalars land in their group (issue 13 C).

The names are the ones ``mission.py`` logs. The recording is read back with rerun's chunk
reader: the series' entity paths from the recording store, the views from the blueprint the
viewer activates (the last blueprint store in the file).
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from slam_uav.viz.blueprint import default_blueprint, metric_views
from slam_uav.viz.metrics import METRIC_GROUPS, OTHER_GROUP, metric_group
from slam_uav.viz.recorder import RerunRecorder

BOUNDS = np.array([[-5.0, -5.0], [5.0, 5.0]])
NLOS_PER_SAMPLE, GATE_PER_SAMPLE, DT = 47, 2, 0.1

GROUP_OF = {
    "altitude_m": "altitude",
    "altitude_true_m": "altitude",
    "speed_mps": "speed",
    "coverage": "coverage",
    "uwb_innovation_median_m": "uwb_innovation",
    "uwb_innovation_p90_abs_m": "uwb_innovation",
    **{f"rotor_speed_{i}_rads": "rotor_speed" for i in range(4)},
    "uwb_ranges_rejected_nlos": "uwb_rejected_rate",
    "uwb_ranges_rejected_gate": "uwb_rejected_rate",
}
COUNTERS = ("uwb_ranges_rejected_nlos", "uwb_ranges_rejected_gate")


def mission_values(k: int) -> dict[str, float]:
    """Sample ``k`` of the scalars ``mission.py`` logs (counters are cumulative totals)."""
    values = {
        "altitude_m": 1.0 + 0.01 * k,
        "altitude_true_m": 1.0,
        "speed_mps": 0.4,
        "uwb_innovation_median_m": 0.01,
        "uwb_innovation_p90_abs_m": 0.05,
        "uwb_ranges_rejected_nlos": float(20_000 + NLOS_PER_SAMPLE * k),
        "uwb_ranges_rejected_gate": float(GATE_PER_SAMPLE * k),
    }
    values.update({f"rotor_speed_{i}_rads": 900.0 + i for i in range(4)})
    return values


def record_mission_scalars(path: Path, samples: int = 40) -> None:
    with RerunRecorder(path, recording_id="metrics") as rec:
        rec.log_world([], None)
        for k in range(samples):
            rec.log_scalars(k * DT, k, mission_values(k))
            if k % 10 == 0:
                rec.log_scalars(k * DT, k, {"coverage": 0.01 * k})


def scalar_series(path: Path) -> dict[str, list[float]]:
    """Entity path -> logged values of every Scalars series in the recording."""
    series: dict[str, list[float]] = defaultdict(list)
    for chunk in rr.chunk.RrdReader(path).stream().to_chunks():
        batch = chunk.to_record_batch()
        if "Scalars:scalars" not in batch.schema.names:
            continue
        for row in batch.column("Scalars:scalars").to_pylist():
            series[chunk.entity_path].extend(row or [])
    return dict(series)


def blueprint_time_series_origins(path: Path) -> list[str]:
    """Origins of the TimeSeries views in the blueprint the viewer shows: the last one sent
    (each ``send_blueprint`` adds a blueprint store; the latest ``log_time`` wins)."""
    reader = rr.chunk.RrdReader(path)
    latest: tuple[int, list[str]] = (-1, [])
    for store in reader.blueprints():
        sent, origins = -1, []
        for chunk in reader.stream(store=store).to_chunks():
            batch = chunk.to_record_batch()
            if "log_time" in batch.schema.names:
                times = batch.column("log_time").cast("int64").to_pylist()
                sent = max(sent, *(t for t in times if t is not None))
            if "ViewBlueprint:class_identifier" not in batch.schema.names:
                continue
            kinds = batch.column("ViewBlueprint:class_identifier").to_pylist()
            spaces = batch.column("ViewBlueprint:space_origin").to_pylist()
            origins += [o[0] for k, o in zip(kinds, spaces, strict=True) if k == ["TimeSeries"]]
        latest = max(latest, (sent, sorted(origins)))
    return latest[1]


def test_default_blueprint_has_one_time_series_view_per_group() -> None:
    origins = [view.origin for view in metric_views(default_blueprint(BOUNDS))]
    expected = [f"/metrics/{g.key}" for g in METRIC_GROUPS]
    expected += [f"/metrics/{g.total_key}" for g in METRIC_GROUPS if g.total_key]
    assert sorted(origins) == sorted(expected)
    assert len(set(origins)) == len(origins)
    assert "/metrics" not in origins  # no catch-all plot of every unit


@pytest.mark.parametrize(("name", "group"), sorted(GROUP_OF.items()))
def test_mission_names_are_grouped(name: str, group: str) -> None:
    assert metric_group(name).key == group


def test_scalars_land_in_their_group_paths_and_each_has_one_view(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    record_mission_scalars(path)
    series = scalar_series(path)
    expected = {
        f"/metrics/{group}/{name}_per_s" if name in COUNTERS else f"/metrics/{group}/{name}"
        for name, group in GROUP_OF.items()
    } | {f"/metrics/uwb_rejected_total/{name}" for name in COUNTERS}
    assert set(series) == expected
    views = blueprint_time_series_origins(path)
    for entity in series:
        holders = [v for v in views if entity.startswith(v + "/")]
        assert len(holders) == 1, (entity, holders)


def test_counters_are_plotted_as_rates_apart_from_their_totals(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    record_mission_scalars(path)
    series = scalar_series(path)
    nlos_rate = series["/metrics/uwb_rejected_rate/uwb_ranges_rejected_nlos_per_s"]
    gate_rate = series["/metrics/uwb_rejected_rate/uwb_ranges_rejected_gate_per_s"]
    assert nlos_rate == pytest.approx([NLOS_PER_SAMPLE / DT] * len(nlos_rate))
    assert gate_rate == pytest.approx([GATE_PER_SAMPLE / DT] * len(gate_rate))
    # The cumulative totals (tens of thousands) are on their own plot, not the rate plot,
    # and no plot mixes a counter with a quantity in metres.
    totals = series["/metrics/uwb_rejected_total/uwb_ranges_rejected_nlos"]
    assert max(totals) > 20_000
    plotted_with_altitude = [e for e in series if e.startswith("/metrics/altitude/")]
    assert max(max(series[e]) for e in plotted_with_altitude) < 10


def test_counter_reset_starts_a_new_rate_window(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    with RerunRecorder(path) as rec:
        for k, total in enumerate([0, 10, 20, 5, 15]):
            rec.log_scalars(k * 1.0, k, {"uwb_ranges_rejected_gate": float(total)})
    rate = scalar_series(path)["/metrics/uwb_rejected_rate/uwb_ranges_rejected_gate_per_s"]
    assert rate == pytest.approx([10.0, 10.0, 10.0])  # no negative rate across the reset


def test_an_unknown_name_gets_a_plot_of_its_own(tmp_path: Path) -> None:
    path = tmp_path / "run.rrd"
    with RerunRecorder(path) as rec:
        rec.log_world([], None)
        rec.log_scalars(0.0, 0, {"altitude_m": 1.0, "battery_v": 12.1})
    assert "/metrics/other/battery_v" in scalar_series(path)
    assert f"/metrics/{OTHER_GROUP.key}" in blueprint_time_series_origins(path)
