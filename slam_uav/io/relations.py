"""The SLAM benchmark's ``.relations`` files (Kümmerle et al. 2009) into
:class:`~slam_uav.io.laser_log.Relations`. File format only.

One relation a line: ``t1 t2 x y z roll pitch yaw``: the robot's pose at ``t2`` in its own
frame at ``t1`` (m, rad; times s, the log's stamps). The benchmark's relations are planar:
``z``, ``roll`` and ``pitch`` are read, must be finite, and are ignored. Blank lines and ``#``
comments are skipped. The file may be plain or gzip (told by its magic bytes). A malformed line
(not 8 numbers, a non-finite number, a stamp beyond :data:`~slam_uav.limits.MAX_STAMP_S`, a
translation beyond :data:`~slam_uav.limits.MAX_COORDINATE_M`) is one
:class:`~slam_uav.errors.UserError` line naming the file and the line number; so are more
than :data:`~slam_uav.limits.MAX_LOG_RECORDS` relations.
"""

from __future__ import annotations

import os
from array import array
from pathlib import Path

import numpy as np

from slam_uav.errors import UserError
from slam_uav.io.laser_log import Relations
from slam_uav.io.text_file import log_lines
from slam_uav.limits import MAX_LOG_RECORDS, check_log_count, coordinate_problem, stamp_problem


def read_relations(path: str | os.PathLike[str]) -> Relations:
    """The relations of ``path`` in file order (see the module docstring); :class:`UserError`
    (one line, with the line number) for a bad file."""
    path = Path(path)
    rows = array("d")  # t1 t2 x y yaw
    for lineno, line in log_lines(path, "relations file"):
        fields = line.split()
        if not fields or fields[0].startswith("#"):
            continue
        where = f"relations file {path}:{lineno}"
        check_log_count(len(rows) // 5 + 1, MAX_LOG_RECORDS, "relations", where)
        try:
            rows.extend(_relation(fields))
        except ValueError as exc:
            raise UserError(f"{where}: {' '.join(str(exc).split())[:200]}") from None
    table = np.frombuffer(rows, dtype=np.float64).reshape(-1, 5)
    return Relations(t1=table[:, 0].copy(), t2=table[:, 1].copy(), delta_xy_yaw=table[:, 2:].copy())


def _relation(fields: list[str]) -> tuple[float, float, float, float, float]:
    """``(t1, t2, x, y, yaw)`` of one line; ValueError saying what is wrong."""
    if len(fields) != 8:
        raise ValueError(f"{len(fields)} fields, expected 8 't1 t2 x y z roll pitch yaw'")
    t1, t2, x, y, z, roll, pitch, yaw = map(float, fields)
    for problem in (stamp_problem(t1), stamp_problem(t2), coordinate_problem((x, y, z))):
        if problem:
            raise ValueError(problem)
    if not all(np.isfinite((roll, pitch, yaw))):
        raise ValueError("non-finite angle")
    return t1, t2, x, y, yaw
