"""The stepping loop: one pybullet client with a world, the quadrotor and its sensors.

The ray-cast sensors (LIDAR, UWB line of sight, sonar) test their rays in a
:class:`~slam_uav.sim.ray_scene.RayScene` (the static world copied into one triangle mesh in
a second client, ``physics.sensor_rays = "mesh"``, the default) or in the physics client
itself (``"physics"``); both hold the same geometry, the mesh casts ~2.5x faster. A scan is
delivered ``lidar.latency_s`` after it was taken (stamped with the time it was taken); in
between, its rays are cast in a :class:`~slam_uav.sim.ray_worker.RayWorker` process
(``lidar.ray_worker``) while the mission goes on.

:meth:`Simulator.step` applies the rotor forces, advances physics by one step and returns the
sensor messages that fell due on that step (each sensor at its own rate on the one physics
clock) together with the true state, which the mission hands only to evaluation and the
recording. All randomness comes from one generator seeded by the run's seed: each sensor gets
its own child stream (``Generator.spawn``), so adding a sensor does not reshuffle the others.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import pybullet as p

from slam_uav.config import Config
from slam_uav.sim.imu import Imu
from slam_uav.sim.lidar import Lidar
from slam_uav.sim.quadrotor import Quadrotor, quat_to_matrix
from slam_uav.sim.rate import RateTimer
from slam_uav.sim.ray_scene import RayScene
from slam_uav.sim.ray_worker import RayWorker
from slam_uav.sim.sonar import Sonar
from slam_uav.sim.uwb import UwbRadio
from slam_uav.sim.world import load_world
from slam_uav.types import Altitude, GroundTruth, ImuSample, LidarScan, UwbEpoch
from slam_uav.world.world_spec import WorldSpec, worlds_dir


@dataclass(frozen=True, slots=True)
class StepOutput:
    """What one physics step produced. ``truth`` and ``contacts`` are for evaluation only."""

    step: int
    t: float
    truth: GroundTruth
    rotation: np.ndarray  # world from body, from the true attitude
    scan: LidarScan | None  # delivered on this step; taken at scan.t (lidar.latency_s earlier)
    uwb: UwbEpoch | None
    altitude: Altitude | None
    imu: ImuSample | None
    contacts: frozenset[str]  # names of the world links touched at the end of this step
    lidar_origin_m: np.ndarray | None = None  # the sensor's position when ``scan`` was taken
    uwb_tag_m: np.ndarray | None = None


class Simulator:
    """Owns the pybullet client; use as a context manager or call :meth:`close`."""

    def __init__(self, spec: WorldSpec, cfg: Config, start_index: int, seed: int) -> None:
        spec.check_start(start_index)
        self.spec = spec
        self.cfg = cfg
        self.dt = 1.0 / cfg.physics.rate_hz
        self.client = p.connect(p.DIRECT)
        self.ray_scene: RayScene | None = None
        self.ray_worker: RayWorker | None = None
        #: physics steps from taking a scan to delivering it
        self.lidar_latency_steps = int(round(cfg.lidar.latency_s * cfg.physics.rate_hz))
        try:
            if cfg.lidar.ray_worker and self.lidar_latency_steps > 0:
                self.ray_worker = RayWorker(spec, cfg.lidar)  # starts up beside our set-up
            self._setup(start_index, seed)
        except BaseException:
            self.close()
            raise

    def _setup(self, start_index: int, seed: int) -> None:
        cfg, cid = self.cfg, self.client
        p.setGravity(0.0, 0.0, -cfg.physics.gravity_mps2, physicsClientId=cid)
        p.setTimeStep(self.dt, physicsClientId=cid)
        p.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=cid)
        self.world = load_world(cid, self.spec)
        self._place_vehicle(start_index)
        if cfg.physics.sensor_rays == "mesh":
            self.ray_scene = RayScene(cid, [self.world.body_id])
        self._make_sensors(cid if self.ray_scene is None else self.ray_scene.client, seed)
        self._link_names = {v: k for k, v in self.world.link_index_by_name.items()}
        self.step_index = 0
        self.t = 0.0
        self._state = self.quad.read_state(0.0)
        self._rotation = quat_to_matrix(self._state.quaternion_xyzw)

    def _place_vehicle(self, start_index: int) -> None:
        """Load the quadrotor at the start pose, resting on its legs."""
        cfg, cid = self.cfg, self.client
        start = self.spec.starts[start_index]
        yaw = math.radians(start.yaw_deg)
        self.quad = Quadrotor(
            cid,
            worlds_dir() / cfg.quadrotor.urdf,
            cfg.quadrotor,
            cfg.physics.rate_hz,
            (start.x, start.y, 1.0),
            yaw,
        )
        # rest on the legs: lower the body until its lowest collision point touches the floor
        # (before the first step; after it the vehicle only moves by forces)
        lowest = p.getAABB(self.quad.body_id, -1, physicsClientId=cid)[0][2]
        for link in self.quad.link_index.values():
            lowest = min(lowest, p.getAABB(self.quad.body_id, link, physicsClientId=cid)[0][2])
        z0 = 1.0 - lowest + 1e-3
        p.resetBasePositionAndOrientation(
            self.quad.body_id,
            (start.x, start.y, z0),
            p.getQuaternionFromEuler((0, 0, yaw)),
            physicsClientId=cid,
        )

    def _make_sensors(self, ray_cid: int, seed: int) -> None:
        """The sensors (each with its own random stream from ``seed``) and their timers;
        ``ray_cid`` is the pybullet client their rays are cast in."""
        cfg = self.cfg
        rng = np.random.default_rng(seed)
        lidar_rng, uwb_rng, sonar_rng, imu_rng = rng.spawn(4)
        hz = cfg.physics.rate_hz
        self.lidar = Lidar(ray_cid, cfg.lidar, lidar_rng)
        anchors = self.spec.anchors
        self.uwb = UwbRadio(
            ray_cid,
            cfg.uwb,
            [a.id for a in anchors],
            np.array([a.position for a in anchors], dtype=float),
            uwb_rng,
        )
        self.sonar = Sonar(ray_cid, cfg.sonar, sonar_rng)
        self.imu = Imu(cfg.imu, imu_rng, cfg.physics.gravity_mps2, hz)
        self.timers = {
            "lidar": RateTimer(cfg.lidar.rate_hz, hz),
            "uwb": RateTimer(cfg.uwb.rate_hz, hz),
            "sonar": RateTimer(cfg.sonar.rate_hz, hz),
            "imu": RateTimer(cfg.imu.rate_hz, hz),
        }
        # scans taken, not yet delivered: (delivery step, time, origin, ranges or None)
        self._scans_in_flight: deque[tuple[int, float, np.ndarray, np.ndarray | None]] = deque()
        self._lidar_offset = self.quad.lidar_offset_m
        self._sonar_offset = self.quad.sonar_offset_m
        self._tag_offset = self.quad.uwb_tag_offset_m

    @property
    def state(self) -> GroundTruth:
        return self._state

    @property
    def rotation(self) -> np.ndarray:
        return self._rotation

    def command_rotor_speeds(self, omega_rads: np.ndarray) -> None:
        self.quad.command_rotor_speeds(omega_rads)

    def step(self) -> StepOutput:
        """Advance one physics step and sample every sensor that is due."""
        cid = self.client
        before = self._state
        self.quad.apply_forces(before, self._rotation)
        p.stepSimulation(physicsClientId=cid)
        self.step_index += 1
        k = self.step_index
        self.t = t = k * self.dt
        state = self._state = self.quad.read_state(t)
        rot = self._rotation = quat_to_matrix(state.quaternion_xyzw)
        pos = state.position_m

        scan = uwb = altitude = imu = None
        lidar_origin = tag = None
        timers = self.timers
        if timers["imu"].due(k):
            accel = (state.velocity_mps - before.velocity_mps) / self.dt
            imu = self.imu.sample(t, rot, accel, state.angular_velocity_rps)
        if timers["sonar"].due(k):
            altitude = self.sonar.measure(t, pos + rot @ self._sonar_offset, rot)
        if timers["lidar"].due(k):
            origin = pos + rot @ self._lidar_offset
            ranges = None
            if self.ray_worker is not None:
                self.ray_worker.request(origin, rot)
            else:
                ranges = self.lidar.cast(origin, rot)
            self._scans_in_flight.append((k + self.lidar_latency_steps, t, origin, ranges))
        if self._scans_in_flight and self._scans_in_flight[0][0] == k:
            _, t_scan, lidar_origin, ranges = self._scans_in_flight.popleft()
            if ranges is None:
                ranges = self.ray_worker.collect()
            scan = self.lidar.make_scan(t_scan, ranges)
        if timers["uwb"].due(k):
            tag = pos + rot @ self._tag_offset
            uwb = self.uwb.measure(t, tag)

        contacts = p.getContactPoints(bodyA=self.quad.body_id, physicsClientId=cid)
        touched = frozenset(self._link_names.get(c[4], f"body{c[2]}") for c in contacts)
        return StepOutput(
            step=k,
            t=t,
            truth=state,
            rotation=rot,
            scan=scan,
            uwb=uwb,
            altitude=altitude,
            imu=imu,
            contacts=touched,
            lidar_origin_m=lidar_origin,
            uwb_tag_m=tag,
        )

    def close(self) -> None:
        if self.ray_worker is not None:
            self.ray_worker.close()
            self.ray_worker = None
        if self.ray_scene is not None:
            self.ray_scene.close()
            self.ray_scene = None
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
