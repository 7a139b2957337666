"""A resumable result store: one record per run, keyed by a hash of everything that decides it.

Layout: ``ROOT/records/KK/KEY.json`` (``KK`` the first two hex digits of ``KEY``). A record is

    {"key": KEY, "spec": {...}, "status": "ok" | "failed", "result": {...} | null,
     "error": str | null, "checksum": sha256 of the canonical JSON of the other fields}

and is written to a temporary name and renamed, so a record is either complete or absent. A
record whose checksum or key does not match (a truncated or edited file) is *corrupt*: it is
not trusted, it is counted, and its run is done again.

The key (:func:`run_key`) is the SHA-256 of the canonical JSON of the run's spec
(:meth:`RunSpec.as_dict <slam_uav.bench.spec.RunSpec.as_dict>`: kind, world, algorithm or
variant, start, seed, overrides), the fully resolved configuration (every default included,
so a changed default changes the key), the world's content and the code version (package
version and git commit). Running the same sweep twice finds every finished run; changing any of
these reruns exactly the runs it affects. The code version includes a hash of the package's
sources, so an uncommitted edit counts too; a worker reports its own code version with its
result and a record is refused (recorded failed) when it differs from the driver's.
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from slam_uav.bench.spec import RunSpec
from slam_uav.io.atomic import atomic_write_text


def canonical_json(value: Any) -> str:
    """Deterministic JSON (sorted keys, no spaces) for hashing."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True)


def sha256_hex(text: str) -> str:
    """SHA-256 of ``text`` (UTF-8) as 64 hex digits."""
    return hashlib.sha256(text.encode()).hexdigest()


@functools.cache
def source_sha256() -> str:
    """SHA-256 over the package's Python sources and world files (names and contents): what
    the git commit does not show for an uncommitted or non-git tree."""
    import slam_uav

    root = Path(slam_uav.__file__).parent
    files = sorted(p for p in root.rglob("*") if p.suffix in (".py", ".yaml", ".urdf"))
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def code_version() -> dict[str, Any]:
    """Package version, git commit and source hash of the code that runs."""
    from slam_uav import __version__
    from slam_uav.mission import git_commit

    return {"version": __version__, "commit": git_commit(), "source_sha256": source_sha256()}


def run_key(spec: RunSpec, config: dict[str, Any], world: dict[str, Any], code: dict) -> str:
    """The store key of ``spec`` with its resolved ``config`` and ``world`` (JSON dumps)."""
    return sha256_hex(
        canonical_json({"spec": spec.as_dict(), "config": config, "world": world, "code": code})
    )


def _checksum(record: dict[str, Any]) -> str:
    body = {k: v for k, v in record.items() if k != "checksum"}
    return sha256_hex(canonical_json(body))


class ResultStore:
    """Records under ``root``; see the module docstring."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.records_dir = self.root / "records"
        self.corrupt: list[Path] = []

    def path_of(self, key: str) -> Path:
        return self.records_dir / key[:2] / f"{key}.json"

    def load(self, key: str) -> dict[str, Any] | None:
        """The record of ``key``, or None when absent or corrupt (corrupt ones are noted)."""
        path = self.path_of(key)
        if not path.exists():
            return None
        record = self._read(path)
        if record is None or record.get("key") != key:
            self.corrupt.append(path)
            return None
        return record

    def save(
        self,
        key: str,
        spec: RunSpec,
        status: str,
        result: dict[str, Any] | None,
        error: str | None = None,
    ) -> dict[str, Any]:
        """Write one record atomically; returns it."""
        record = {
            "key": key,
            "spec": spec.as_dict(),
            "status": status,
            "result": result,
            "error": error,
        }
        record["checksum"] = _checksum(record)
        path = self.path_of(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps(record) + "\n")
        return record

    def records(self) -> Iterator[dict[str, Any]]:
        """Every valid record in the store (corrupt files are skipped and noted)."""
        if not self.records_dir.exists():
            return
        for sub in sorted(self.records_dir.iterdir()):
            if not sub.is_dir():
                continue
            for path in sorted(sub.glob("*.json")):
                record = self._read(path)
                if record is None or record.get("key") != path.stem:
                    self.corrupt.append(path)
                    continue
                yield record

    @staticmethod
    def _read(path: Path) -> dict[str, Any] | None:
        try:
            record = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            return None
        if not isinstance(record, dict) or record.get("checksum") != _checksum(record):
            return None
        return record
