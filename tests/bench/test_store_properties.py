"""The result store as properties (hypothesis): any JSON result round-trips; keys are stable
(the same inputs in any key order give the same key, other inputs another); and a record
that is cut short, altered, or was never renamed into place is never read as complete."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slam_uav.bench.spec import RunSpec
from slam_uav.bench.store import ResultStore, canonical_json, run_key
from slam_uav.io import atomic

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(10**18), 10**18) | st.text(max_size=8)
    | st.floats(allow_nan=False, allow_infinity=False),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner,
                                                                max_size=4),
    max_leaves=15,
)  # fmt: skip
specs = st.builds(
    RunSpec,
    kind=st.sampled_from(["nav", "slam"]),
    world=st.sampled_from(["small", "map2", "gen_s3"]),
    algorithm=st.sampled_from(["target", "wall", "fused"]),
    start=st.integers(0, 9),
    seed=st.integers(0, 2**32 - 1),
    overrides=st.lists(st.text(max_size=12), max_size=3).map(tuple),
)
CODE = {"version": "0.1.0", "commit": "abc", "source_sha256": "0" * 64}


def _store() -> ResultStore:
    return ResultStore(Path(tempfile.mkdtemp()))


@settings(max_examples=100)
@given(
    spec=specs,
    result=st.dictionaries(st.text(max_size=6), json_values, max_size=5),
    status=st.sampled_from(["ok", "failed"]),
    error=st.none() | st.text(max_size=20),
)
def test_save_then_load_round_trips(spec, result, status, error):
    store = _store()
    key = run_key(spec, {"seed": spec.seed}, {"name": spec.world}, CODE)
    saved = store.save(key, spec, status, result, error)
    loaded = store.load(key)
    assert loaded is not None and canonical_json(loaded) == canonical_json(saved)
    assert loaded["result"] == result and loaded["status"] == status
    assert [r["key"] for r in store.records()] == [key] and not store.corrupt


@settings(max_examples=100)
@given(spec=specs, config=st.dictionaries(st.text(max_size=5), json_values, max_size=5))
def test_keys_are_stable_and_ignore_key_order(spec, config):
    key = run_key(spec, config, {"name": spec.world}, CODE)
    assert len(key) == 64 and set(key) <= set("0123456789abcdef")
    shuffled = dict(reversed(list(config.items())))
    assert run_key(spec, shuffled, {"name": spec.world}, CODE) == key
    assert run_key(spec, {**config, "\0extra": 1}, {"name": spec.world}, CODE) != key
    other = RunSpec(spec.kind, spec.world, spec.algorithm, spec.start, spec.seed + 1)
    assert run_key(other, config, {"name": spec.world}, CODE) != key


@settings(max_examples=100)
@given(spec=specs, result=st.dictionaries(st.text(max_size=6), json_values, max_size=5),
       cut=st.floats(0.0, 1.0, exclude_max=True),
       flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), max_size=3))  # fmt: skip
def test_a_cut_or_altered_record_is_never_read_as_complete(spec, result, cut, flips):
    store = _store()
    key = run_key(spec, {}, {}, CODE)
    saved = store.save(key, spec, "ok", result)
    path = store.path_of(key)
    data = bytearray(path.read_bytes())
    for where, b in flips:
        data[int(where * (len(data) - 1))] = b
    # cut before the closing brace (the record ends with "}\n"): never complete
    path.write_bytes(bytes(data[: int(cut * (len(data) - 1))]))
    assert store.load(key) is None
    path.write_bytes(bytes(data))  # altered only: the original or nothing
    loaded = store.load(key)
    assert loaded is None or canonical_json(loaded) == canonical_json(saved)
    assert all(canonical_json(r) == canonical_json(saved) for r in store.records())


@pytest.mark.parametrize("crash", [KeyboardInterrupt, OSError])
def test_a_save_interrupted_before_the_rename_leaves_no_record(monkeypatch, crash):
    store = _store()
    spec = RunSpec("nav", "small", "target", 0, 0)
    key = run_key(spec, {}, {}, CODE)

    def fail(*_):
        raise crash("interrupted")

    monkeypatch.setattr(atomic.os, "replace", fail)
    with pytest.raises((crash, Exception)):
        store.save(key, spec, "ok", {"x": 1})
    monkeypatch.undo()
    assert store.load(key) is None and list(store.records()) == []
    leftovers = list(store.records_dir.rglob("*"))
    assert all(p.is_dir() for p in leftovers), leftovers  # no temporary file either


def test_non_finite_results_round_trip():
    store = _store()
    spec = RunSpec("nav", "small", "target", 0, 0)
    key = run_key(spec, {}, {}, CODE)
    store.save(key, spec, "ok", {"ate": math.nan, "t95": math.inf})
    loaded = store.load(key)
    assert loaded is not None and math.isnan(loaded["result"]["ate"])
