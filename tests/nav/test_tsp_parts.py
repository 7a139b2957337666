"""The tsp planner's parts: incremental clusters = from-scratch, gain = brute-force ray count,
the ATSP solver = brute-force optimum, Dijkstra path lengths = A*'s."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import ndimage

from slam_uav.nav.astar import astar, path_length_cells
from slam_uav.nav.atsp import (
    open_cost_matrix,
    path_cost,
    solve_brute_force,
    solve_lkh,
    solve_open_atsp,
    solve_open_atsp_first,
)
from slam_uav.nav.clusters import FrontierClusters, LatticeState, extract_clusters
from slam_uav.nav.cost_matrix import path_lengths
from slam_uav.nav.gain_cache import GainCache
from slam_uav.nav.info_gain import FOV_HALF_RAD, best_yaw_gain, gain_at, unknown_holes
from slam_uav.nav.planning_grid import PlanningGrid


class FakeLattice:
    """What the parts read of a PlanningGrid: masks, origin, resolution, cell helpers."""

    def __init__(self, state: np.ndarray, origin=(0.0, 0.0), res=0.1, clearance=0.0):
        self.occupied = state == 2
        self.free = state == 1
        self.unknown = state == 0
        self.flyable = self.free.copy()
        self.origin_xy_m = origin
        self.resolution_m = res
        self.required_clearance_m = clearance

    @property
    def shape(self):
        return self.occupied.shape

    def cell_of(self, xy):
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        cols = np.floor((xy[:, 0] - self.origin_xy_m[0]) / self.resolution_m).astype(np.int64)
        rows = np.floor((xy[:, 1] - self.origin_xy_m[1]) / self.resolution_m).astype(np.int64)
        return rows, cols

    def centre_of(self, rows, cols):
        res = self.resolution_m
        rows, cols = np.asarray(rows, float), np.asarray(cols, float)
        return np.column_stack(
            (self.origin_xy_m[0] + (cols + 0.5) * res, self.origin_xy_m[1] + (rows + 0.5) * res)
        )

    def inside(self, rows, cols):
        return (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])


def random_state(rng, shape) -> np.ndarray:
    """Blobs of free space with walls, in unknown surroundings."""
    noise = ndimage.gaussian_filter(rng.random(shape), 2.0)
    state = np.zeros(shape, dtype=np.int8)
    state[noise > np.quantile(noise, 0.35)] = 1
    state[(rng.random(shape) < 0.05) & (state == 1)] = 2
    return state


def as_sets(clusters):
    return sorted(tuple(map(tuple, c.tolist())) for c in clusters)


@pytest.mark.parametrize("seed", range(6))
def test_incremental_clusters_equal_from_scratch(seed):
    rng = np.random.default_rng(seed)
    fc = FrontierClusters(min_cells=4, max_extent_m=1.5)
    state = random_state(rng, (60, 70))
    offset = np.array([0, 0])
    for _ in range(8):
        # a change: a random rectangle re-drawn; sometimes the window grows / shifts
        r, c = rng.integers(0, 50, size=2)
        h, w = rng.integers(3, 15, size=2)
        state[r : r + h, c : c + w] = random_state(rng, state[r : r + h, c : c + w].shape)
        if rng.random() < 0.5:
            grow = rng.integers(0, 4, size=4)
            state = np.pad(state, ((grow[0], grow[1]), (grow[2], grow[3])))
            offset = offset - grow[[0, 2]]
        origin = (float(offset[1]) * 0.1, float(offset[0]) * 0.1)
        lat = FakeLattice(state, origin)
        got = fc.update(lat)
        want = extract_clusters(LatticeState.of(lat, fc.ref_xy), 4, 0.1, 1.5)
        assert as_sets(got) == as_sets(want)
    assert fc.full_updates == 1


def brute_gain(lat: FakeLattice, xy, yaw, n_rays, range_m) -> int:
    """Ray by ray, sample by sample (Python loops): samples every half cell from the centre of
    the viewpoint's cell, each in the cell it falls in (a sample on a cell edge, to rounding,
    counts for the cell beyond it), the ray stopped behind the first occupied cell."""
    seen = set()
    res = lat.resolution_m
    r0, c0 = (int(v[0]) for v in lat.cell_of(np.asarray(xy)[None, :]))
    for k in range(n_rays):
        b = k * (2.0 * math.pi / n_rays)
        d = (b - yaw + math.pi) % (2 * math.pi) - math.pi
        if abs(d) > FOV_HALF_RAD + 1e-9:
            continue
        for i in range(1, int(math.ceil(range_m / (0.5 * res))) + 1):
            s = i * (0.5 * res)
            c = c0 + math.floor(0.5 + np.cos(b) * s / res)
            r = r0 + math.floor(0.5 + np.sin(b) * s / res)
            inside = 0 <= r < lat.shape[0] and 0 <= c < lat.shape[1]
            if inside and lat.occupied[r, c]:
                break
            if not inside or lat.unknown[r, c]:
                seen.add((r, c))
    return len(seen)


def hand_made() -> FakeLattice:
    state = np.ones((40, 50), dtype=np.int8)
    state[:, 30:] = 0  # unknown to the east
    state[10:12, 5:25] = 2  # a wall
    state[25:35, 20] = 2
    state[18:22, 29:31] = 2  # a pillar at the frontier
    return FakeLattice(state, origin=(-1.0, 2.0))


@pytest.mark.parametrize("cell", [(20, 15), (5, 28), (30, 10)])
@pytest.mark.parametrize("yaw", [0.0, 1.3, -2.5])
def test_gain_equals_brute_force(cell, yaw):
    lat = hand_made()
    xy = lat.centre_of([cell[0]], [cell[1]])[0]
    assert gain_at(lat, xy, yaw, 72, 2.5) == brute_gain(lat, xy, yaw, 72, 2.5)


def test_best_yaw_points_the_blind_sector_away_from_the_unknown():
    lat = hand_made()
    xy = lat.centre_of([20, 5], [15, 28])
    yaws, gains = best_yaw_gain(lat, xy, 72, 2.5)
    for p, y, g in zip(xy, yaws, gains, strict=True):
        assert g == brute_gain(lat, p, y, 72, 2.5)
        assert g == max(brute_gain(lat, p, k * math.pi / 8, 72, 2.5) for k in range(16))
    assert abs(math.remainder(yaws[1], 2 * math.pi)) <= math.pi / 2  # facing east


@pytest.mark.parametrize("n", [3, 4, 6, 7])
@pytest.mark.parametrize("seed", range(4))
def test_atsp_solver_finds_the_brute_force_optimum(n, seed):
    rng = np.random.default_rng(seed)
    cost = rng.uniform(1.0, 20.0, size=(n, n))
    cost[rng.random((n, n)) < 0.1] = np.inf  # some unreachable pairs
    best = path_cost(open_cost_matrix(cost), solve_brute_force(open_cost_matrix(cost)))
    for order in (solve_lkh(cost), solve_open_atsp(cost)):
        assert order[0] == 0 and sorted(order) == list(range(n))
        assert path_cost(open_cost_matrix(cost), order) == pytest.approx(best, abs=2e-2)


def test_dijkstra_lengths_equal_astar():
    rng = np.random.default_rng(1)
    state = random_state(rng, (40, 40))
    lat = FakeLattice(state, res=0.1)
    rows, cols = np.nonzero(lat.flyable)
    pick = rng.choice(len(rows), size=6, replace=False)
    cells = list(zip(rows[pick].tolist(), cols[pick].tolist(), strict=True))
    lengths = path_lengths(lat, lat.centre_of(rows[pick], cols[pick]), cells[0])
    for i in range(6):
        for j in range(6):
            path = astar(lat.flyable, cells[i], cells[j])
            want = np.inf if path is None else path_length_cells(path) * 0.1
            assert lengths[i, j] == pytest.approx(want)


@pytest.mark.parametrize("seed", range(5))
def test_cached_gains_equal_fresh_ones_as_the_lattice_changes(seed):
    """The gain cache over a sequence of local changes, growths and shifts of the window
    gives exactly best_yaw_gain's answer, and reuses what lies away from the changes."""
    rng = np.random.default_rng(seed)
    cache = GainCache(n_rays=36, range_m=1.2)
    state = random_state(rng, (70, 80))
    offset = np.array([0, 0])
    for _ in range(8):
        r, c = rng.integers(0, 60, size=2)
        h, w = rng.integers(2, 8, size=2)
        state[r : r + h, c : c + w] = random_state(rng, state[r : r + h, c : c + w].shape)
        if rng.random() < 0.4:
            grow = rng.integers(0, 3, size=4)
            state = np.pad(state, ((grow[0], grow[1]), (grow[2], grow[3])))
            offset = offset - grow[[0, 2]]
        lat = FakeLattice(state, (float(offset[1]) * 0.1, float(offset[0]) * 0.1))
        holes = unknown_holes(lat, 6)
        rows, cols = np.nonzero(lat.free)
        pick = rng.choice(len(rows), size=min(60, len(rows)), replace=False)
        spots = lat.centre_of(rows[pick], cols[pick])
        got_yaw, got_gain = cache.gains(lat, spots, holes)
        want_yaw, want_gain = best_yaw_gain(lat, spots, 36, 1.2, holes)
        assert (got_gain == want_gain).all()
        assert np.allclose(got_yaw, want_yaw)
    assert cache.hits > 0 and cache.misses > 0


