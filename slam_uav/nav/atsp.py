"""The open asymmetric TSP of the frontier tour: from the vehicle (node 0) through every node.

An open path is a closed ATSP tour whose return legs cost nothing: ``cost[i, 0] = 0`` for
every ``i``. Unreachable pairs (``inf``) get a large finite cost (``UNREACHABLE_S``).

Solver: LKH-3 through ``elkai`` (its ATSP problem type; LKH's default seed, so the same
matrix gives the same tour), chosen over OR-Tools routing (``ortools`` 9.15) on random
asymmetric instances like the tour's (``benchmarks/tsp_solvers.py``, 5 instances each, median
solve time / mean open-tour cost, on a loaded 2-core machine):

============  =====================  =====================  ======================
clusters      elkai (as used here)   OR-Tools first sol.    OR-Tools GLS, 0.2 s
============  =====================  =====================  ======================
5             3 ms / 70.99 s         13 ms / 70.99 s        202 ms / 70.99 s
15            10 ms / 123.34 s       39 ms / 125.85 s       206 ms / 124.53 s
40            68 ms / 188.24 s       314 ms / 197.19 s      205 ms / 197.94 s
============  =====================  =====================  ======================

elkai is faster and its tours shorter (4-5 % at 40 clusters; LKH's full default effort,
``runs=4, trials=1000``, finds 188.21 s in 4.4 s: the shortened search loses nothing that
matters); OR-Tools' Python arc callback dominates its time, and its guided local search needs
its whole time limit without catching up. elkai is also one small wheel (OR-Tools pulls in
protobuf and pandas). Neither takes an initial tour through these bindings, so the warm start
is the planner's: it keeps its current goal first unless the new tour is cheaper by a margin.
Instances of 1-2 nodes are solved directly; up to ``BRUTE_FORCE_MAX`` nodes exactly
(permutations), where LKH's answer is also optimal in practice and the tests compare both.
"""

from __future__ import annotations

import itertools

import numpy as np

UNREACHABLE_S = 1.0e4
"""Cost (s) of an unreachable pair: far above any real travel time."""
SCALE = 100.0
"""LKH works on integers: costs are rounded to this many units per second (10 ms). LKH
multiplies them by its PRECISION (100) in 32-bit ints: ``UNREACHABLE_S * SCALE * 100`` must
stay below 2**31 (larger values trip its assertion ``Gain % Precision == 0``)."""
BRUTE_FORCE_MAX = 7


def open_cost_matrix(cost: np.ndarray) -> np.ndarray:
    """The closed-tour matrix of the open path problem: finite, return legs free."""
    c = np.where(np.isfinite(cost), cost, UNREACHABLE_S).astype(float)
    c[:, 0] = 0.0
    np.fill_diagonal(c, 0.0)
    return c


def path_cost(cost: np.ndarray, order: list[int]) -> float:
    """Cost of the open path ``order`` (starting at node 0)."""
    return float(sum(cost[a, b] for a, b in zip(order[:-1], order[1:], strict=True)))


def solve_brute_force(cost: np.ndarray) -> list[int]:
    """The optimal open path from node 0 by enumeration (small instances only)."""
    n = len(cost)
    best, best_order = np.inf, list(range(n))
    for perm in itertools.permutations(range(1, n)):
        order = [0, *perm]
        c = path_cost(cost, order)
        if c < best - 1e-12:
            best, best_order = c, order
    return best_order


LKH_PARAMS = "RUNS = {runs}\nPROBLEM_FILE = :stdin:\nINITIAL_PERIOD = 20\nMAX_TRIALS = {trials}\n"
"""LKH's parameters: the subgradient ascent (its candidate sets) shortened to 20 periods and
at most 30 trials per run; on the benchmark instances (5 / 15 / 40 clusters) the tours are
the same as LKH's defaults' to 0.1 %, in about half the time."""


