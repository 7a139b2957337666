"""``--fault KIND@T[:ARGS]`` and the ``faults`` config section (issue 18): parsing into the
section's event models, one-line errors, and ``results.json``'s ``faults`` of short missions."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from slam_uav.config import (
    AnchorOutageFault,
    ImuBiasStepFault,
    LidarBlackoutFault,
    MotorDegradationFault,
    WindFault,
    load_config,
    parse_fault,
)
from slam_uav.errors import UserError

GOOD = [
    ("lidar_blackout@40:3", LidarBlackoutFault, {"t_s": 40.0, "end_s": 43.0}),
    ("anchor_outage@60:0.5", AnchorOutageFault, {"fraction": 0.5, "end_s": math.inf}),
    ("anchor_outage@5:anchor_ids=1/3,t_end_s=9", AnchorOutageFault, {"anchor_ids": [1, 3]}),
    ("anchor_outage@5:anchor_ids=2", AnchorOutageFault, {"anchor_ids": [2], "end_s": math.inf}),
    ("wind@0:1.0", WindFault, {"speed_mps": 1.0, "gust_std_mps": 0.0}),
    ("wind@0:2,90,0.3,1.5,20", WindFault, {"direction_deg": 90.0, "gust_tau_s": 1.5}),
    ("wind@0:velocity_mps=1/-0.5/0", WindFault, {"velocity_mps": [1.0, -0.5, 0.0]}),
    (" motor_degradation @ 10 : 0.3, 2 ", MotorDegradationFault, {"fraction": 0.3, "rotor": 2}),
    ("imu_bias_step@3:0/0/0.05", ImuBiasStepFault, {"gyro_bias_rps": [0.0, 0.0, 0.05]}),
    ("lidar_blackout@1:vehicle=1,duration_s=2", LidarBlackoutFault, {"vehicle": 1, "end_s": 3}),
]


@pytest.mark.parametrize(("text", "cls", "fields"), GOOD)
def test_good_fault_strings_give_the_section_models(text, cls, fields):
    event = parse_fault(text)
    assert type(event) is cls
    for name, value in fields.items():
        assert getattr(event, name) == value
    # the same event as the config section gives it
    section = load_config(None, [f"faults=[{event.model_dump_json()}]"]).faults[0]
    assert section == event


BAD = [
    ("bogus@1", "unknown fault kind 'bogus'"),
    ("lidar_blackout", "no start time"),
    ("lidar_blackout@x", "t_s"),
    ("lidar_blackout@-1", "t_s"),
    ("lidar_blackout@1:-3", "duration_s"),
    ("lidar_blackout@1:3,4", "too many values"),
    ("wind@1:foo=2", "unknown field 'foo'"),
    ("wind@1:1,speed_mps=2", "repeated field 'speed_mps'"),
    ("anchor_outage@1:0.5,anchor_ids=1", "fraction or anchor_ids"),
    ("lidar_blackout@5:t_end_s=3", "must be after t_s"),
    ("lidar_blackout@5:2,t_end_s=9", "duration_s or t_end_s"),
    ("sonar_dropout@1:mode=loud", "mode"),
    ("imu_bias_step@1:1/2", "gyro_bias_rps"),
    ("motor_degradation@1:0.5,4", "rotor"),
    ("uwb_multipath_burst@1:outlier_bias_min_m=4,outlier_bias_max_m=1", "outlier_bias_min_m"),
]


@pytest.mark.parametrize(("text", "needle"), BAD)
def test_bad_fault_strings_are_one_line_user_errors(text, needle):
    with pytest.raises(UserError) as err:
        parse_fault(text)
    message = str(err.value)
    assert needle in message and "\n" not in message and message.startswith(f"--fault '{text}'")


def slam_uav(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "slam_uav", *args], capture_output=True, text=True, timeout=300
    )


def test_a_bad_fault_option_exits_2_with_one_line(tmp_path):
    res = slam_uav("run", "--world", "small", "--fault", "lidar_blackout@", "--out", str(tmp_path))
    assert res.returncode == 2
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "--fault 'lidar_blackout@'" in lines[0], res.stderr
    assert not (tmp_path / "results.json").exists()


def test_a_mission_lists_the_faults_it_was_given_and_which_fired(tmp_path):
    config = tmp_path / "faults.toml"
    config.write_text('[[faults]]\nkind = "wind"\nt_s = 0.0\nspeed_mps = 0.5\n')
    args = ["run", "--world", "small", "--nav", "target", "--max-time", "3", "--no-rrd", "-q"]
    args += ["--config", str(config), "--fault", "lidar_blackout@1:1", "--fault", "comms_loss@1"]
    res = slam_uav(*args, "--fault", "sonar_dropout@30", "--out", str(tmp_path / "run"))
    assert res.returncode == 0, res.stderr
    faults = json.loads((tmp_path / "run" / "results.json").read_text())["faults"]
    assert [(f["kind"], f["t"], f["t_end"], f["fired"]) for f in faults] == [
        ("wind", 0.0, None, True),  # the config file's first, then --fault in order
        ("lidar_blackout", 1.0, 2.0, True),
        ("comms_loss", 1.0, None, False),  # one vehicle: no radio to cut
        ("sonar_dropout", 30.0, None, False),  # after the run ended
    ]
    assert faults[0]["speed_mps"] == 0.5 and faults[0]["applied"] == 3 * 240
    assert faults[1]["applied"] == 40  # 40 Hz scans for 1 s
