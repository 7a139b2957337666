"""A ROS 2 bag of a short real mission (small world, target planner, 10 s), read back with
rosbags; the bag replayed through the estimator; bad input through the command line."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest
from scipy import ndimage

from slam_uav.config import load_config
from slam_uav.io.ros2_bag_reader import (
    Ros2BagReader,
)
from slam_uav.mission import outputs
from slam_uav.mission.bag_replay import run_bag_replay
from slam_uav.mission.mission import Mission
from slam_uav.world.truth_map import truth_raster
from slam_uav.world.world_spec import load_world_spec

OVERRIDES = ["seed=0", "mission.max_time_s=10"]
MACHINE_KEYS = {"version", "commit", "wall_time_s", "real_time_factor", "timing"}
MACHINE_KEYS |= {"replan_ms_median", "replan_ms_p95"}
MACHINE_SLAM_KEYS = {"isam_update_ms_median", "isam_update_ms_p95", "scan_ms_median", "scan_ms_p95"}
MACHINE_NAV_KEYS = {"plan_ms_median", "plan_ms_p95", "replan_ms_median", "replan_ms_p95"}
OCCUPIED = 65  # ROS value: map_server's occupied_thresh 0.65


class Spy:
    """A second hook: what the run's sensors delivered, as the bag hook saw it."""

    def start(self, spec, sim) -> None:
        self.scans, self.imu_t, self.truth = [], [], []

    def after_step(self, out, vehicle, evaluation) -> None:
        if out.scan is not None:
            self.scans.append(out.scan)
        if out.imu is not None:
            self.imu_t.append(out.imu.t)

    def finish(self, results: dict[str, Any]) -> None:
        self.results = results


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> dict[str, Any]:
    """The mission flown through ``run_mission`` with ``--bag``, a spy hook beside the bag's."""
    tmp = tmp_path_factory.mktemp("bag_run")
    spy = Spy()

    class SpiedMission(Mission):
        def __init__(self, *args, **kwargs) -> None:
            super().__init__(*args, **kwargs)
            self.hooks.append(spy)

    cfg = load_config(None, OVERRIDES)
    bag = tmp / "run.mcap"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(outputs, "Mission", SpiedMission)
        outcome = outputs.run_mission("small", "target", 0, cfg, tmp / "out", None, bag_path=bag)
    return {"bag": bag, "spy": spy, "outcome": outcome, "tmp": tmp}


def test_the_bag_is_one_file_under_its_name(run):
    names = sorted(p.name for p in run["tmp"].iterdir())
    assert names == ["out", "run.mcap"]  # no temporary folder left
    assert run["bag"].stat().st_size > 100_000


def test_topic_counts_and_rates(run):
    spy = run["spy"]
    with Ros2BagReader(run["bag"]) as r:
        counts = {k: v[1] for k, v in r.topics().items()}
        scan_t = [s.t for _, m in r.sensor_stream({}) for s in m if hasattr(s, "ranges_m")]
    assert counts["/scan"] == len(spy.scans) == counts["/odom"]
    assert counts["/imu"] == len(spy.imu_t)
    assert np.median(np.diff(scan_t)) == pytest.approx(1 / 40, abs=1e-6)  # 40 Hz
    assert np.median(np.diff(spy.imu_t)) == pytest.approx(1 / 120, abs=1e-6)
    assert counts["/imu"] == pytest.approx(120 * 10, abs=2)
    assert 9 <= counts["/map"] <= 13  # 1 Hz and the final map
    assert counts["/uwb"] > 100 and counts["/altitude"] == pytest.approx(200, abs=2)


def test_scan_ranges_are_the_runs(run):
    spy = run["spy"]
    with Ros2BagReader(run["bag"]) as r:
        scans = [m for _, g in r.sensor_stream({}) for m in g if hasattr(m, "ranges_m")]
    assert len(scans) == len(spy.scans)
    for got, sent in zip(scans[::37], spy.scans[::37], strict=True):
        assert got.t == pytest.approx(sent.t, abs=1e-9)
        np.testing.assert_array_equal(
            got.ranges_m.astype(np.float32), sent.ranges_m.astype(np.float32)
        )
        assert got.angle_min_rad == pytest.approx(sent.angle_min_rad, abs=1e-6)


def test_tf_tree_map_odom_base_link_laser(run):
    with Ros2BagReader(run["bag"]) as r:
        statics = r.static_frames()
        body = r.frame_track("odom", "base_link")
        correction = r.frame_track("map", "odom")
        truth = r.frame_track("map", "base_link_truth")
    assert statics["laser"].parent == "base_link"
    assert len(body.t) == len(run["spy"].scans)
    assert correction is not None  # the estimator aligned with the world (at the end, at least)
    assert run["outcome"].results["map_frame"] == "world"
    assert truth is not None and len(truth.t) == pytest.approx(400, abs=2)  # 40 Hz
    # truth and estimate agree where both exist (the bag's map frame is the world)
    est = run["outcome"].estimator
    kf = est.trajectory()
    xy = np.column_stack([np.interp(kf.times_s, truth.t, truth.xyz[:, i]) for i in (0, 1)])
    assert np.sqrt(np.mean(np.sum((xy - kf.poses[:, :2]) ** 2, axis=1))) < 0.2


