"""elkai (LKH-3) vs OR-Tools routing on open asymmetric TSP instances like the tour's.

Random viewpoints in a 30 x 20 m box, cost = Euclidean distance x a random detour factor
(1.0-1.6, asymmetric) / 0.8 m/s, node 0 the vehicle. Run:
``python benchmarks/tsp_solvers.py`` (prints solve time, ms, and tour cost, s, per solver).
OR-Tools is not a dependency (``pip install ortools`` to compare; it pins protobuf < 7): the
rows are skipped without it.
"""

from __future__ import annotations

import importlib.util
import time

import numpy as np

from slam_uav.nav.atsp import open_cost_matrix, path_cost, solve_lkh, solve_ortools


def instance(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xy = rng.uniform((0, 0), (30, 20), size=(n, 2))
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    return d * rng.uniform(1.0, 1.6, size=(n, n)) / 0.8


def main() -> None:
    solvers = {
        "elkai (as used)": lambda c: solve_lkh(c),
        "elkai runs=4 x 1000": lambda c: solve_lkh(c, 4, 1000),
    }
    if importlib.util.find_spec("ortools") is not None:
        solvers["ortools first"] = lambda c: solve_ortools(c, 0.0)
        solvers["ortools gls 0.2s"] = lambda c: solve_ortools(c, 0.2)
    for n in (5, 15, 40):
        for name, solve in solvers.items():
            times, costs = [], []
            for seed in range(5):
                c = instance(n + 1, seed)
                t0 = time.perf_counter()
                order = solve(c)
                times.append((time.perf_counter() - t0) * 1e3)
                costs.append(path_cost(open_cost_matrix(c), order))
            print(
                f"{n:3d} clusters  {name:18s} {np.median(times):8.2f} ms"
                f"  cost {np.mean(costs):8.2f} s"
            )


if __name__ == "__main__":
    main()
