"""Sweeps through the result store, on a local process pool or a Ray cluster.

:func:`run_sweep` takes a list of :class:`~slam_uav.bench.spec.RunSpec`, finds the ones the
store already holds (finished, or failed unless ``retry_failed``), runs the rest on the chosen
executor and saves each record the moment its run returns, in the driver process: an
interrupted sweep (Ctrl-C, a killed worker, a lost node) keeps every run that finished, and
the same command resumes it. The executor only decides *where* a run executes; the run itself
is the same function on the same spec, so it gives the same numbers.

* ``local``: worker processes of this machine (spawned, not forked: pybullet and the estimator
  hold native state).
* ``ray``: Ray tasks (``pip install 'slam-uav[cluster]'``) on the cluster at ``address`` (the
  head's ``HOST:6379``, or ``auto``), or on a local Ray instance with ``jobs`` CPUs when no
  address is given. Every node needs this package installed.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from slam_uav.bench.runs import execute
from slam_uav.bench.spec import RunSpec
from slam_uav.bench.store import ResultStore, code_version, run_key
from slam_uav.errors import UserError

EXECUTORS = ("local", "ray")


def resolved_inputs(spec: RunSpec) -> tuple[dict[str, Any], dict[str, Any]]:
    """The fully resolved config and the world's content of ``spec`` (JSON-able dicts)."""
    from slam_uav.world.world_source import resolve_world

    cfg = spec.config()
    world = resolve_world(spec.world)
    return cfg.model_dump(mode="json"), world.model_dump(mode="json")


@dataclass
class SweepReport:
    """What a sweep did. ``records`` are in spec order, one per spec that has one."""

    records: list[dict[str, Any]] = field(default_factory=list)
    reused: int = 0
    ran: int = 0
    failed: int = 0
    skipped_failed: int = 0
    corrupt: int = 0
    lost: int = 0


def run_sweep(
    specs: Sequence[RunSpec],
    store: ResultStore,
    jobs: int,
    executor: str = "local",
    address: str | None = None,
    retry_failed: bool = False,
    on_done: Callable[[RunSpec, str], None] | None = None,
    fn: Callable[[RunSpec], dict[str, Any]] = execute,
) -> SweepReport:
    """Run what the store lacks; see the module docstring. ``on_done(spec, status)`` is called
    for every spec (``"stored"`` for reused ones)."""
    if executor not in EXECUTORS:
        raise UserError(f"unknown executor '{executor}' (known: {', '.join(EXECUTORS)})")
    code = code_version()
    keys = {spec: run_key(spec, *resolved_inputs(spec), code) for spec in specs}
    report = SweepReport()
    todo: list[RunSpec] = []
    for spec in specs:
        record = store.load(keys[spec])
        if record is None or (record["status"] == "failed" and retry_failed):
            todo.append(spec)
            continue
        if record["status"] == "failed":
            report.skipped_failed += 1
        else:
            report.reused += 1
        if on_done:
            on_done(spec, "stored")
    report.corrupt = len(store.corrupt)

    def finished(spec: RunSpec, result: dict[str, Any] | None, error: str | None) -> None:
        # the package sources decide; the commit's "+dirty" also flips on a README edit
        if result is not None and "code" in result and _same_code(result["code"], code) is False:
            result, error = None, f"the worker ran other code: {result['code']} (driver {code})"
        status = "ok" if error is None else "failed"
        store.save(keys[spec], spec, status, result, error)
        report.ran += 1
        report.failed += error is not None
        if on_done:
            on_done(spec, status)

    if todo:
        runner = _run_local if executor == "local" else _run_ray
        report.lost = runner(fn, todo, jobs, address, finished)
    for spec in specs:
        record = store.load(keys[spec])
        if record is not None:
            report.records.append(record)
    return report


def _error_text(exc: BaseException) -> str:
    return "".join(traceback.format_exception_only(type(exc), exc)).strip()


def _settle(spec: RunSpec, get: Callable[[], dict[str, Any]], finished) -> None:
    """Record what ``get()`` returns for ``spec``, or the error it raises (a run that raises is
    a failed run). A dead worker pool (``BrokenProcessPool``) is not the run's fault: it
    propagates to the caller, which decides."""
    from concurrent.futures.process import BrokenProcessPool

    try:
        result = get()
    except BrokenProcessPool:
        raise
    except Exception as exc:
        finished(spec, None, _error_text(exc))
    else:
        finished(spec, result, None)


def _run_local(fn, specs, jobs, address, finished) -> int:
    """Process pool (or this process for ``jobs <= 1``); returns how many runs lost their
    worker (each is retried alone once, then recorded failed)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    if address is not None:
        raise UserError("--address is for the ray executor")
    if jobs <= 1:
        for spec in specs:
            _settle(spec, lambda spec=spec: fn(spec), finished)
        return 0
    lost_specs: list[RunSpec] = []
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx)
    try:
        futures = {pool.submit(fn, spec): spec for spec in specs}
        for fut in as_completed(futures):
            try:
                _settle(futures[fut], fut.result, finished)
            except BrokenProcessPool:
                lost_specs.append(futures[fut])
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
    if lost_specs:  # a dead worker takes the pool's other runs with it: retry each alone
        for spec in lost_specs:
            solo = ProcessPoolExecutor(max_workers=1, mp_context=ctx)
            try:
                _settle(spec, solo.submit(fn, spec).result, finished)
            except BrokenProcessPool:
                finished(spec, None, "its worker process died, twice")
            finally:
                solo.shutdown(wait=False, cancel_futures=True)
    return len(lost_specs)


def _run_ray(fn, specs, jobs, address, finished) -> int:
    """Ray tasks, one CPU each (retried once if a worker or node dies, then recorded
    failed); returns how many runs were lost that way."""
    try:
        import ray
        from ray.exceptions import RayTaskError
    except ImportError:
        raise UserError("the ray executor needs Ray: pip install 'slam-uav[cluster]'") from None
    if not ray.is_initialized():
        if address is None:
            ray.init(num_cpus=max(jobs, 1), include_dashboard=False, log_to_driver=False)
        else:
            try:
                ray.init(address=address, log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise UserError(f"cannot reach the Ray cluster at {address}: {exc}") from None
    remote = ray.remote(num_cpus=1, max_retries=1)(fn)  # a dead worker or node: once more
    pending = {remote.remote(spec): spec for spec in specs}
    lost = 0
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        ref = ready[0]
        spec = pending.pop(ref)
        try:
            result = ray.get(ref)
        except RayTaskError as exc:  # the run itself raised
            finished(spec, None, _error_text(exc.cause if exc.cause is not None else exc))
        except ray.exceptions.RayError as exc:  # the worker or its node died, twice
            lost += 1
            finished(spec, None, f"its Ray worker died: {type(exc).__name__}")
        else:
            finished(spec, result, None)
    return lost


def _same_code(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Whether two :func:`~slam_uav.bench.store.code_version` records describe the same
    package sources (version and source hash; the git commit string is informational)."""
    return a.get("version") == b.get("version") and a.get("source_sha256") == b.get("source_sha256")
