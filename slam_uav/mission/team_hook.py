"""Where a team vehicle's planner meets its teammates: the shared map and the team view.

Before its estimator is aligned with the anchors a vehicle's map frame is its odometry frame,
whose origin is where it was launched. Teams are launched from known points (the world's
start poses, set out by the operator, as the paper's start positions are), so until the
alignment a vehicle reports its position as the launch pose composed with its odometry (dead
reckoning, a few centimetres over the metres flown before the alignment) and places its
teammates' reports in its own odometry frame the same way; that is all the teammates are used
for then (the safety layer's discs and the claims). Once aligned, everything is in the shared
world frame: reports carry the estimate, the keyframe scans are shared, and the planner plans
on the shared map (:class:`~slam_uav.team.map_sharing.SharedMap`) instead of its estimator's
own grid. The launch pose is never used for the map or the estimate.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from slam_uav.mission.vehicle import Vehicle
from slam_uav.nav.base import NavInput, TeamView, transform_xy
from slam_uav.slam import se2
from slam_uav.team.link import Outgoing, OwnKeyframes, TeamLink


class TeamHook:
    """Vehicle ``me``'s planner input in a team and what it tells the team.

    ``launch_pose``: (x, y, yaw) world frame, where the vehicle was set down."""

    def __init__(self, me: int, vehicle: Vehicle, link: TeamLink, launch_pose: np.ndarray) -> None:
        self.me, self.vehicle, self.link = me, vehicle, link
        self.launch_pose = np.asarray(launch_pose, dtype=float)
        self.joined_t: float | None = None  # when its planner first had the shared map, sim s

    @property
    def aligned(self) -> bool:
        est = self.vehicle.estimator
        return est is not None and est.initialised

    def _world_from_map(self) -> np.ndarray:
        """The map frame's pose in the world: the launch pose before the alignment."""
        return np.zeros(3) if self.aligned else self.launch_pose

    def __call__(self, inp: NavInput) -> NavInput:
        map_from_world = se2.inverse(self._world_from_map())
        view = self._view(inp.t, map_from_world)
        grid = inp.grid
        if self.aligned and len(self.link.shared):
            grid = self.link.shared.grid
            if self.joined_t is None:
                self.joined_t = inp.t
        return replace(inp, grid=grid, team=view)

    def _view(self, t: float, map_from_world: np.ndarray) -> TeamView:
        mates = self.link.fresh_teammates(t)
        if not mates:
            return TeamView.empty(self.me)
        ids = np.array([j for j, _ in mates], dtype=int)
        pos = np.array([m.pose_xyyaw[:2] for _, m in mates], dtype=float)
        goals = np.array(
            [m.goal_xy if m.goal_xy is not None else (np.nan, np.nan) for _, m in mates],
            dtype=float,
        )
        ages = np.array([t - m.t for _, m in mates], dtype=float)
        return TeamView(
            self.me,
            ids,
            transform_xy(map_from_world, pos),
            ages,
            transform_xy(map_from_world, goals),
        )

    def publish(self, t: float) -> list[Outgoing]:
        """The messages due now: reports from take-off on, scans once aligned."""
        est = self.vehicle.estimator
        if est is None or not est.has_odometry:
            return []
        world_from_map = self._world_from_map()
        pose = se2.compose(world_from_map, est.current_pose())
        goal = self.vehicle.planner.visuals().goal_xy
        if goal is not None:
            goal = transform_xy(world_from_map, np.asarray(goal, dtype=float))[0]

        def own() -> OwnKeyframes:
            traj = est.trajectory()
            return OwnKeyframes(traj.indices, traj.times_s, traj.poses, est.keyframe_points)

        return self.link.publish(t, pose, goal, own, share_scans=self.aligned)
