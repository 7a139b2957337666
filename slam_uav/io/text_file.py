"""Reading a user's text file with one clear error line for every way it can fail."""

from __future__ import annotations

from pathlib import Path

from slam_uav.errors import UserError


def read_user_text(path: Path, what: str, fmt: str) -> str:
    """The text of ``path``; :class:`UserError` naming ``what`` (e.g. "map file") when it
    cannot be read or is not text (``fmt``, e.g. "YAML", says which text was expected)."""
    try:
        return Path(path).read_text()
    except OSError as exc:
        raise UserError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise UserError(f"{what} {path} is not a text {fmt} file") from None
