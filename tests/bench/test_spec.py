"""RunSpec is the one run spec of every kind of run; its JSON form (part of the store key) and
the run key of given inputs are pinned to what stores made before it was the only one hold."""

from __future__ import annotations

import pytest

from slam_uav.bench.runs import RUNNERS
from slam_uav.bench.spec import RUN_KINDS, RunSpec
from slam_uav.bench.store import run_key

CODE = {"version": "0", "commit": "c", "source_sha256": "s"}


def test_every_kind_has_a_runner():
    assert set(RUNNERS) == set(RUN_KINDS)


def test_named_constructors_build_the_specs_the_sweeps_always_built():
    assert RunSpec.nav("small", "wall", 3, 1, ["a=1"]) == RunSpec(
        "nav", "small", "wall", 3, 1, ("a=1",)
    )
    assert RunSpec.slam("map1", "faults", 2) == RunSpec("slam", "map1", "faults", 0, 2, ())


def test_case_names_the_run_as_the_results_always_did():
    nav = RunSpec.nav("small", "target", 3, 1).case()
    assert list(nav.items()) == [("world", "small"), ("nav", "target"), ("start", 3), ("seed", 1)]
    slam = RunSpec.slam("map1", "fused+lc", 2).case()
    assert list(slam.items()) == [("world", "map1"), ("seed", 2), ("variant", "fused+lc")]
    with pytest.raises(ValueError, match="unknown run kind"):
        RunSpec("teleport", "small", "x", 0, 0).case()


def test_config_overrides_in_the_order_they_apply():
    assert RunSpec.nav("small", "wall", 0, 4, ("a=1",)).config_overrides() == ["a=1", "seed=4"]
    assert RunSpec.slam("small", "fused", 4, ("a=1",)).config_overrides() == [
        "a=1", "seed=4", "slam.loop_closure.enabled=false",
    ]  # fmt: skip


def test_json_form_round_trips_and_is_unchanged():
    spec = RunSpec.nav("small", "target", 3, 1, ("mission.max_time_s=5",))
    assert spec.as_dict() == {
        "kind": "nav", "world": "small", "algorithm": "target", "start": 3, "seed": 1,
        "overrides": ["mission.max_time_s=5"],
    }  # fmt: skip
    assert RunSpec.from_dict(spec.as_dict()) == spec


def test_run_key_is_the_key_of_stores_made_before():
    """Computed with the code before RunSpec replaced NavCase and Case (commit 6c48a2d)."""
    nav = RunSpec("nav", "small", "target", 3, 1, ("mission.max_time_s=5",))
    slam = RunSpec("slam", "map1", "fused+lc", 0, 2)
    assert run_key(nav, {"seed": 1}, {"name": "small"}, CODE) == (
        "738625b5a2c7664912af129f9e9c061c6413f268f400a4823c0612d94bd1119b"
    )
    assert run_key(slam, {"seed": 2}, {"name": "map1"}, CODE) == (
        "3bded00987408e754ff77a1c786230501c9ee8eec1080ec3485fad90b08f0be7"
    )


def test_a_team_spec_round_trips_and_names_its_size():
    team = RunSpec.nav("map2", "target", 4, 0, (), vehicles=3)
    assert team.as_dict()["vehicles"] == 3
    assert RunSpec.from_dict(team.as_dict()) == team
    assert team.case() == {"world": "map2", "nav": "target", "start": 4, "seed": 0, "vehicles": 3}
    single = RunSpec.nav("map2", "target", 4, 0)
    assert "vehicles" not in single.as_dict() and "vehicles" not in single.case()


def test_the_speedup_table_divides_by_the_same_start():
    from slam_uav.eval.team_bench import speedup_markdown, speedup_ratios

    def row(n, start, t95):
        nav = "target" if n == 1 else f"target x{n}"
        return {"world": "w", "nav": nav, "start": start, "seed": 0, "vehicles": n,
                "t95_s": t95, "completed": True, "collisions": 0, "distance_m": 10.0,
                "min_separation_m": 2.0 if n > 1 else None, "overlap_rate": 0.2,
                "comms_bytes_sent": 1e6}  # fmt: skip

    rows = [row(1, 0, 100.0), row(1, 1, 200.0), row(2, 0, 60.0), row(2, 1, 80.0)]
    assert speedup_ratios(rows)[("w", "target", 2)] == [0.6, 0.4]
    table = speedup_markdown(rows)
    assert "| w | target | 2 | 2 | 2 | 0 | 70.0 ± 14.1 (2/2) | 0.50 [0.40, 0.60] |" in table
    assert speedup_markdown([row(1, 0, 100.0)]) == ""


def test_a_run_with_faults_keeps_them_in_its_key_and_config_and_one_without_keeps_its_old_key():
    clean = RunSpec.nav("small", "target", 2, 0)
    assert "faults" not in clean.as_dict()  # every stored run without faults keeps its key
    faulty = RunSpec.nav("small", "target", 2, 0, faults=("lidar_blackout@40:3",))
    d = faulty.as_dict()
    assert d["faults"] == ["lidar_blackout@40:3"] and d != clean.as_dict()
    assert RunSpec.from_dict(d) == faulty
    events = faulty.config().faults
    assert [(e.kind, e.t_s) for e in events] == [("lidar_blackout", 40.0)]
    assert clean.config().faults == []
