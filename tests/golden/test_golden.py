"""Golden results: short missions and the Plaza replay whose outputs refactors must keep.

Each case's ``results.json`` (minus what measures the machine rather than the method: the
version and commit, wall time, real-time factor and the timing fields) and its TUM files are
committed under ``tests/golden/CASE/`` and compared exactly; the written map is compared by
its SHA-256. A change that moves a number is a bug until a separate commit says why and
regenerates the files on purpose::

    SLAM_UAV_UPDATE_GOLDEN=1 python3 -m pytest -q tests/golden

Exact comparison holds on one machine with the pinned wheels: floating-point results are
deterministic run to run (tests/integration), not across CPUs whose SIMD features differ
(numpy and the native libraries pick their kernels at run time; runs of commit 0b5ef97 on
the machine these files were made on do not reproduce the navigation tables an earlier
session measured at 0b5ef97). So
``MACHINE.json`` records what the files were made on, and on a machine with other CPU
features or library versions the cases skip with that reason instead of failing.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import platform
from pathlib import Path
from typing import Any

import pytest

from slam_uav.config import load_config
from slam_uav.mission import run_mission
from slam_uav.mission.replay import run_plaza_replay

HERE = Path(__file__).resolve().parent
PLAZA = HERE.parents[1].parent / "shared" / "datasets" / "plaza2" / "Plaza2"
UPDATE = os.environ.get("SLAM_UAV_UPDATE_GOLDEN") == "1"
SIM_TIME_S = 40.0

MISSIONS = {
    "map2_target_s0": ("map2", "target", 0),
    "map1_wall_s4": ("map1", "wall", 4),
    "small_explore_s0": ("small", "explore", 0),
    "map2_tour_s0": ("map2", "tour", 0),
}
MACHINE_KEYS = {
    "version",
    "commit",
    "wall_time_s",
    "real_time_factor",
    "timing",
    "dataset",
    "replan_ms_median",
    "replan_ms_p95",
}
MACHINE_SLAM_KEYS = {"isam_update_ms_median", "isam_update_ms_p95", "scan_ms_median", "scan_ms_p95"}
MACHINE_NAV_KEYS = {"plan_ms_median", "plan_ms_p95", "replan_ms_median", "replan_ms_p95"}
COMPARED_FILES = ("trajectory_gt.tum", "trajectory_est.tum")


NATIVE = ("numpy", "scipy", "pybullet", "gtsam", "kiss-icp", "open3d")


def machine_signature() -> dict[str, Any]:
    """What decides the floating-point results besides the code: CPU features, libraries."""
    from numpy._core._multiarray_umath import __cpu_features__

    return {
        "machine": platform.machine(),
        "cpu_features": sorted(k for k, on in __cpu_features__.items() if on),
        "packages": {name: importlib.metadata.version(name) for name in NATIVE},
    }


def method_results(results: dict[str, Any]) -> dict[str, Any]:
    """``results`` without the fields that measure the machine."""
    out = {k: v for k, v in results.items() if k not in MACHINE_KEYS}
    for block, keys in (("slam", MACHINE_SLAM_KEYS), ("nav_stats", MACHINE_NAV_KEYS)):
        if isinstance(out.get(block), dict):
            out[block] = {k: v for k, v in out[block].items() if k not in keys}
    return out


def outputs_of(folder: Path) -> dict[str, str]:
    """What a case is compared on: name -> text."""
    results = json.loads((folder / "results.json").read_text())
    got = {"results.json": json.dumps(method_results(results), indent=1, sort_keys=True) + "\n"}
    for name in COMPARED_FILES:
        if (folder / name).exists():
            got[name] = (folder / name).read_text()
    if (folder / "map.pgm").exists():
        got["map.sha256"] = hashlib.sha256((folder / "map.pgm").read_bytes()).hexdigest() + "\n"
    return got


def check_or_update(case: str, folder: Path) -> None:
    got = outputs_of(folder)
    golden = HERE / case
    if UPDATE:
        golden.mkdir(exist_ok=True)
        for old in golden.iterdir():
            old.unlink()
        for name, text in got.items():
            (golden / name).write_text(text)
        (HERE / "MACHINE.json").write_text(json.dumps(machine_signature(), indent=1) + "\n")
        return
    assert golden.is_dir(), f"no golden files for {case}: run with SLAM_UAV_UPDATE_GOLDEN=1"
    made_on = json.loads((HERE / "MACHINE.json").read_text())
    if made_on != machine_signature():
        pytest.skip("golden files were made on another CPU or library set (MACHINE.json)")
    expected = {p.name: p.read_text() for p in golden.iterdir()}
    assert sorted(got) == sorted(expected)
    for name in expected:
        assert got[name] == expected[name], f"{case}/{name} differs from the golden file"


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(MISSIONS))
def test_mission_matches_its_golden_results(case, tmp_path):
    world, nav, start = MISSIONS[case]
    cfg = load_config(None, ["seed=0", f"mission.max_time_s={SIM_TIME_S}"])
    run_mission(world, nav, start, cfg, tmp_path, rrd_path=None)
    check_or_update(case, tmp_path)


@pytest.mark.slow
@pytest.mark.skipif(not PLAZA.with_name("Plaza2_DR.txt").exists(), reason="no ../shared Plaza2")
def test_plaza_replay_matches_its_golden_results(tmp_path):
    run_plaza_replay(PLAZA, tmp_path)
    check_or_update("plaza2_replay", tmp_path)
