"""SLAM-benchmark .relations files: known values read back, malformed lines are one UserError
line with the line number."""

from __future__ import annotations

import gzip

import numpy as np
import pytest
from user_errors import result_or_user_error

from slam_uav.errors import UserError
from slam_uav.io.relations import read_relations

TEXT = """# t1 t2 x y z roll pitch yaw
976052905.167303 976052911.885496 -0.056990 -0.128430 0.000000 0.000000 0.000000 -1.682210

976052896.784509 976052905.167303 -0.153130 -0.051420 0.5 0.01 -0.02 -2.405850
   # an indented comment
976052911.885496 976052913.712702 0.332780 -0.005920 0.000000 0.000000 0.000000 -0.019150
"""


@pytest.mark.parametrize("gz", [False, True])
def test_known_values(tmp_path, gz):
    path = tmp_path / "intel.relations"
    path.write_bytes(gzip.compress(TEXT.encode()) if gz else TEXT.encode())
    rel = read_relations(path)
    assert len(rel) == 3
    np.testing.assert_array_equal(rel.t1, [976052905.167303, 976052896.784509, 976052911.885496])
    np.testing.assert_array_equal(rel.t2, [976052911.885496, 976052905.167303, 976052913.712702])
    # z, roll, pitch are read and ignored
    np.testing.assert_array_equal(
        rel.delta_xy_yaw,
        [[-0.05699, -0.12843, -1.68221], [-0.15313, -0.05142, -2.40585],
         [0.33278, -0.00592, -0.01915]],
    )  # fmt: skip


def test_an_empty_file_has_no_relations(tmp_path):
    (tmp_path / "r").write_text("# nothing\n\n")
    rel = read_relations(tmp_path / "r")
    assert len(rel) == 0 and rel.delta_xy_yaw.shape == (0, 3)


@pytest.mark.parametrize(
    ("line", "needle"),
    [
        ("1 2 3 4 5 6 7", "7 fields, expected 8"),
        ("1 2 3 4 5 6 7 8 9", "9 fields"),
        ("1 2 x 4 5 6 7 8", "could not convert"),
        ("1 2 3 4 5 nan 7 8", "non-finite angle"),
        ("1 2 3 4 inf 6 7 8", "non-finite coordinate"),
        ("1 2 3e9 4 5 6 7 8", "farther than"),
        ("nan 2 3 4 5 6 7 8", "non-finite stamp"),
        ("1 1e300 3 4 5 6 7 8", "beyond"),
    ],
)
def test_malformed_lines(tmp_path, line, needle):
    path = tmp_path / "bad.relations"
    path.write_text(f"# header\n1 2 0 0 0 0 0 0\n{line}\n")
    got = result_or_user_error(read_relations, path)
    assert isinstance(got, UserError) and ":3: " in str(got) and needle in str(got), got


def test_unreadable_files(tmp_path):
    assert isinstance(result_or_user_error(read_relations, tmp_path / "none"), UserError)
    (tmp_path / "cut.gz").write_bytes(gzip.compress(TEXT.encode())[:40])
    assert isinstance(result_or_user_error(read_relations, tmp_path / "cut.gz"), UserError)
