"""Config loading: files, dotted overrides, validation."""

from __future__ import annotations

import pytest

from slam_uav.config import Config, FactorGraphConfig, ReplayConfig, load_config
from slam_uav.errors import UserError


def test_defaults_are_the_paper_sensor():
    cfg = Config()
    assert cfg.lidar.beams == 1081 and cfg.lidar.fov_deg == 270.0 and cfg.lidar.rate_hz == 40.0
    assert cfg.lidar.range_max_m == 30.0 and cfg.uwb.range_noise_std_m == 0.1


def test_file_then_overrides(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("seed = 3\n[lidar]\nrate_hz = 20\n[uwb]\ndropout_probability = 0.3\n")
    cfg = load_config(path, ["lidar.rate_hz=10", "mission.cruise_altitude_m=1.2"])
    assert cfg.seed == 3
    assert cfg.lidar.rate_hz == 10.0
    assert cfg.uwb.dropout_probability == 0.3
    assert cfg.mission.cruise_altitude_m == 1.2


def test_yaml_file_and_list_values(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("quadrotor:\n  linear_drag_n_per_mps: [0.1, 0.1, 0.2]\n")
    assert load_config(path).quadrotor.linear_drag_n_per_mps == [0.1, 0.1, 0.2]


@pytest.mark.parametrize(
    "override", ["lidar.nope=1", "lidar=3", "lidar.rate_hz.x=1", "seed=-1", "imu.rate_hz=10"]
)
def test_bad_overrides_raise_user_error(override):
    with pytest.raises(UserError) as info:
        load_config(None, [override])
    assert "\n" not in str(info.value)


def test_the_replay_section_keeps_its_defaults_and_takes_overrides(tmp_path):
    replay = Config().replay
    assert replay == ReplayConfig()
    assert (replay.keyframe_distance_m, replay.init_window_m, replay.heading_hypotheses) == (
        0.5,
        25.0,
        12,
    )
    assert replay.graph.estimate_range_bias and replay.graph.robust_kernel == "huber"
    assert isinstance(replay.graph, FactorGraphConfig)
    path = tmp_path / "c.yaml"
    path.write_text("replay:\n  heading_refine: 2\n  graph:\n    range_sigma_m: 0.3\n")
    cfg = load_config(path, ["replay.keyframe_distance_m=0.3", "replay.relinearize_window=null"])
    assert cfg.replay.keyframe_distance_m == 0.3 and cfg.replay.heading_refine == 2
    assert cfg.replay.relinearize_window is None
    # setting one graph field keeps the replay's other graph defaults (not the live ones)
    assert cfg.replay.graph.range_sigma_m == 0.3 and cfg.replay.graph.robust_kernel == "huber"
    assert cfg.replay.keyframe_config().distance_m == 0.3
    assert "graph" not in cfg.replay.options() and cfg.replay.options()["heading_refine"] == 2


@pytest.mark.parametrize(
    "override",
    ["replay.nope=1", "replay.keyframe_distance_m=0", "replay.graph.nope=1", "replay=1"],
)
def test_bad_replay_overrides_raise_user_error(override):
    with pytest.raises(UserError) as info:
        load_config(None, [override])
    assert "\n" not in str(info.value)