def solve_lkh(cost: np.ndarray, runs: int = 1, trials: int = 30) -> list[int]:
    """Open path from node 0 through all nodes, by LKH-3 (elkai) on the ATSP matrix."""
    from elkai import _elkai  # elkai's own entry point: DistanceMatrix cannot pass parameters

    n = len(cost)
    c = open_cost_matrix(cost)
    if n <= 3:
        return solve_brute_force(c)
    ints = np.rint(c * SCALE).astype(np.int64).tolist()
    problem = (
        f"TYPE : ATSP\nDIMENSION : {n}\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
        "EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n"
        + "\n".join(" ".join(map(str, row)) for row in ints)
        + "\n"
    )
    tour = [
        i - 1 for i in _elkai.solve_problem(LKH_PARAMS.format(runs=runs, trials=trials), problem)
    ]
    k = tour.index(0)
    return tour[k:] + tour[:k]


def solve_open_atsp(cost: np.ndarray, runs: int = 1) -> list[int]:
    """The tour order (node 0 first) for ``cost`` (N, N), s; see the module docstring."""
    c = open_cost_matrix(cost)
    if len(c) <= 2:
        return list(range(len(c)))
    if len(c) <= 5:
        return solve_brute_force(c)  # 24 permutations at most: exact and faster than LKH
    return solve_lkh(cost, runs)


def solve_open_atsp_first(cost: np.ndarray, first: int, runs: int = 1) -> list[int]:
    """The best open path from node 0 whose first stop is node ``first``: the open ATSP from
    ``first`` through the other nodes (the tour that keeps the current goal, judged fairly
    against the free tour)."""
    nodes = [first, *[n for n in range(1, len(cost)) if n != first]]
    sub_order = solve_open_atsp(cost[np.ix_(nodes, nodes)], runs)
    return [0, *[nodes[m] for m in sub_order]]


def team_route(cost: np.ndarray, mates: int, runs: int = 1) -> list[int]:
    """This vehicle's share of the team's frontier tour: the min-sum open multiple TSP with one
    route from each vehicle's node, as one open ATSP (the standard transformation). Nodes: 0
    this vehicle, ``1 .. mates`` its teammates, the rest the clusters; ``cost`` (N, N) s with
    the teammates' rows their travel times. Entering a teammate's node costs nothing (the
    route before it ends there, the teammate's starts), so the tour from node 0 visits first
    the clusters this vehicle serves best: they are returned (node indices, in order); empty
    when the teammates serve every cluster more cheaply."""
    c = np.where(np.isfinite(cost), cost, UNREACHABLE_S).astype(float)
    c[:, 1 : mates + 1] = 0.0
    mine: list[int] = []
    for n in solve_open_atsp(c, runs)[1:]:
        if n <= mates:
            break
        mine.append(n)
    return mine


def solve_ortools(cost: np.ndarray, time_limit_s: float = 0.0) -> list[int]:
    """The same open path by OR-Tools routing (for the solver comparison only): cheapest-arc
    first solution, improved by guided local search when ``time_limit_s`` > 0."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    c = np.rint(open_cost_matrix(cost) * SCALE).astype(np.int64)
    n = len(c)
    manager = pywrapcp.RoutingIndexManager(n, 1, 0)
    routing = pywrapcp.RoutingModel(manager)

    def arc(i: int, j: int) -> int:
        return int(c[manager.IndexToNode(i), manager.IndexToNode(j)])

    routing.SetArcCostEvaluatorOfAllVehicles(routing.RegisterTransitCallback(arc))
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    if time_limit_s > 0:
        params.local_search_metaheuristic = (
            routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
        )
        params.time_limit.FromMilliseconds(int(time_limit_s * 1000))
    sol = routing.SolveWithParameters(params)
    order, i = [], routing.Start(0)
    while not routing.IsEnd(i):
        order.append(manager.IndexToNode(i))
        i = sol.Value(routing.NextVar(i))
    return order
