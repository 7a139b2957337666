"""Atomic file output: write to a temporary file in the target's directory, then rename.

A reader (or a crashed run) never sees a half-written file at the final path: either the old
file (or nothing) or the complete new one. The temporary file lives in the same directory so
the final :func:`os.replace` is a rename on one filesystem, which POSIX makes atomic.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterator
from pathlib import Path

from slam_uav.errors import UserError


def temp_path_for(path: Path) -> Path:
    """A fresh temporary path next to ``path`` (``<name>.<random>.tmp``), created empty.

    Creating it (``O_EXCL``) reserves the name, so two writers never share one; the caller
    overwrites it. The mode is the usual ``0o666 & ~umask``, so the renamed file gets the same
    permissions as a plainly written one. Raises :class:`UserError` when the directory cannot
    be written.
    """
    path = Path(path)
    for _ in range(100):
        tmp = path.with_name(f"{path.name}.{uuid.uuid4().hex[:12]}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        except OSError as exc:
            raise UserError(f"cannot write to {path.parent}: {exc.strerror or exc}") from exc
        os.close(fd)
        return tmp
    raise UserError(f"cannot create a temporary file next to {path}")


def remove_quietly(path: Path) -> None:
    """Delete ``path`` if it exists; never raises for a missing file."""
    with contextlib.suppress(FileNotFoundError):
        Path(path).unlink()


def commit(tmp: Path, path: Path) -> None:
    """Rename the finished temporary file ``tmp`` onto ``path`` (atomic, replaces ``path``)."""
    try:
        os.replace(tmp, path)
    except OSError as exc:
        remove_quietly(tmp)
        raise UserError(f"cannot write {path}: {exc.strerror or exc}") from exc


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path in ``path``'s directory; rename it to ``path`` on success.

    If the body or the rename raises (a KeyboardInterrupt included), the temporary file is
    removed and ``path`` is left untouched (the exception propagates). Use it for writers
    that want a file name, e.g. ``with atomic_path(out / "map.pgm") as tmp: image.save(tmp)``.
    """
    path = Path(path)
    tmp = temp_path_for(path)
    try:
        yield tmp
        commit(tmp, path)  # inside: an interrupt during the rename leaves no temporary either
    except BaseException:
        remove_quietly(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (flushed and fsynced before the rename)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def atomic_write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (``\\n`` line endings, ``encoding``)."""
    atomic_write_bytes(path, text.encode(encoding))


def atomic_write_csv(path: Path, rows: list[dict], fields: list[str]) -> None:
    """``rows`` as CSV with header ``fields`` (missing keys empty, extra keys dropped),
    written atomically."""
    import csv
    import io

    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=fields)
    writer.writeheader()
    for r in rows:
        writer.writerow({k: r.get(k) for k in fields})
    atomic_write_text(path, buf.getvalue())
