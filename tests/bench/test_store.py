"""The result store and the stored sweep: keys, atomic records, resume after an interruption,
corrupt records rerun, failed runs kept unless retried."""

from __future__ import annotations

import json

import pytest

from slam_uav.bench.spec import RunSpec
from slam_uav.bench.store import ResultStore, code_version, run_key
from slam_uav.bench.sweep import resolved_inputs, run_sweep

SPECS = [
    RunSpec("nav", "small", "target", start, 0, ("mission.max_time_s=5",)) for start in range(4)
]


def fake_run(spec: RunSpec) -> dict:
    """Stands in for a mission: a result that depends on the spec only."""
    return {"case": spec.as_dict(), "results": {"value": spec.start * 10 + spec.seed}}


def test_key_depends_on_spec_config_world_and_code():
    spec = SPECS[0]
    cfg, world = resolved_inputs(spec)
    code = code_version()
    key = run_key(spec, cfg, world, code)
    assert key == run_key(spec, cfg, world, code)
    other_seed = RunSpec(spec.kind, spec.world, spec.algorithm, spec.start, 1, spec.overrides)
    assert run_key(other_seed, *resolved_inputs(other_seed), code) != key
    tweaked = RunSpec(
        spec.kind, spec.world, spec.algorithm, spec.start, 0, ("nav.target.speed_mps=0.5",)
    )
    assert run_key(tweaked, *resolved_inputs(tweaked), code) != key
    assert run_key(spec, cfg, world, {**code, "commit": "elsewhere"}) != key
    assert run_key(spec, {**cfg, "seed": 9}, world, code) != key


def test_record_roundtrip_and_corruption(tmp_path):
    store = ResultStore(tmp_path)
    rec = store.save("ab" * 32, SPECS[0], "ok", {"x": 1})
    assert store.load("ab" * 32) == rec
    path = store.path_of("ab" * 32)
    path.write_text(path.read_text()[:-20])  # truncated
    assert store.load("ab" * 32) is None
    assert store.corrupt == [path]
    edited = dict(rec, result={"x": 2})  # content changed, checksum stale
    path.write_text(json.dumps(edited))
    assert ResultStore(tmp_path).load("ab" * 32) is None


def test_sweep_skips_finished_runs(tmp_path):
    store = ResultStore(tmp_path)
    first = run_sweep(SPECS, store, 1, fn=fake_run)
    assert (first.ran, first.reused) == (4, 0)
    again = run_sweep(SPECS, ResultStore(tmp_path), 1, fn=fake_run)
    assert (again.ran, again.reused) == (0, 4)
    assert [r["result"] for r in again.records] == [r["result"] for r in first.records]


def test_interrupted_sweep_resumes_and_loses_nothing(tmp_path):
    calls = []

    def interrupted(spec):
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(spec)
        return fake_run(spec)

    with pytest.raises(KeyboardInterrupt):
        run_sweep(SPECS, ResultStore(tmp_path), 1, fn=interrupted)
    assert len(list(ResultStore(tmp_path).records())) == 2  # the finished two are stored
    resumed = run_sweep(SPECS, ResultStore(tmp_path), 1, fn=fake_run)
    assert (resumed.ran, resumed.reused) == (2, 2)
    assert [r["result"]["results"]["value"] for r in resumed.records] == [0, 10, 20, 30]


def test_corrupt_record_is_rerun(tmp_path):
    run_sweep(SPECS, ResultStore(tmp_path), 1, fn=fake_run)
    store = ResultStore(tmp_path)
    victim = next(iter(sorted(store.records_dir.glob("*/*.json"))))
    victim.write_text('{"key": "not json')
    rerun = run_sweep(SPECS, ResultStore(tmp_path), 1, fn=fake_run)
    assert (rerun.ran, rerun.reused, rerun.corrupt) == (1, 3, 1)
    assert len(rerun.records) == 4


def test_failed_runs_are_kept_and_retried_on_request(tmp_path):
    def flaky(spec):
        if spec.start == 1:
            raise RuntimeError("boom")
        return fake_run(spec)

    first = run_sweep(SPECS, ResultStore(tmp_path), 1, fn=flaky)
    assert (first.ran, first.failed) == (4, 1)
    failed = [r for r in first.records if r["status"] == "failed"]
    assert len(failed) == 1 and "boom" in failed[0]["error"]
    again = run_sweep(SPECS, ResultStore(tmp_path), 1, fn=fake_run)
    assert (again.ran, again.skipped_failed) == (0, 1)
    retried = run_sweep(SPECS, ResultStore(tmp_path), 1, fn=fake_run, retry_failed=True)
    assert (retried.ran, retried.failed) == (1, 0)
    assert all(r["status"] == "ok" for r in retried.records)


def test_result_from_other_code_is_refused(tmp_path):
    def stale(spec):
        return {
            **fake_run(spec),
            "code": {"version": "0.0.0", "commit": "old", "source_sha256": "x"},
        }

    rep = run_sweep(SPECS[:1], ResultStore(tmp_path), 1, fn=stale)
    assert rep.failed == 1 and "other code" in rep.records[0]["error"]


def test_source_hash_is_part_of_the_key():
    code = code_version()
    assert len(code["source_sha256"]) == 64
    spec = SPECS[0]
    cfg, world = resolved_inputs(spec)
    assert run_key(spec, cfg, world, code) != run_key(
        spec, cfg, world, {**code, "source_sha256": "0" * 64}
    )


def die_on_start_1(spec: RunSpec) -> dict:
    """A run whose worker process dies (as on a segfault or the OOM killer)."""
    import os

    if spec.start == 1:
        os._exit(3)
    return fake_run(spec)


def test_killed_worker_loses_no_finished_run(tmp_path):
    rep = run_sweep(SPECS, ResultStore(tmp_path), 2, fn=die_on_start_1)
    assert rep.lost >= 1
    status = {r["spec"]["start"]: r["status"] for r in rep.records}
    assert status == {0: "ok", 1: "failed", 2: "ok", 3: "ok"}
    died = next(r for r in rep.records if r["spec"]["start"] == 1)
    assert "died" in died["error"]
    again = run_sweep(SPECS, ResultStore(tmp_path), 2, fn=fake_run, retry_failed=True)
    assert (again.ran, again.reused) == (1, 3)
