"""Run independent cases in worker processes (spawned, never forked: pybullet and the
estimator hold native state) and hand back their results in case order."""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

C = TypeVar("C")


def run_cases(
    fn: Callable[[C], dict[str, Any]],
    cases: Sequence[C],
    jobs: int,
    on_done: Callable[[C], None] | None = None,
) -> list[dict[str, Any]]:
    """``[fn(case) for case in cases]`` on ``jobs`` processes (in-process when ``jobs <= 1``).

    ``fn`` must be a module-level function (it is pickled to the workers).
    """
    results: list[dict[str, Any] | None] = [None] * len(cases)
    if jobs <= 1:
        for i, case in enumerate(cases):
            results[i] = fn(case)
            if on_done:
                on_done(case)
    else:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            futures = {pool.submit(fn, c): i for i, c in enumerate(cases)}
            for fut in as_completed(futures):
                i = futures[fut]
                results[i] = fut.result()
                if on_done:
                    on_done(cases[i])
    return [r for r in results if r is not None]
