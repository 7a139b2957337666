"""The Plaza replay: the real Plaza2 run reaches its ATE goal; synthetic runs check the rest.

The synthetic dataset is written in the Plaza format with a known answer: a vehicle drives
loops among four beacons; its radios read 5 % long plus an offset, with multipath outliers.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.io import savemat

from slam_uav.cli import main
from slam_uav.config import ReplayConfig
from slam_uav.errors import UserError
from slam_uav.eval.trajectory_metrics import ate_rmse, rpe
from slam_uav.io.plaza import plaza_paths
from slam_uav.io.tum import read_tum
from slam_uav.mission.replay import run_plaza_replay
from slam_uav.slam.odometry_path import integrate_odometry

ROOT = Path(__file__).resolve().parents[1]
PLAZA2 = ROOT.parent / "shared" / "datasets" / "plaza2" / "Plaza2"
BEACONS = {0: (0.0, 0.0), 1: (40.0, -5.0), 5: (45.0, 35.0), 6: (-5.0, 30.0)}


def test_ate_interpolates_ground_truth_and_never_aligns():
    t_gt = np.array([0.0, 10.0])
    xy_gt = np.array([[0.0, 0.0], [10.0, 0.0]])
    t = np.array([2.5, 5.0, 7.5, 20.0])  # the last sample is outside the truth: left out
    on_truth = np.column_stack((t, np.zeros(4)))
    assert ate_rmse(t, on_truth, t_gt, xy_gt) == pytest.approx(0.0, abs=1e-12)
    shifted = on_truth + [3.0, 4.0]
    assert ate_rmse(t, shifted, t_gt, xy_gt) == pytest.approx(5.0)
    with pytest.raises(ValueError):
        ate_rmse(np.array([20.0]), np.zeros((1, 2)), t_gt, xy_gt)


def test_rpe_ignores_a_constant_offset_and_sees_drift():
    t = np.linspace(0.0, 100.0, 101)
    truth = np.column_stack((t, np.zeros_like(t)))  # 1 m/s along x
    offset = truth + [5.0, -2.0]
    assert rpe(t, offset, t, truth, 10.0)["rmse"] == pytest.approx(0.0, abs=1e-9)
    drift = truth * [1.02, 1.0]  # 2 % scale error: 0.2 m per 10 m
    stats = rpe(t, drift, t, truth, 10.0, by="distance")
    assert stats["rmse"] == pytest.approx(0.2, rel=1e-6) and stats["count"] == 91
    assert rpe(t, drift, t, truth, 5.0, by="time")["mean"] == pytest.approx(0.1, rel=1e-6)
    assert rpe(t, drift, t, truth, 1000.0)["count"] == 0


def synthetic_dataset(folder: Path, seed: int = 0, name: str = "Synth") -> Path:
    """Write ``folder/name_{DR,TD}.txt`` and ``name_.mat``; returns the prefix."""
    rng = np.random.default_rng(seed)
    dt, speed = 0.1, 2.0
    # 5 s standing still, then laps of a rounded 30 m x 20 m rectangle (turns of radius 4 m)
    turn_steps = int(round(np.pi / 2 * 4.0 / (speed * dt)))
    lap = []
    for side in (30.0 - 8.0, 20.0 - 8.0, 30.0 - 8.0, 20.0 - 8.0):
        lap += [(speed * dt, 0.0)] * int(round(side / (speed * dt)))
        lap += [(speed * dt, (np.pi / 2) / turn_steps)] * turn_steps
    steps = np.array([(0.0, 0.0)] * 50 + lap * 3)
    t = 100.0 + dt * np.arange(1, len(steps) + 1)
    truth = integrate_odometry(t, steps[:, 0], steps[:, 1], t_start=100.0)
    start = np.array([5.0, 3.0, 0.4])
    c, s = np.cos(start[2]), np.sin(start[2])
    gt_xy = start[:2] + truth.pose[:, :2] @ np.array([[c, s], [-s, c]])
    gt_yaw = truth.pose[:, 2] + start[2]
    # odometry: 1 % distance scale error, heading noise and a slow gyro-like drift
    moving = steps[:, 0] > 0
    dd = steps[:, 0] * 1.01 + moving * rng.normal(0.0, 0.005, len(steps))
    dh = steps[:, 1] + moving * (rng.normal(0.0, 0.002, len(steps)) + 0.0005)
    # ranges at 4 Hz, one beacon at a time, 5 % long + 0.5 m offset, sigma 0.3 m, 5 % NLOS
    ids = np.array(sorted(BEACONS))
    rt = np.arange(truth.t[0] + 0.05, truth.t[-1], 0.25)
    rb = ids[np.arange(len(rt)) % len(ids)]
    txy = np.column_stack(
        (np.interp(rt, truth.t, gt_xy[:, 0]), np.interp(rt, truth.t, gt_xy[:, 1]))
    )
    dist = np.hypot(*(txy - np.array([BEACONS[j] for j in rb])).T)
    nlos = rng.random(len(rt)) < 0.05
    r = 1.05 * dist + 0.5 + rng.normal(0.0, 0.3, len(rt)) + nlos * rng.uniform(1.0, 3.0, len(rt))
    prefix = folder / name
    dr_path, td_path, mat_path = plaza_paths(prefix)
    np.savetxt(dr_path, np.column_stack((t, dd, dh)))
    np.savetxt(td_path, np.column_stack((rt, np.full(len(rt), 2), rb, r)))
    gt = np.column_stack((truth.t, gt_xy, gt_yaw + np.pi))  # GT heading in another convention
    # the dataset's own dead reckoning starts at the true start pose
    drp_path = integrate_odometry(t, dd, dh, t_start=100.0)
    drp_xy = start[:2] + drp_path.pose[:, :2] @ np.array([[c, s], [-s, c]])
    drp = np.column_stack((drp_path.t, drp_xy, drp_path.pose[:, 2] + start[2]))
    tl = np.array([[j, *BEACONS[j]] for j in ids], dtype=float)
    savemat(str(mat_path), {"GT": gt, "TL": tl, "DRp": drp})
    return prefix


@pytest.fixture(scope="module")
def synthetic_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("synth")
    prefix = synthetic_dataset(folder)
    out = folder / "out"
    calls = []
    results = run_plaza_replay(prefix, out, progress=lambda done, total: calls.append(done))
    return prefix, out, results, calls


def test_synthetic_replay_beats_dead_reckoning_and_writes_its_outputs(synthetic_run):
    _, out, results, calls = synthetic_run
    assert results["ate_rmse_m"] < 0.3
    assert results["ate_online_rmse_m"] < 1.0
    assert results["ate_dead_reckoning_rmse_m"] > 3.0 * results["ate_rmse_m"]
    assert results["start_position_error_m"] < 1.0
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk["ate_rmse_m"] == pytest.approx(results["ate_rmse_m"])
    t, xyz, q = read_tum(out / "trajectory_est.tum")
    assert len(t) == results["num_keyframes"] and np.all(xyz[:, 2] == 0.0)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)
    assert len(read_tum(out / "trajectory_gt.tum")[0]) > 0
    assert calls[-1] == results["num_keyframes"] and calls == sorted(calls)


def test_synthetic_replay_recovers_the_radio_calibration(synthetic_run):
    """Offset and scale trade off; over the distances driven, the model they make fits."""
    prefix, _, results, _ = synthetic_run
    from scipy.io import loadmat

    gt = loadmat(str(plaza_paths(prefix)[2]))["GT"]
    for j in BEACONS:
        d = np.hypot(*(gt[:, 1:3] - np.array(BEACONS[j])).T)
        distances = np.percentile(d, [10, 50, 90])
        s, b = results["range_scale_error"][str(j)], results["range_bias_m"][str(j)]
        assert s == pytest.approx(0.05, abs=0.02)
        np.testing.assert_allclose((1 + s) * distances + b, 1.05 * distances + 0.5, atol=0.4)
    assert results["outliers_downweighted"] > 0


def test_the_estimate_never_sees_ground_truth(synthetic_run, tmp_path):
    """Moving GT and DRp by 100 m leaves the estimate bit for bit unchanged."""
    prefix, out, _, _ = synthetic_run
    from scipy.io import loadmat

    mat = loadmat(str(plaza_paths(prefix)[2]))
    for key in ("GT", "DRp"):
        mat[key][:, 1:3] += 100.0
    copy = tmp_path / "Moved"
    dr, td, _ = plaza_paths(prefix)
    new_dr, new_td, new_mat = plaza_paths(copy)
    new_dr.write_bytes(dr.read_bytes())
    new_td.write_bytes(td.read_bytes())
    savemat(str(new_mat), {k: mat[k] for k in ("GT", "TL", "DRp")})
    moved = run_plaza_replay(copy, tmp_path / "out")
    assert (tmp_path / "out" / "trajectory_est.tum").read_bytes() == (
        out / "trajectory_est.tum"
    ).read_bytes()
    assert moved["ate_rmse_m"] > 90.0


def test_missing_input_and_unwritable_output_are_user_errors(tmp_path, synthetic_run):
    with pytest.raises(UserError, match="Nope_DR.txt"):
        run_plaza_replay(tmp_path / "Nope", tmp_path / "out")
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(UserError, match="cannot create output folder"):
        run_plaza_replay(synthetic_run[0], blocker / "out")


def test_a_malformed_row_stops_the_replay_with_a_user_error(tmp_path):
    prefix = synthetic_dataset(tmp_path)
    td = plaza_paths(prefix)[1]
    lines = td.read_text().splitlines()
    lines[10] = "12.0 2 0"
    td.write_text("\n".join(lines) + "\n")
    with pytest.raises(UserError, match=r"Synth_TD.txt:11: expected 4 numbers"):
        run_plaza_replay(prefix, tmp_path / "out")


def test_too_few_ranges_to_initialise_is_a_user_error(tmp_path):
    prefix = synthetic_dataset(tmp_path)
    td = plaza_paths(prefix)[1]
    td.write_text("\n".join(td.read_text().splitlines()[-2:]) + "\n")
    with pytest.raises(UserError, match="too few ranges"):
        run_plaza_replay(prefix, tmp_path / "out", options=ReplayConfig(init_window_m=5.0))


def test_plaza2_replay_reaches_the_ate_goal(tmp_path):
    if not plaza_paths(PLAZA2)[0].is_file():
        pytest.skip(f"Plaza2 dataset not found at {PLAZA2} (see ../shared/datasets/README.md)")
    results = run_plaza_replay(PLAZA2, tmp_path)
    # measured 0.22 m smoothed, 0.41 m online, 31.6 m dead reckoning (DRp)
    assert results["ate_rmse_m"] <= 0.5
    assert results["ate_online_rmse_m"] <= 0.8
    assert results["ate_dead_reckoning_rmse_m"] > 20.0
    assert results["num_keyframes"] > 1000 and results["num_ranges"] == 1816
    # the radios read ~7 % long (the README's +1.9..3.7 m "bias" is mostly a scale error)
    for j in ("0", "1", "5", "6"):
        assert 0.04 < results["range_scale_error"][j] < 0.10


def test_the_replay_command_takes_its_options_from_the_config(tmp_path, synthetic_run):
    """``--config`` and ``--set`` reach the replay section; the results name what ran."""
    prefix = synthetic_run[0]
    conf = tmp_path / "replay.toml"
    conf.write_text("[replay]\ninit_window_m = 20.0\n[replay.graph]\nrange_sigma_m = 0.5\n")
    out = tmp_path / "out"
    args = ["replay", "plaza", str(prefix), "--out", str(out), "--config", str(conf)]
    assert main([*args, "--set", "replay.keyframe_distance_m=0.7"]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["options"]["keyframe_distance_m"] == 0.7
    assert results["options"]["init_window_m"] == 20.0
    assert results["config"]["range_sigma_m"] >= 0.5
    assert results["config"]["robust_kernel"] == "huber"  # replay.graph's own default kept
    assert results["num_keyframes"] < synthetic_run[2]["num_keyframes"]


def test_an_unknown_replay_key_is_one_line_exit_2(tmp_path, synthetic_run, capsys):
    args = ["replay", "plaza", str(synthetic_run[0]), "--out", str(tmp_path / "out")]
    assert main([*args, "--set", "replay.keyframe_distance=0.3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "slam-uav: error: unknown config key 'replay.keyframe_distance'"
    assert not (tmp_path / "out").exists()
