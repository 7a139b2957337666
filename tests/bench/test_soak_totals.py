"""benchmarks/soak_totals.py: the totals of result stores, read through ResultStore."""

from __future__ import annotations

import pytest

from benchmarks.soak_totals import main
from slam_uav.bench.spec import RunSpec
from slam_uav.bench.store import ResultStore


def _results(world: str, start: int, completed: bool, ate: float) -> dict:
    return {
        "world": world,
        "start": start,
        "completed": completed,
        "reason": "coverage" if completed else "unreachable",
        "sim_time_s": 50.0 + start,
        "coverage": 0.96 if completed else 0.45,
        "distance_m": 20.0 + start,
        "collisions": start % 2,
        "slam": {"ate_fused_m": ate},
        "nav_stats": {"min_obstacle_distance_m": 0.5 - 0.01 * start},
        "commit": "abc1234",
    }


def test_totals_count_every_record_and_name_the_worst(tmp_path, capsys):
    store = ResultStore(tmp_path / "sweep" / "store")
    for start, (done, ate) in enumerate([(True, 0.02), (False, 0.03), (True, 0.09)]):
        spec = RunSpec.nav("w.yaml", "target", start, 0)
        store.save(f"{start:064x}", spec, "ok", {"results": _results("w", start, done, ate)})
    store.save(f"{9:064x}", RunSpec.nav("w.yaml", "target", 9, 0), "failed", None, "boom")
    (store.records_dir / "ff").mkdir()
    (store.records_dir / "ff" / f"{'f' * 64}.json").write_text("{not json")

    assert main([str(tmp_path / "sweep")]) == 0
    out = capsys.readouterr().out
    assert "4 records, 1 failed, 1 corrupt, 1 collisions, 2 completed" in out
    assert "not completed: w start 1: unreachable at 51 s" in out
    assert "max 0.090 m (w start 2)" in out
    assert "nearest obstacle 0.480 m" in out


def test_a_folder_without_a_store_is_one_line_and_exit_code_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([str(tmp_path)])
    assert exit_info.value.code == 2
    assert capsys.readouterr().err.strip() == f"error: no result store in {tmp_path}"
