"""``slam-uav replay laser`` / ``bench laser`` through the CLI on committed slices of the
benchmark's logs (issue 19); the bound on the ACES slice is what was measured, with margin."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from slam_uav.cli import main
from slam_uav.io.tum import read_tum

DATA = Path(__file__).parents[1] / "data" / "laser_logs"
ACES = DATA / "aces_first_200s.bag"
ACES_RELATIONS = DATA / "aces_first_200s.relations"
INTEL = DATA / "intel_first_10s.bag"
# measured at the commit that added this test: 0.0419 m / 0.275 deg over 199 relations
# (Cartographer's full-log figure on ACES is 0.0375 m / 0.373 deg)
ACES_200S_BOUND = (0.05, 0.35)


@pytest.fixture(scope="module")
def aces_replay(tmp_path_factory) -> tuple[int, Path]:
    out = tmp_path_factory.mktemp("aces")
    code = main(
        ["replay", "laser", str(ACES), "--relations", str(ACES_RELATIONS), "--out", str(out)]
    )
    return code, out


def test_the_first_200_s_of_aces_replay_within_the_measured_bound(aces_replay):
    code, out = aces_replay
    assert code == 0
    res = json.loads((out / "results.json").read_text())
    assert res["relations_used"] == 199
    assert res["trans_error_m_mean"] < ACES_200S_BOUND[0]
    assert res["rot_error_deg_mean"] < ACES_200S_BOUND[1]
    assert res["loop_closures"] >= 1
    # the odometry row is there; ACES's wheels are good in translation over a relation's
    # ~0.3 m (0.037 m here), poor in heading (0.86 deg): the scan matching fixes that
    assert res["odometry_only"]["rot_error_deg_mean"] > 2 * res["rot_error_deg_mean"]
    for key in ("trans_error_m_std", "rot_error_deg_std", "real_time_factor", "scans"):
        assert key in res


def test_the_replay_writes_every_scan_pose_a_map_and_a_recording(aces_replay):
    _, out = aces_replay
    res = json.loads((out / "results.json").read_text())
    t, xyz, q = read_tum(out / "trajectory.tum")
    assert len(t) == res["scans"] == 1244
    assert np.all(np.diff(t) >= 0)
    assert np.allclose(xyz[:, 2], 0.0)
    assert (out / "map.pgm").stat().st_size > 1000
    assert "resolution: 0.05" in (out / "map.yaml").read_text()
    assert (out / "run.rrd").stat().st_size > 1000


def test_without_relations_the_replay_still_maps_and_reports(tmp_path, capsys):
    code = main(["replay", "laser", str(INTEL), "--out", str(tmp_path), "--no-rrd"])
    assert code == 0
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["scans"] == 53
    assert "trans_error_m_mean" not in res
    assert (tmp_path / "map.pgm").exists()
    assert not (tmp_path / "run.rrd").exists()


@pytest.mark.parametrize(
    "content",
    [b"\x00\x01garbage\xff" * 50, b"#ROSBAG V2.0\nnot really", b"FLASER 3 1 2\n"],
)
def test_a_bad_log_is_one_line_and_exit_2(tmp_path, capsys, content):
    bad = tmp_path / "bad.log"
    bad.write_bytes(content)
    code = main(["replay", "laser", str(bad), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("slam-uav: error:")
    assert err.count("\n") == 1
    assert not (tmp_path / "out" / "results.json").exists()


def test_bad_options_and_relations_exit_2(tmp_path, capsys):
    assert main(["replay", "laser", str(INTEL), "--odometry", "gps"]) == 2
    rel = tmp_path / "bad.relations"
    rel.write_text("1 2 3\n")
    assert (
        main(["replay", "laser", str(INTEL), "--relations", str(rel), "--out", str(tmp_path)]) == 2
    )
    missing = main(["replay", "laser", str(tmp_path / "none.bag"), "--out", str(tmp_path)])
    assert missing == 2
    gz = tmp_path / "empty.log.gz"
    gz.write_bytes(gzip.compress(b"# no scans\n"))
    assert main(["replay", "laser", str(gz), "--out", str(tmp_path / "g")]) == 2


def test_bench_laser_tabulates_our_rows_beside_the_published(tmp_path, capsys):
    code = main(["bench", "laser", str(INTEL), "--out", str(tmp_path), "--no-kiss"])
    assert code == 0
    table = (tmp_path / "table.md").read_text()
    assert "slam_uav (point-to-line + loop closure)" in table
    assert "Cartographer (Hess et al. 2016)" in table  # the file's name says Intel
    assert (tmp_path / "intel_first_10s.png").exists()
    assert (tmp_path / "results.csv").read_text().startswith("log,dataset,method")
