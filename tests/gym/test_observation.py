"""The observation's map crop: heading-aligned, centred, thin walls kept (synthetic grids)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.grid import OccupancyGrid
from slam_uav.gym.config import env_config
from slam_uav.gym.observation import FREE, OCCUPIED, UNKNOWN, ObservationBuilder
from slam_uav.nav.base import NavInput
from slam_uav.types import Pose2


def _grid_with_wall_point(here: np.ndarray, point: np.ndarray, repeats: int = 6):
    grid = OccupancyGrid(center_xy_m=tuple(here))
    for _ in range(repeats):  # enough hits to pass the occupied threshold
        grid.update_scan(here, point[None, :], np.array([True]))
    return grid


def _input(grid: OccupancyGrid, x: float, y: float, yaw: float) -> NavInput:
    return NavInput(
        t=0.0, pose=Pose2(x, y, yaw), covariance=np.eye(3), altitude_m=1.0, scan=None, grid=grid
    )


@pytest.mark.parametrize("yaw_deg", [0.0, 37.0, 90.0, 180.0, -120.0])
@pytest.mark.parametrize("body", [(2.0, 0.0), (0.0, 2.0), (-1.6, -1.2), (1.0, -2.4)])
def test_a_return_lands_where_the_body_frame_puts_it(yaw_deg: float, body) -> None:
    """A wall point at body (bx, by) appears bx / res rows above and by / res columns left
    of the centre, whatever the heading; the beam's path to it reads free."""
    cfg = env_config(crop_cells=64, crop_resolution_m=0.2)
    here = np.array([3.3, -1.7])
    yaw = math.radians(yaw_deg)
    c, s = math.cos(yaw), math.sin(yaw)
    bx, by = body
    point = here + np.array([c * bx - s * by, s * bx + c * by])
    grid = _grid_with_wall_point(here, point)
    obs = ObservationBuilder(cfg, grid.resolution_m, 1081, 30.0).build(
        _input(grid, *here, yaw), np.zeros(2), 0.0
    )
    crop = obs["map"]
    centre = (64 - 1) / 2.0
    rows, cols = np.nonzero(crop == OCCUPIED)
    assert len(rows) >= 1
    assert np.allclose(rows.mean(), centre - bx / 0.2, atol=1.0)
    assert np.allclose(cols.mean(), centre - by / 0.2, atol=1.0)
    mid_r = int(round(centre - 0.5 * bx / 0.2))
    mid_c = int(round(centre - 0.5 * by / 0.2))
    assert (crop[mid_r - 1 : mid_r + 2, mid_c - 1 : mid_c + 2] == FREE).any()  # half way
    assert crop[0, 0] == UNKNOWN


def test_pose_and_velocity_are_the_inputs_in_the_body_frame() -> None:
    cfg = env_config()
    grid = OccupancyGrid()
    obs = ObservationBuilder(cfg, grid.resolution_m, 1081, 30.0).build(
        _input(grid, 1.0, 2.0, math.pi / 2), np.array([0.0, 0.5]), 0.25
    )
    assert np.allclose(obs["pose"], [1.0, 2.0, 0.0, 1.0], atol=1e-6)
    assert np.allclose(obs["velocity"], [0.5, 0.0, 0.25], atol=1e-6)  # moving forward


def test_goals_are_body_frame_rows_padded_with_zeros() -> None:
    cfg = env_config(action_type="goal", num_goals=4)
    grid = OccupancyGrid()
    builder = ObservationBuilder(cfg, grid.resolution_m, 1081, 30.0)
    obs = builder.build(_input(grid, 0.0, 0.0, math.pi), np.zeros(2), 0.0, np.array([[-2.0, 0.0]]))
    assert np.allclose(obs["goals"], [[2.0, 0.0, 1.0], [0, 0, 0], [0, 0, 0], [0, 0, 0]], atol=1e-6)
    assert builder.space().contains(obs)


def test_the_observation_and_the_policy_planners_cannot_reach_the_truth():
    """What builds the observation and flies the actions imports nothing that holds the
    truth (the simulator, the world, the evaluation)."""
    import ast
    from pathlib import Path

    import slam_uav.gym as pkg

    root = Path(pkg.__file__).parent
    for name in ("observation.py", "policy_planner.py"):
        tree = ast.parse((root / name).read_text())
        imported = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
        imported += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        for module in imported:
            assert not module.startswith(
                ("slam_uav.sim", "slam_uav.world", "slam_uav.eval", "slam_uav.mission", "pybullet")
            ), f"{name} imports {module}"


def test_the_tour_policy_takes_the_first_stop_of_the_shortest_open_tour():
    """Against enumeration of every order, over random candidate sets (5 candidates, some
    rows padding); the nearest candidate is not always the tour's first."""
    import itertools

    from slam_uav.gym.baselines import NearestGoalPolicy, TourGoalPolicy

    rng = np.random.default_rng(0)
    differs = 0
    for _ in range(40):
        goals = np.zeros((8, 3), dtype=np.float32)
        pts = rng.uniform(-5, 5, (5, 2))
        pts = pts[np.argsort(np.hypot(*pts.T))]  # the observation lists the nearest first
        goals[:5, :2], goals[:5, 2] = pts, 1.0
        pts = goals[:5, :2].astype(float)

        def length(order, pts=pts):
            route = np.vstack([np.zeros(2), pts[list(order)]])
            return float(np.hypot(*np.diff(route, axis=0).T).sum())

        best = min(itertools.permutations(range(5)), key=length)
        pick = TourGoalPolicy()({"goals": goals})
        rest = [i for i in range(5) if i != pick]
        assert min(length((pick, *o)) for o in itertools.permutations(rest)) == pytest.approx(
            length(best), rel=1e-6
        )
        differs += pick != NearestGoalPolicy()({"goals": goals})
    assert differs > 0