def test_sees_all_equals_sees_one_by_one():
    rng = np.random.default_rng(3)
    state = random_state(rng, (50, 50))
    lat = FakeLattice(state)
    lat.occupied = state == 2
    grid = PlanningGrid.__new__(PlanningGrid)  # the masks only: sees reads these
    grid.occupied, grid.origin_xy_m, grid.resolution_m = lat.occupied, (0.0, 0.0), 0.1
    pts = rng.uniform(-0.5, 5.5, size=(200, 2))
    target = np.array([2.45, 2.55])
    want = [grid.sees(p, target) for p in pts]
    assert grid.sees_all(pts, target).tolist() == want
    assert 0 < sum(want) < len(want)


@pytest.mark.parametrize("seed", range(4))
def test_tour_with_a_fixed_first_stop_is_the_best_such_tour(seed):
    rng = np.random.default_rng(seed)
    n = 7
    cost = rng.uniform(1.0, 30.0, size=(n, n))
    for first in range(1, n):
        got = solve_open_atsp_first(cost, first)
        assert got[:2] == [0, first] and sorted(got) == list(range(n))
        rest = [m for m in range(1, n) if m != first]
        best = min(path_cost(cost, [0, first, *p]) for p in itertools.permutations(rest))
        assert path_cost(cost, got) == pytest.approx(best, abs=0.02)


