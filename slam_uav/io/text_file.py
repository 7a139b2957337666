"""Reading a user's text file with one clear error line for every way it can fail."""

from __future__ import annotations

import gzip
import zlib
from collections.abc import Iterator
from pathlib import Path

from slam_uav.errors import UserError
from slam_uav.limits import MAX_LOG_LINE_CHARS


def read_user_text(path: Path, what: str, fmt: str) -> str:
    """The text of ``path``; :class:`UserError` naming ``what`` (e.g. "map file") when it
    cannot be read or is not text (``fmt``, e.g. "YAML", says which text was expected)."""
    try:
        return Path(path).read_text()
    except OSError as exc:
        raise UserError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise UserError(f"{what} {path} is not a text {fmt} file") from None


GZIP_MAGIC = b"\x1f\x8b"


def log_lines(path: Path, what: str) -> Iterator[tuple[int, str]]:
    """``(line number, text)`` of a text log, plain or gzip (told by the gzip magic bytes, not
    the suffix), streamed: no line longer than :data:`~slam_uav.limits.MAX_LOG_LINE_CHARS`
    is read (nor the whole file at once). Bytes are read as Latin-1 (every byte is a
    character; a number is ASCII). :class:`UserError` naming ``what`` (e.g. "CARMEN log")
    for a file that cannot be opened or decompressed, or a line beyond the limit."""
    path = Path(path)
    try:
        with open(path, "rb") as raw:
            gz = raw.read(2) == GZIP_MAGIC
            raw.seek(0)
            stream = gzip.GzipFile(fileobj=raw) if gz else raw
            lineno = 0
            while line := stream.readline(MAX_LOG_LINE_CHARS + 1):
                lineno += 1
                if len(line) > MAX_LOG_LINE_CHARS:
                    raise UserError(
                        f"{what} {path}:{lineno}: the line is longer than "
                        f"{MAX_LOG_LINE_CHARS:,} characters (limit, see slam_uav/limits.py)"
                    )
                yield lineno, line.decode("latin-1")
    except (OSError, EOFError, zlib.error) as exc:
        text = " ".join(str(getattr(exc, "strerror", None) or exc).split()) or type(exc).__name__
        raise UserError(f"cannot read {what} {path}: {text[:200]}") from None
