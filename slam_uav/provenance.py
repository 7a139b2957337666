"""Which code is running: the package's version and the git commit of its source tree.

Light on purpose (no numpy, no physics): ``slam-uav --version`` reads it, and so does every
``results.json`` (through :mod:`slam_uav.mission.results`).
"""

from __future__ import annotations

import functools
import subprocess
from importlib import metadata
from pathlib import Path

DISTRIBUTION = "slam_uav"


def package_version() -> str:
    """The installed distribution's version, else the source tree's ``slam_uav.__version__``."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        from slam_uav import __version__

        return __version__


@functools.cache
def git_commit() -> str | None:
    """Commit of the source tree this code runs from, if it is a git checkout, with
    ``+dirty`` when tracked files differ from it. Cached: the first call of a process fixes it
    (call it before long work so that later commits do not relabel what ran)."""

    def git(*args: str) -> str:
        out = subprocess.run(
            ["git", *args],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
        return out.stdout.strip()

    try:
        commit = git("rev-parse", "--short", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return None
    if not commit:
        return None
    return commit + ("+dirty" if dirty else "")
