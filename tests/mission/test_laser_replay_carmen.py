"""``replay laser`` on a CARMEN text log end to end: a synthetic FLASER/ODOM log (gzip) of a
box-room loop with drifting odometry, scored on relations written in the benchmark's format."""

from __future__ import annotations

import gzip
import json

import numpy as np

from slam_uav.cli import main
from tests.mission.test_laser_replay import synthetic_log, truth_relations


def _carmen_text(log) -> str:
    lines = ["# synthetic CARMEN log", "PARAM laser_front_laser_fov 180"]
    t0 = 1_000_000.0  # Unix-like stamps, as the benchmark's logs have
    for scan, odom in zip(log.scans, log.odom_xy_yaw, strict=True):
        r = np.where(np.isfinite(scan.ranges_m), scan.ranges_m, 81.83)
        ranges = " ".join(f"{v:.3f}" for v in r)
        pose = f"{odom[0]:.6f} {odom[1]:.6f} {odom[2]:.6f}"
        stamp = f"{t0 + scan.t:.6f}"
        lines.append(f"ODOM {pose} 0 0 0 {stamp} synth {stamp}")
        lines.append(f"FLASER {r.size} {ranges} {pose} {pose} {stamp} synth {stamp}")
    return "\n".join(lines) + "\n"


def test_a_carmen_log_replays_and_scores_like_the_same_log_in_memory(tmp_path, capsys):
    log, truth = synthetic_log(0, 10.0, 7.0)
    path = tmp_path / "synthetic.log.gz"
    path.write_bytes(gzip.compress(_carmen_text(log).encode()))
    t = np.array([s.t for s in log.scans])
    t1, t2, exp, _ = truth_relations(t, truth, 0)
    rel = tmp_path / "synthetic.relations"
    rows = [
        f"{1e6 + a:.6f} {1e6 + b:.6f} {d[0]:.6f} {d[1]:.6f} 0 0 0 {d[2]:.6f}"
        for a, b, d in zip(t1, t2, exp, strict=True)
    ]
    rel.write_text("\n".join(rows) + "\n")
    out = tmp_path / "out"
    assert (
        main(["replay", "laser", str(path), "--relations", str(rel), "--out", str(out), "--no-rrd"])
        == 0
    )
    res = json.loads((out / "results.json").read_text())
    assert res["scans"] == len(log.scans)
    assert res["relations_used"] == len(t1)
    assert res["trans_error_m_mean"] < 0.02
    assert res["rot_error_deg_mean"] < 0.3
    assert res["loop_closures"] >= 1
    assert "CARMEN" in res["log"] or "carmen" in res["log"].lower()
