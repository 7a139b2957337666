"""A sweep's output folder: its result store (``OUT/store``), the manifest of the last sweep
of each kind (``OUT/sweep-KIND.json``), and the stored runs a report is rebuilt from.

``slam-uav bench nav|slam`` run through :func:`run_stored_sweep`; ``slam-uav report DIR``
reads back with :func:`stored_runs`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from slam_uav.bench import files
from slam_uav.bench.spec import RunSpec
from slam_uav.bench.store import ResultStore
from slam_uav.bench.sweep import EXECUTORS, SweepReport, run_sweep
from slam_uav.errors import UserError


def check_executor(executor: str, address: str | None) -> None:
    """A known executor, and ``address`` only with Ray (checked before anything runs)."""
    if executor not in EXECUTORS:
        raise UserError(f"unknown executor '{executor}' (known: {', '.join(EXECUTORS)})")
    if address is not None and executor != "ray":
        raise UserError("--address is for --executor ray")


def run_stored_sweep(
    specs: Sequence[RunSpec],
    out: Path,
    jobs: int,
    executor: str,
    address: str | None,
    retry_failed: bool,
    on_done: Callable[[RunSpec, str], None] | None = None,
) -> tuple[SweepReport, list[dict[str, Any]]]:
    """Run ``specs`` through the store in ``out/store`` (``jobs`` <= 0: one per core) and
    write the sweep's manifest; what the sweep did, and the ok runs' results in spec order."""
    check_executor(executor, address)
    store = ResultStore(out / "store")
    n_jobs = jobs if jobs > 0 else (os.cpu_count() or 1)
    report = run_sweep(specs, store, n_jobs, executor, address, retry_failed, on_done)
    kind = specs[0].kind if specs else None
    files.write_manifest(out, kind, [r["key"] for r in report.records])
    return report, [r["result"] for r in report.records if r["status"] == "ok"]


@dataclass
class StoredRuns:
    """The finished runs of a folder's store, per kind, in report order."""

    by_kind: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    from_manifests: bool = False
    """Whether sweep manifests chose the runs (else: every stored run)."""
    corrupt: int = 0
    """Corrupt records ignored."""
    failed: int = 0
    """Records of failed runs (of the same sweeps) left out."""


def _manifest_keys(folder: Path) -> set[str] | None:
    """The keys the folder's sweep manifests name, or None when it has none."""
    manifests = sorted(folder.glob("sweep-*.json"))
    if not manifests:
        return None
    keep: set[str] = set()
    for path in manifests:
        try:
            keep.update(json.loads(path.read_text())["keys"])
        except (OSError, ValueError, KeyError, TypeError):
            raise UserError(f"{path} is not a readable sweep manifest") from None
    return keep


def _report_order(record: dict[str, Any]) -> tuple:
    spec = record["spec"]
    return (spec["world"], spec["algorithm"], spec["start"], spec["seed"])


def stored_runs(folder: Path) -> StoredRuns:
    """The ok runs of the last sweep of each kind in ``folder`` (every ok run when the folder
    has no manifest), without running anything."""
    store = ResultStore(folder / "store")
    if not store.records_dir.is_dir():
        raise UserError(f"{folder} holds no result store (expected {store.records_dir})")
    records = list(store.records())
    keep = _manifest_keys(folder)
    if keep is not None:  # the last sweep of each kind, not every record the folder ever held
        records = [r for r in records if r["key"] in keep]
    failed = sum(r["status"] != "ok" for r in records)
    records = [r for r in records if r["status"] == "ok"]
    stored = StoredRuns(from_manifests=keep is not None, corrupt=len(store.corrupt), failed=failed)
    for kind in sorted({r["spec"]["kind"] for r in records}):
        stored.by_kind[kind] = [
            r["result"] for r in sorted(records, key=_report_order) if r["spec"]["kind"] == kind
        ]
    return stored