def test_final_map_is_the_estimators_and_not_mirrored(run):
    est = run["outcome"].estimator
    with Ros2BagReader(run["bag"]) as r:
        last = r.maps()[-1]
    grid = est.grid
    assert last.frame_id == "map"
    assert last.values.shape == grid.shape
    assert last.origin_xy_m == pytest.approx(grid.origin_xy_m)
    assert last.resolution_m == pytest.approx(grid.resolution_m)
    np.testing.assert_array_equal(last.values, grid.values())
    # a known occupied cell lands where the estimator has it ...
    rows, cols = np.nonzero(last.values >= OCCUPIED)
    assert len(rows) > 100
    i = len(rows) // 2
    xy = np.array(last.origin_xy_m) + (np.array([cols[i], rows[i]]) + 0.5) * last.resolution_m
    r_est, c_est = grid.world_to_cell(xy[None, :])
    assert (r_est[0], c_est[0]) == (rows[i], cols[i])
    # ... and the occupied cells lie on the world's walls; mirrored in y they would not
    assert _on_walls(last.values, last) > 0.9
    assert _on_walls(np.flipud(last.values), last) < 0.6


def _on_walls(values: np.ndarray, m) -> float:
    """Fraction of occupied cells within 0.15 m of a true wall or obstacle."""
    raster = truth_raster(load_world_spec("small"))
    distance_m = ndimage.distance_transform_edt(~raster.occupied) * raster.resolution_m
    rows, cols = np.nonzero(values >= OCCUPIED)
    xy = np.array(m.origin_xy_m) + (np.column_stack((cols, rows)) + 0.5) * m.resolution_m
    rc = raster.world_to_cell(xy)
    inside = raster.in_bounds(rc)
    near = np.zeros(len(xy), dtype=bool)
    near[inside] = distance_m[rc[inside, 0], rc[inside, 1]] <= 0.15
    return float(near.mean())


def method_results(results: dict[str, Any]) -> dict[str, Any]:
    """``results`` without the fields that measure the machine (as tests/golden strips them)."""
    out = {k: v for k, v in results.items() if k not in MACHINE_KEYS}
    for block, keys in (("slam", MACHINE_SLAM_KEYS), ("nav_stats", MACHINE_NAV_KEYS)):
        out[block] = {k: v for k, v in out[block].items() if k not in keys}
    return out


@pytest.mark.slow
def test_results_are_those_of_a_run_without_a_bag(run, tmp_path):
    """The hook only reads: the same run without a bag gives the same results and files."""
    cfg = load_config(None, OVERRIDES)
    plain = outputs.run_mission("small", "target", 0, cfg, tmp_path, None).results
    assert method_results(run["outcome"].results) == method_results(plain)
    for name in ("trajectory_gt.tum", "trajectory_est.tum", "map.pgm"):
        assert (run["tmp"] / "out" / name).read_bytes() == (tmp_path / name).read_bytes()


def test_replay_of_the_bag_gives_finite_results(run, tmp_path):
    res = run_bag_replay(run["bag"], tmp_path)
    assert res["scans_used"] == len(run["spy"].scans)
    assert res["anchors"] == 8
    assert res["mounts_from_tf_static"] == ["laser", "sonar", "uwb_tag"]
    assert res["keyframes"] > 10
    assert res["map_frame"] == "world"
    assert np.isfinite(res["ate_rmse_m"]) and res["ate_rmse_m"] < 0.3
    assert np.isfinite(res["real_time_factor"]) and res["real_time_factor"] > 0
    live = run["outcome"].results["slam"]["keyframes"]
    assert abs(res["keyframes"] - live) <= max(3, live // 5)  # close to the live run
    written = json.loads((tmp_path / "results.json").read_text())
    assert written["ate_rmse_m"] == res["ate_rmse_m"]
    for name in ("trajectory_est.tum", "trajectory_gt.tum", "map.pgm", "map.yaml"):
        assert (tmp_path / name).stat().st_size > 0


def slam_uav(*args: str, capsys) -> tuple[int, str]:
    """The command line in this process: exit code and stderr."""
    from slam_uav.cli import main

    code = main(list(args))
    return code, capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["run", "--world", "small", "--bag", "run.bag"], "*.mcap"),
        (["run", "--world", "small", "--vehicles", "2", "--bag", "r.mcap"], "one vehicle"),
        (["replay", "bag", "missing.mcap"], "does not exist"),
        (["replay", "bag", "junk.mcap"], "cannot read bag"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys, args, needle):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "junk.mcap").write_bytes(b"not a bag")
    code, err = slam_uav(*args, capsys=capsys)
    assert code == 2, err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.mcap"]  # nothing written


def test_replay_of_a_bag_without_scans_exits_2(tmp_path, monkeypatch, capsys):
    from slam_uav.io.ros2_bag import BagSensors, Ros2BagWriter
    from slam_uav.types import ImuSample

    monkeypatch.chdir(tmp_path)
    sensors = BagSensors(np.zeros(3), np.zeros(3), np.zeros(3), {}, 0.025, (0.0, 4.0), 40.0)
    with Ros2BagWriter(tmp_path / "imu.mcap", sensors) as w:
        w.write_imu(ImuSample(0.0, np.zeros(3), np.zeros(3)), 0.0)
    code, err = slam_uav("replay", "bag", "imu.mcap", "--out", "o", capsys=capsys)
    assert code == 2
    assert "no /scan messages" in err
    assert not (tmp_path / "o").exists()
