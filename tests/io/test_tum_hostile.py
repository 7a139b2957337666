"""Hostile TUM trajectories: any file gives finite (t, xyz, q) arrays or one UserError line."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from slam_uav.errors import UserError
from slam_uav.io.tum import format_tum, read_tum

VALID = format_tum(
    np.arange(4.0), np.arange(12.0).reshape(4, 3), np.tile([0.0, 0.0, 0.0, 1.0], (4, 1))
).encode()


def _read(tmp_path, data: bytes):
    path = tmp_path / "traj.tum"
    path.write_bytes(data)
    try:
        t, xyz, q = read_tum(path)
    except UserError as exc:
        assert str(exc) and "\n" not in str(exc)
        return None
    assert xyz.shape == (len(t), 3) and q.shape == (len(t), 4)
    assert np.isfinite(t).all() and np.isfinite(xyz).all() and np.isfinite(q).all()
    return t


@settings(max_examples=60)
@given(data=st.binary(max_size=200))
def test_random_bytes(tmp_path, data):
    _read(tmp_path, data)


@settings(max_examples=60)
@given(
    cut=st.integers(0, len(VALID)),
    flips=st.lists(
        st.tuples(st.integers(0, len(VALID) - 1), st.sampled_from(b"-.e9 \n#,nai")), max_size=4
    ),
)
def test_truncated_or_mutated_file(tmp_path, cut, flips):
    data = bytearray(VALID)
    for i, b in flips:
        data[i] = b
    _read(tmp_path, bytes(data[:cut]))


def test_non_finite_values_are_one_line(tmp_path):
    for word in ("nan", "inf", "-inf", "1e400"):
        assert _read(tmp_path, f"0 {word} 0 0 0 0 0 1\n".encode()) is None