@pytest.mark.parametrize("seed", range(4))
def test_coarse_cost_graph_connects_what_the_lattice_connects(seed):
    """Pooled by 2 or 3, the cost graph keeps every connection of the fine lattice (narrow
    passages included) and, with the clearance flyable cells keep, no other; its lengths
    stay within a coarse cell per end of the fine ones."""
    rng = np.random.default_rng(seed)
    state = np.ones((60, 64), dtype=np.int8)
    for _ in range(6):  # boxes and unknown patches
        r, c = rng.integers(0, 50, size=2)
        state[r : r + rng.integers(2, 9), c : c + rng.integers(2, 9)] = rng.choice([0, 2])
    state[:, 30] = 2  # a wall with a door: pooling by "all cells" cuts a narrow passage
    state[26:35, 25:36] = 1
    state[:26, 30] = state[35:, 30] = 2
    lat = FakeLattice(state, res=0.1)
    # flyable keeps 0.4 m from anything not free, so the door's passage is one cell wide
    lat.flyable = ndimage.distance_transform_edt(state == 1) >= 4.5
    assert lat.flyable[30, 30] and not lat.flyable[29, 30] and not lat.flyable[31, 30]
    rows, cols = np.nonzero(lat.flyable)
    pick = rng.choice(len(rows), size=8, replace=False)
    nodes = lat.centre_of(rows[pick], cols[pick])
    start = (int(rows[pick[0]]), int(cols[pick[0]]))
    fine = path_lengths(lat, nodes, start, factor=1)
    for factor in (2, 3):
        coarse = path_lengths(lat, nodes, start, factor=factor)
        assert (np.isfinite(coarse) == np.isfinite(fine)).all()
        ok = np.isfinite(fine)
        slack = 2 * 2 * factor * 0.1  # a coarse cell's diagonal at each end, generously
        assert (np.abs(coarse[ok] - fine[ok]) <= slack + 0.1 * fine[ok]).all()


def test_the_team_tour_gives_each_vehicle_the_clusters_it_serves_best():
    from slam_uav.nav.atsp import team_route

    # me at x = 0, a teammate at x = 10, clusters at x = 1, 2 (mine) and 9, 11 (its)
    xs = np.array([0.0, 10.0, 1.0, 2.0, 9.0, 11.0])
    cost = np.abs(xs[:, None] - xs[None, :])
    assert team_route(cost, 1) == [2, 3]
    # with the teammate far away, every cluster is mine, in tour order
    xs_far = np.array([0.0, 100.0, 1.0, 2.0, 9.0, 11.0])
    assert team_route(np.abs(xs_far[:, None] - xs_far[None, :]), 1) == [2, 3, 4, 5]
    # a teammate on top of every cluster leaves me none
    xs_near = np.array([-50.0, 5.0, 4.0, 5.0, 6.0])
    assert team_route(np.abs(xs_near[:, None] - xs_near[None, :]), 1) == []
    # LKH on a larger instance splits the same way (two teammates, nine clusters)
    rng = np.random.default_rng(0)
    starts = np.array([[0.0, 0.0], [30.0, 0.0], [0.0, 30.0]])
    clusters = np.vstack([s + rng.uniform(-3, 3, (3, 2)) for s in starts])
    pts = np.vstack([starts, clusters])
    cost = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    assert sorted(team_route(cost, 2)) == [3, 4, 5]
