"""One airframe of the simulator with its sensors: what a vehicle senses on a physics step.

A :class:`VehicleRig` holds a :class:`~slam_uav.sim.quadrotor.Quadrotor`, its LIDAR, UWB tag,
sonar and IMU (each with its own random stream) and the scans it has taken but not yet
delivered. The :class:`~slam_uav.sim.simulator.Simulator` steps the physics once for every
rig and then asks each rig, in index order, for the sensor messages due on that step
(:meth:`VehicleRig.sense`); every rig's sensors fire on the same steps (one clock, one set of
rates). Rays are cast in the simulator's ray client with the rig's own mask, so they pass
through its airframe and hit its teammates'.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping

import numpy as np
import pybullet as p

from slam_uav.config import Config
from slam_uav.sim.collision_groups import sensor_ray_mask
from slam_uav.sim.imu import Imu
from slam_uav.sim.lidar import Lidar
from slam_uav.sim.quadrotor import Quadrotor, quat_to_matrix
from slam_uav.sim.ray_scene import AirframePose
from slam_uav.sim.ray_worker import RayWorker
from slam_uav.sim.sonar import Sonar
from slam_uav.sim.uwb import UwbRadio
from slam_uav.types import GroundTruth
from slam_uav.world.world_spec import WorldSpec

SENSORS = ("lidar", "uwb", "sonar", "imu")
"""The sensors of a rig, in the order their random streams are spawned."""


class VehicleRig:
    """An airframe and its sensors; ``rng`` gives the sensors their streams (``spawn(4)``)."""

    def __init__(
        self,
        quad: Quadrotor,
        ray_client: int,
        spec: WorldSpec,
        cfg: Config,
        rng: np.random.Generator,
    ) -> None:
        self.quad = quad
        self.index = quad.index
        self.ray_mask = sensor_ray_mask(quad.index)
        lidar_rng, uwb_rng, sonar_rng, imu_rng = rng.spawn(len(SENSORS))
        mask = self.ray_mask
        self.lidar = Lidar(ray_client, cfg.lidar, lidar_rng, ray_mask=mask)
        anchors = spec.anchors
        self.uwb = UwbRadio(
            ray_client,
            cfg.uwb,
            [a.id for a in anchors],
            np.array([a.position for a in anchors], dtype=float),
            uwb_rng,
            ray_mask=mask,
        )
        self.sonar = Sonar(ray_client, cfg.sonar, sonar_rng, ray_mask=mask)
        self.imu = Imu(cfg.imu, imu_rng, cfg.physics.gravity_mps2, cfg.physics.rate_hz)
        # scans taken, not yet delivered: (delivery step, time, origin, ranges or None)
        self.scans_in_flight: deque[tuple[int, float, np.ndarray, np.ndarray | None]] = deque()
        self._lidar_offset = quad.lidar_offset_m
        self._sonar_offset = quad.sonar_offset_m
        self._tag_offset = quad.uwb_tag_offset_m
        self.state = quad.read_state(0.0)
        self.rotation = quat_to_matrix(self.state.quaternion_xyzw)

    def read_state(self, t: float) -> GroundTruth:
        """The true state after a physics step (kept as :attr:`state`, :attr:`rotation`)."""
        self.state = self.quad.read_state(t)
        self.rotation = quat_to_matrix(self.state.quaternion_xyzw)
        return self.state

    def base_pose(self) -> AirframePose:
        """The base pose as pybullet holds it (for the ray scene's airframe copies)."""
        return self.state.position_m.tolist(), self.state.quaternion_xyzw.tolist()

    def sense(
        self,
        k: int,
        t: float,
        due: Mapping[str, bool],
        before: GroundTruth,
        dt: float,
        latency_steps: int,
        ray_worker: RayWorker | None,
        airframe_poses: Callable[[], list[AirframePose] | None],
    ) -> dict:
        """The sensor messages of physics step ``k`` (time ``t``, s) as StepOutput fields:
        ``scan``, ``uwb``, ``altitude``, ``imu``, ``lidar_origin_m``, ``uwb_tag_m``. ``before``
        is the state before the step (the IMU's acceleration), ``airframe_poses`` the
        vehicles' poses for a ray worker's scene (None: it has no airframes)."""
        state, rot = self.state, self.rotation
        pos = state.position_m
        out: dict = dict.fromkeys(("scan", "uwb", "altitude", "imu", "lidar_origin_m", "uwb_tag_m"))
        if due["imu"]:
            accel = (state.velocity_mps - before.velocity_mps) / dt
            out["imu"] = self.imu.sample(t, rot, accel, state.angular_velocity_rps)
        if due["sonar"]:
            out["altitude"] = self.sonar.measure(t, pos + rot @ self._sonar_offset, rot)
        if due["lidar"]:
            origin = pos + rot @ self._lidar_offset
            ranges = None
            if ray_worker is not None:
                ray_worker.request(origin, rot, self.ray_mask, airframe_poses())
            else:
                ranges = self.lidar.cast(origin, rot)
            self.scans_in_flight.append((k + latency_steps, t, origin, ranges))
        if self.scans_in_flight and self.scans_in_flight[0][0] == k:
            _, t_scan, out["lidar_origin_m"], ranges = self.scans_in_flight.popleft()
            if ranges is None:
                assert ray_worker is not None
                ranges = ray_worker.collect()
            out["scan"] = self.lidar.make_scan(t_scan, ranges)
        if due["uwb"]:
            out["uwb_tag_m"] = tag = pos + rot @ self._tag_offset
            out["uwb"] = self.uwb.measure(t, tag)
        return out

    def contacts(self, client: int, names: Callable[[int, int], str]) -> frozenset[str]:
        """Names (``names(body, link)``) of what the airframe touches after this step."""
        points = p.getContactPoints(bodyA=self.quad.body_id, physicsClientId=client)
        return frozenset(names(c[2], c[4]) for c in points)
