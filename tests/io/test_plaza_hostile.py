"""Hostile Plaza datasets: any text or MATLAB file gives a dataset or one UserError line, and
the replay of a readable but hostile dataset gives results or one UserError line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.io import savemat
from user_errors import result_or_user_error

from slam_uav.config import ReplayConfig
from slam_uav.errors import UserError
from slam_uav.io.plaza import plaza_paths, read_plaza
from slam_uav.mission.replay import run_plaza_replay

BEACONS = {0: (10.0, 0.0), 1: (0.0, 12.0), 5: (-9.0, 1.0), 6: (1.0, -11.0)}


def _loop_dataset(steps: int = 240) -> dict[str, np.ndarray]:
    """A robot driving a 5 m circle at 1 m/s among four beacons: odometry every 0.1 s and a
    range every 0.2 s (exact; a small, quick replay)."""
    t = np.arange(steps) * 0.1
    dr = np.column_stack((t, np.full(steps, 0.1), np.full(steps, 0.02)))
    heading = np.cumsum(dr[:, 2])
    xy = np.cumsum(0.1 * np.column_stack((np.cos(heading), np.sin(heading))), axis=0)
    gt = np.column_stack((t, xy, heading))
    ids = np.array(sorted(BEACONS))
    rows = []
    for k in range(0, steps, 2):
        j = ids[(k // 2) % len(ids)]
        rows.append((t[k], 1, j, float(np.hypot(*(xy[k] - BEACONS[j])))))
    tl = np.array([(j, *BEACONS[j]) for j in ids], dtype=float)
    return {"DR": dr, "TD": np.array(rows), "GT": gt, "TL": tl, "DRp": gt.copy()}


def _write(folder: Path, data: dict[str, np.ndarray], raw: dict[str, bytes] | None = None):
    prefix = folder / "Loop"
    dr_path, td_path, mat_path = plaza_paths(prefix)
    raw = raw or {}
    dr_path.write_bytes(raw.get("DR") or _table(data["DR"]))
    td_path.write_bytes(raw.get("TD") or _table(data["TD"]))
    if "mat" in raw:
        mat_path.write_bytes(raw["mat"])
    else:
        savemat(str(mat_path), {k: data[k] for k in ("GT", "TL", "DRp")})
    return prefix


def _table(rows: np.ndarray) -> bytes:
    return "".join(" ".join(repr(float(v)) for v in row) + "\n" for row in rows).encode()


BASE = _loop_dataset()
TEXT = {"DR": _table(BASE["DR"]), "TD": _table(BASE["TD"])}


@settings(max_examples=40)
@given(which=st.sampled_from(["DR", "TD", "mat"]), data=st.binary(max_size=300))
def test_random_bytes_in_any_file(tmp_path, which, data):
    result_or_user_error(read_plaza, _write(tmp_path, BASE, {which: data}))


@settings(max_examples=40)
@given(
    which=st.sampled_from(["DR", "TD"]),
    cut=st.floats(0.0, 1.0),
    flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.sampled_from(b"-.e9 \n#x")), max_size=4),
)
def test_truncated_or_mutated_text_files(tmp_path, which, cut, flips):
    data = bytearray(TEXT[which])
    for where, b in flips:
        data[int(where * (len(data) - 1))] = b
    raw = {which: bytes(data[: max(1, int(cut * len(data)))])}
    result_or_user_error(read_plaza, _write(tmp_path, BASE, raw))


mat_values = st.one_of(
    st.sampled_from(["text", [[1.0 + 2.0j, 0, 0, 0]], np.zeros((2, 2, 4)), np.zeros((0, 4))]),
    st.lists(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=5),
             min_size=1, max_size=3).filter(lambda rows: len({len(r) for r in rows}) == 1),
)  # fmt: skip


@settings(max_examples=40)
@given(key=st.sampled_from(["GT", "TL", "DRp", "other"]), value=mat_values)
def test_any_matlab_variable(tmp_path, key, value):
    data = dict(BASE)
    prefix = _write(tmp_path, data)
    variables = {k: data[k] for k in ("GT", "TL", "DRp")}
    variables[key] = value
    savemat(str(plaza_paths(prefix)[2]), variables)
    result_or_user_error(read_plaza, prefix)


def test_beacon_ids_beyond_an_integer_are_one_line(tmp_path):
    data = {k: v.copy() for k, v in BASE.items()}
    data["TL"][0, 0] = data["TD"][0, 2] = 1e300  # same id in both files, no int64 holds it
    data["TD"][data["TD"][:, 2] == 0, 2] = 1e300
    got = result_or_user_error(read_plaza, _write(tmp_path, data))
    assert isinstance(got, UserError)


# -- the replay of readable, hostile data (small: a quick back end)

OPTIONS = ReplayConfig(init_window_m=6.0)
COLUMNS = {"DR": [0, 1, 1, 2], "TD": [0, 3, 3, 1]}  # the numbers the back end works with
cells = st.sampled_from(["DR", "TD"]).flatmap(
    lambda k: st.tuples(st.just(k), st.integers(0, len(BASE[k]) - 1), st.sampled_from(COLUMNS[k]))
)
hostile_numbers = st.sampled_from([0.0, -1.0, 1e-300, 1e6, -1e6, 1e300, -1e300, 3.0])


def test_the_clean_loop_replays(tmp_path):
    res = run_plaza_replay(_write(tmp_path, BASE), tmp_path / "out", options=OPTIONS)
    assert res["ate_rmse_m"] is not None and res["ate_rmse_m"] < 1.0


def _replay_edited(folder: Path, edits) -> None:
    data = {k: v.copy() for k, v in BASE.items()}
    for (table, row, col), value in edits:
        data[table][row, col] = value
    out = folder / "out"
    got = result_or_user_error(run_plaza_replay, _write(folder, data), out, options=OPTIONS)
    if not isinstance(got, UserError):
        json.loads((out / "results.json").read_text())


@settings(max_examples=15)
@given(edits=st.lists(st.tuples(cells, hostile_numbers), min_size=1, max_size=3))
def test_the_replay_of_hostile_numbers(tmp_path, edits):
    _replay_edited(tmp_path, edits)


@pytest.mark.parametrize(
    "edit",
    [(("DR", 50, 1), 1e300), (("TD", 10, 3), 1e300), (("DR", 100, 1), -1e6)],
    ids=["step-1e300", "range-1e300", "step-minus-1e6"],
)
def test_the_replay_of_numbers_the_back_end_cannot_solve(tmp_path, edit):
    """Old: TypeError in the trilateration (1e300), GTSAM IndeterminateSystem (-1e6)."""
    _replay_edited(tmp_path, [edit])


@pytest.mark.parametrize("steps", [1, 2, 5])
def test_the_replay_of_a_very_short_dataset(tmp_path, steps):
    data = _loop_dataset(steps)
    result_or_user_error(run_plaza_replay, _write(tmp_path, data), tmp_path / "o", options=OPTIONS)
