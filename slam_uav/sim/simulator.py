"""The stepping loop: one pybullet client with a world, the quadrotors and their sensors.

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

Several vehicles (``starts``: one world start per vehicle) fly in the same client, each a
:class:`~slam_uav.sim.vehicle_rig.VehicleRig` (its airframe in its own collision group, its
own sensors and streams: vehicle ``i`` takes the generator's ``i``-th ``spawn(4)``, so vehicle
0 of a team draws exactly what a single vehicle draws). Their rays see each other: in the
physics client directly, in the mesh ray scene through :class:`~slam_uav.sim.ray_scene.
AirframeCopies` moved to the true poses of the step before any ray is cast. A contact with
another airframe is named ``uav<j>``. :meth:`Simulator.step_all` returns one
:class:`StepOutput` per vehicle; :meth:`Simulator.step` vehicle 0's.

The ``faults`` config section becomes :attr:`Simulator.faults`, a
:class:`~slam_uav.sim.faults.FaultSchedule` (None without faults: the clean run's code path)
that sets the airframes' disturbances before each step and filters the delivered messages.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from slam_uav.config import Config
from slam_uav.errors import UserError
from slam_uav.sim.collision_groups import MAX_VEHICLES
from slam_uav.sim.faults import FaultSchedule
from slam_uav.sim.quadrotor import Quadrotor
from slam_uav.sim.rate import RateTimer
from slam_uav.sim.ray_scene import AirframeCopies, AirframePose, RayScene
from slam_uav.sim.ray_worker import RayWorker
from slam_uav.sim.vehicle_rig import SENSORS, VehicleRig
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
    """Owns the pybullet client; use as a context manager or call :meth:`close`.

    ``start_index``: the world start of the one vehicle, or a sequence of starts, one per
    vehicle (at most ``MAX_VEHICLES``, no start twice)."""

    def __init__(
        self, spec: WorldSpec, cfg: Config, start_index: int | Sequence[int], seed: int
    ) -> None:
        starts = [start_index] if isinstance(start_index, int) else [int(s) for s in start_index]
        check_starts(spec, starts)
        self.spec = spec
        self.cfg = cfg
        self.starts = starts
        self.dt = 1.0 / cfg.physics.rate_hz
        self.client = p.connect(p.DIRECT)
        self.ray_scene: RayScene | None = None
        self.ray_worker: RayWorker | None = None
        self.airframe_copies: AirframeCopies | None = None
        #: physics steps from taking a scan to delivering it
        self.lidar_latency_steps = int(round(cfg.lidar.latency_s * cfg.physics.rate_hz))
        try:
            if cfg.lidar.ray_worker and self.lidar_latency_steps > 0:
                # starts up beside our set-up; airframe copies only where teammates exist
                copies = len(starts) if len(starts) > 1 else 0
                urdf = worlds_dir() / cfg.quadrotor.urdf
                self.ray_worker = RayWorker(spec, cfg.lidar, urdf, copies)
            self._setup(seed)
        except BaseException:
            self.close()
            raise

    def _setup(self, seed: int) -> None:
        cfg, cid = self.cfg, self.client
        p.setGravity(0.0, 0.0, -cfg.physics.gravity_mps2, physicsClientId=cid)
        p.setTimeStep(self.dt, physicsClientId=cid)
        p.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=cid)
        self.world = load_world(cid, self.spec)
        quads = [self._place_vehicle(start, i) for i, start in enumerate(self.starts)]
        ray_cid = cid
        if cfg.physics.sensor_rays == "mesh":
            self.ray_scene = RayScene(cid, [self.world.body_id])
            ray_cid = self.ray_scene.client
            if len(quads) > 1:
                urdf = worlds_dir() / cfg.quadrotor.urdf
                self.airframe_copies = AirframeCopies(ray_cid, urdf, len(quads))
        rng = np.random.default_rng(seed)  # each rig spawns its four streams, in order
        self.rigs = [VehicleRig(q, ray_cid, self.spec, cfg, rng) for q in quads]
        self.faults: FaultSchedule | None = None
        if cfg.faults:  # their own stream: a clean run draws exactly what it drew before
            anchors = [a.id for a in self.spec.anchors]
            self.faults = FaultSchedule(cfg.faults, len(quads), anchors, seed, self.dt)
        hz = cfg.physics.rate_hz
        rates = {"lidar": cfg.lidar.rate_hz, "uwb": cfg.uwb.rate_hz}
        rates |= {"sonar": cfg.sonar.rate_hz, "imu": cfg.imu.rate_hz}
        self.timers = {name: RateTimer(rates[name], hz) for name in SENSORS}
        self._link_names = {v: k for k, v in self.world.link_index_by_name.items()}
        self._uav_names = {q.body_id: f"uav{q.index}" for q in quads}
        self.step_index = 0
        self.t = 0.0

    def _place_vehicle(self, start_index: int, index: int) -> Quadrotor:
        """Load vehicle ``index``'s quadrotor at a start pose, resting on its legs."""
        cfg, cid = self.cfg, self.client
        start = self.spec.starts[start_index]
        yaw = math.radians(start.yaw_deg)
        quad = Quadrotor(
            cid,
            worlds_dir() / cfg.quadrotor.urdf,
            cfg.quadrotor,
            cfg.physics.rate_hz,
            (start.x, start.y, 1.0),
            yaw,
            index=index,
        )
        # rest on the legs: lower the body until its lowest collision point touches the floor
        # (before the first step; after it the vehicle only moves by forces)
        lowest = p.getAABB(quad.body_id, -1, physicsClientId=cid)[0][2]
        for link in quad.link_index.values():
            lowest = min(lowest, p.getAABB(quad.body_id, link, physicsClientId=cid)[0][2])
        z0 = 1.0 - lowest + 1e-3
        p.resetBasePositionAndOrientation(
            quad.body_id,
            (start.x, start.y, z0),
            p.getQuaternionFromEuler((0, 0, yaw)),
            physicsClientId=cid,
        )
        return quad

    # vehicle 0's parts (a single-vehicle run's)
    @property
    def quad(self) -> Quadrotor:
        return self.rigs[0].quad

    @property
    def lidar(self):
        return self.rigs[0].lidar

    @property
    def uwb(self):
        return self.rigs[0].uwb

    @property
    def sonar(self):
        return self.rigs[0].sonar

    @property
    def imu(self):
        return self.rigs[0].imu

    @property
    def state(self) -> GroundTruth:
        return self.rigs[0].state

    @property
    def rotation(self) -> np.ndarray:
        return self.rigs[0].rotation

    @property
    def vehicle_count(self) -> int:
        return len(self.rigs)

    def command_rotor_speeds(self, omega_rads: np.ndarray, vehicle: int = 0) -> None:
        self.rigs[vehicle].quad.command_rotor_speeds(omega_rads)

    def step(self) -> StepOutput:
        """Advance one physics step; vehicle 0's sensor messages (see :meth:`step_all`)."""
        return self.step_all()[0]

    def step_all(self) -> list[StepOutput]:
        """Advance one physics step and sample every vehicle's sensors that are due."""
        cid = self.client
        rigs = self.rigs
        before = [rig.state for rig in rigs]
        faults = self.faults
        if faults is not None:
            faults.before_step(self.t, [rig.quad for rig in rigs])
        for rig in rigs:
            rig.quad.apply_forces(rig.state, rig.rotation)
        p.stepSimulation(physicsClientId=cid)
        self.step_index += 1
        k = self.step_index
        self.t = t = k * self.dt
        for rig in rigs:
            rig.read_state(t)
        due = {name: timer.due(k) for name, timer in self.timers.items()}
        poses = self._pose_airframes(due)
        latency, worker = self.lidar_latency_steps, self.ray_worker
        outs = []
        for rig, prior in zip(rigs, before, strict=True):
            msgs = rig.sense(k, t, due, prior, self.dt, latency, worker, poses)
            if faults is not None:
                faults.filter_messages(rig.index, t, msgs)
            outs.append(
                StepOutput(
                    step=k,
                    t=t,
                    truth=rig.state,
                    rotation=rig.rotation,
                    contacts=rig.contacts(cid, self._contact_name),
                    **msgs,
                )
            )
        return outs

    def _pose_airframes(self, due: dict[str, bool]):
        """Move the ray scene's airframe copies to this step's poses when rays are cast now;
        returns the callable that gives the poses for a ray worker's scene."""
        poses: list[AirframePose] | None = None

        def current() -> list[AirframePose] | None:
            nonlocal poses
            if len(self.rigs) == 1:
                return None
            if poses is None:
                poses = [rig.base_pose() for rig in self.rigs]
            return poses

        copies = self.airframe_copies
        casts_here = due["uwb"] or due["sonar"] or (due["lidar"] and self.ray_worker is None)
        if copies is not None and casts_here:
            copies.move(current())
        return current

    def _contact_name(self, body: int, link: int) -> str:
        if body == self.world.body_id:
            return self._link_names.get(link, f"body{body}")
        return self._uav_names.get(body, f"body{body}")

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


def check_starts(spec: WorldSpec, starts: Sequence[int]) -> None:
    """UserError unless ``starts`` are 1 .. ``MAX_VEHICLES`` distinct starts of the world."""
    if not 1 <= len(starts) <= MAX_VEHICLES:
        raise UserError(f"a run flies 1 to {MAX_VEHICLES} vehicles, got {len(starts)}")
    if len(set(starts)) != len(starts):
        raise UserError(f"each vehicle needs its own start, got {list(starts)}")
    for s in starts:
        spec.check_start(s)
