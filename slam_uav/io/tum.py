"""TUM RGB-D trajectory files: one pose per line, ``t x y z qx qy qz qw``.

Times are seconds, positions metres in the world frame (REP-103), quaternions ``(x, y, z, w)``
rotating the body frame into the world frame. The format is what ``evo_ape tum`` and
``evo_traj tum`` read: space-separated, ``#`` starts a comment line.
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np

from slam_uav.errors import UserError
from slam_uav.io.atomic import atomic_write_text

# 1 ns in time, 1 nm in position, 1e-9 in the quaternion: far below anything simulated.
_FMT = ["%.9f"] * 8


def format_tum(t: np.ndarray, positions: np.ndarray, quaternions_xyzw: np.ndarray) -> str:
    """The TUM text for ``N`` poses (see :func:`write_tum` for the arguments)."""
    table = _stack(t, positions, quaternions_xyzw)
    buf = io.StringIO()
    np.savetxt(buf, table, fmt=_FMT, delimiter=" ")
    return buf.getvalue()


def write_tum(
    path: str | os.PathLike[str],
    t: np.ndarray,
    positions: np.ndarray,
    quaternions_xyzw: np.ndarray,
) -> None:
    """Write a trajectory to ``path`` atomically (a temporary file renamed into place).

    ``t`` is ``(N,)`` s, ``positions`` ``(N, 3)`` m (world frame), ``quaternions_xyzw``
    ``(N, 4)`` body-to-world. Raises ``ValueError`` for inconsistent shapes or non-finite
    values (a bug in the caller) and :class:`UserError` when ``path`` cannot be written.
    """
    atomic_write_text(path, format_tum(t, positions, quaternions_xyzw))


def read_tum(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a TUM file: ``(t (N,) s, xyz (N, 3) m, q (N, 4) xyzw)``, all float64.

    Blank lines and ``#`` comments are skipped. Raises :class:`UserError` for a missing or
    malformed file, a non-finite value included (the message names the file and, when it
    can, the line).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"cannot read trajectory {path}: {exc}") from exc
    table = _parse(text, path)
    return table[:, 0].copy(), table[:, 1:4].copy(), table[:, 4:8].copy()


def _stack(t: np.ndarray, positions: np.ndarray, quaternions_xyzw: np.ndarray) -> np.ndarray:
    """Check shapes and finiteness, return the ``(N, 8)`` table."""
    t = np.asarray(t, dtype=float).reshape(-1)
    positions = np.asarray(positions, dtype=float)
    quaternions_xyzw = np.asarray(quaternions_xyzw, dtype=float)
    n = t.size
    if positions.shape != (n, 3) or quaternions_xyzw.shape != (n, 4):
        raise ValueError(
            f"TUM rows need t (N,), positions (N, 3), quaternions (N, 4); got {t.shape}, "
            f"{positions.shape}, {quaternions_xyzw.shape}"
        )
    table = np.column_stack((t, positions, quaternions_xyzw)) if n else np.empty((0, 8))
    if not np.all(np.isfinite(table)):
        raise ValueError("TUM rows must be finite (evo cannot read nan or inf)")
    return table


def _parse(text: str, path: Path) -> np.ndarray:
    """Parse TUM text into an ``(N, 8)`` float array."""
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = line.replace(",", " ").split()
        if len(fields) != 8:
            raise UserError(f"{path}:{lineno}: expected 8 values 't x y z qx qy qz qw'")
        try:
            row = [float(f) for f in fields]
        except ValueError as exc:
            raise UserError(f"{path}:{lineno}: {exc}") from exc
        if not all(math.isfinite(v) for v in row):  # what write_tum refuses to write
            raise UserError(f"{path}:{lineno}: non-finite value")
        rows.append(row)
    return np.array(rows, dtype=float).reshape(-1, 8)
