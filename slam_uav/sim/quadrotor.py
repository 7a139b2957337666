"""Quadrotor rigid body in pybullet, moved only by rotor forces, reaction torques and drag.

Per physics step (240 Hz by default) :meth:`Quadrotor.apply_forces` advances the first-order
motor model toward the commanded rotor speeds, then applies

* each rotor's thrust ``(1 - f_i) kf w_i^2`` along body +z at that rotor's hub (world frame
  force at the hub's world position; ``f_i`` a motor fault's thrust loss, 0 when healthy),
* the sum of rotor reaction torques ``-spin_i * km * w_i^2`` about body +z,
* linear drag ``-R diag(c) R^T (v - v_wind)`` at the centre of mass (``v_wind``: the air's
  velocity, world frame, zero without a wind fault) and rotational drag ``-c_w * omega``.

Faults set ``f`` and ``v_wind`` through :meth:`Quadrotor.set_disturbance`
(:mod:`slam_uav.sim.faults`); healthy values give bit for bit the forces of the plain model.

pybullet clears external forces after every ``stepSimulation``, so this is called every step.
Mass and inertia come from the URDF (via pybullet), rotor positions and spin directions from
the URDF by link name, coefficients from :class:`~slam_uav.config.QuadrotorConfig`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p

from slam_uav.config import QuadrotorConfig
from slam_uav.errors import UserError
from slam_uav.sim.airframe import LIDAR_LINK, ROTOR_LINKS, SONAR_LINK, UWB_TAG_LINK
from slam_uav.sim.collision_groups import VEHICLE_MASK, vehicle_group
from slam_uav.types import GroundTruth


@dataclass(frozen=True)
class VehicleParams:
    """What the flight controller may know about the vehicle (nominal values, SI units)."""

    mass_kg: float
    inertia_diag_kgm2: np.ndarray
    rotor_positions_body_m: np.ndarray  # (4, 3), relative to the centre of mass
    rotor_spin_ccw: np.ndarray  # (4,), +1 counter-clockwise seen from above
    thrust_coeff: float
    torque_coeff: float
    rotor_speed_min_rads: float
    rotor_speed_max_rads: float


def read_rotor_spins(urdf_path: Path) -> dict[str, int]:
    """Spin direction of every rotor link from the URDF's ``<slam_uav_rotor>`` elements."""
    root = ET.parse(urdf_path).getroot()
    spins = {
        el.get("link"): (1 if el.get("spin") == "ccw" else -1) for el in root.iter("slam_uav_rotor")
    }
    missing = [name for name in ROTOR_LINKS if name not in spins]
    if missing:
        raise UserError(f"vehicle URDF {urdf_path} declares no spin for {', '.join(missing)}")
    return spins


def quat_to_matrix(q_xyzw) -> np.ndarray:
    """Rotation matrix (world from body) of an xyzw quaternion."""
    return np.array(p.getMatrixFromQuaternion(q_xyzw)).reshape(3, 3)


class Quadrotor:
    """The vehicle body and its actuators in one pybullet client."""

    def __init__(
        self,
        client_id: int,
        urdf_path: Path,
        cfg: QuadrotorConfig,
        physics_hz: int,
        start_xyz: tuple[float, float, float],
        start_yaw_rad: float,
        index: int = 0,
    ) -> None:
        if cfg.rotor_speed_max_rads <= cfg.rotor_speed_min_rads:
            raise UserError("quadrotor.rotor_speed_max_rads must exceed rotor_speed_min_rads")
        self._client, self._cfg = client_id, cfg
        self._dt = 1.0 / physics_hz
        self.index = index
        self.collision_group = vehicle_group(index)
        quat = p.getQuaternionFromEuler((0.0, 0.0, start_yaw_rad))
        self.body_id = p.loadURDF(
            str(urdf_path),
            start_xyz,
            quat,
            flags=p.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client_id,
        )
        self.link_index = {
            p.getJointInfo(self.body_id, j, physicsClientId=client_id)[12].decode(): j
            for j in range(p.getNumJoints(self.body_id, physicsClientId=client_id))
        }
        for link in [-1, *self.link_index.values()]:
            # pybullet's default damping would be a second, hidden drag model
            p.changeDynamics(
                self.body_id,
                link,
                linearDamping=0.0,
                angularDamping=0.0,
                physicsClientId=client_id,
            )
            p.setCollisionFilterGroupMask(
                self.body_id, link, self.collision_group, VEHICLE_MASK, physicsClientId=client_id
            )
        info = p.getDynamicsInfo(self.body_id, -1, physicsClientId=client_id)
        spins = read_rotor_spins(urdf_path)
        self.params = VehicleParams(
            mass_kg=float(info[0]),
            inertia_diag_kgm2=np.array(info[2], dtype=float),
            rotor_positions_body_m=np.array([self.link_offset(n) for n in ROTOR_LINKS]),
            rotor_spin_ccw=np.array([spins[n] for n in ROTOR_LINKS], dtype=float),
            thrust_coeff=cfg.thrust_coeff_n_per_rad2s2,
            torque_coeff=cfg.torque_coeff_nm_per_rad2s2,
            rotor_speed_min_rads=cfg.rotor_speed_min_rads,
            rotor_speed_max_rads=cfg.rotor_speed_max_rads,
        )
        self._alpha = 1.0 - math.exp(-self._dt / cfg.motor_time_constant_s)
        self._drag_f = [float(c) for c in cfg.linear_drag_n_per_mps]
        self.set_disturbance([0.0] * 4, [0.0] * 3)  # healthy rotors, still air
        # armed on the ground: motors spin at idle until the first command
        self.rotor_speeds_rads = np.full(4, cfg.rotor_speed_min_rads)
        self._rotor_cmd = self.rotor_speeds_rads.copy()
        self._rotor_xyz_f = self.params.rotor_positions_body_m.tolist()
        self._yaw_torque_f = (-self.params.rotor_spin_ccw * cfg.torque_coeff_nm_per_rad2s2).tolist()

    def link_offset(self, link_name: str) -> np.ndarray:
        """Fixed offset of a named child link from the centre of mass, body frame, m."""
        if link_name not in self.link_index:
            raise UserError(f"vehicle URDF has no link '{link_name}'")
        info = p.getJointInfo(
            self.body_id, self.link_index[link_name], physicsClientId=self._client
        )
        return np.array(info[14], dtype=float)

    @property
    def lidar_offset_m(self) -> np.ndarray:
        return self.link_offset(LIDAR_LINK)

    @property
    def sonar_offset_m(self) -> np.ndarray:
        return self.link_offset(SONAR_LINK)

    @property
    def uwb_tag_offset_m(self) -> np.ndarray:
        return self.link_offset(UWB_TAG_LINK)

    def command_rotor_speeds(self, omega_rads: np.ndarray) -> None:
        """Set the motor speed commands, rad/s; clipped to the motor limits."""
        self._rotor_cmd = np.clip(
            omega_rads, self._cfg.rotor_speed_min_rads, self._cfg.rotor_speed_max_rads
        )

    def set_disturbance(self, thrust_loss: Sequence[float], wind_mps: Sequence[float]) -> None:
        """Faults from now on: rotor ``i`` gives ``(1 - thrust_loss[i]) kf w_i^2`` (a share,
        0..1, in the order of ``ROTOR_LINKS``) and the air moves at ``wind_mps`` (world frame,
        m/s); zeros restore the healthy airframe exactly."""
        kf = float(self._cfg.thrust_coeff_n_per_rad2s2)
        self._kf_f = [kf * (1.0 - float(f)) for f in thrust_loss]
        wx, wy, wz = (float(w) for w in wind_mps)
        self._wind_f = (wx, wy, wz)

    @property
    def wind_mps(self) -> np.ndarray:
        """The air's velocity the drag acts against, world frame, m/s."""
        return np.array(self._wind_f)

    def rotor_thrusts_n(self) -> np.ndarray:
        """(4,) rotor thrusts at the current rotor speeds, ``(1 - f_i) kf w_i^2``, N."""
        return np.array(self._kf_f) * self.rotor_speeds_rads**2

    def read_state(self, t: float) -> GroundTruth:
        """True base state (centre of mass) from pybullet."""
        pos, quat = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._client)
        vel, omega = p.getBaseVelocity(self.body_id, physicsClientId=self._client)
        return GroundTruth(
            t=t,
            position_m=np.array(pos),
            quaternion_xyzw=np.array(quat),
            velocity_mps=np.array(vel),
            angular_velocity_rps=np.array(omega),
        )

    def apply_forces(self, state: GroundTruth, rotation: np.ndarray) -> None:
        """Advance the motors one step and apply this step's forces and torques.

        Scalar float arithmetic on purpose: this runs every physics step.
        """
        w = self.rotor_speeds_rads
        w += self._alpha * (self._rotor_cmd - w)
        w2 = (w * w).tolist()
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation.tolist()
        px, py, pz = state.position_m.tolist()
        cid, body, world = self._client, self.body_id, p.WORLD_FRAME
        for (hx, hy, hz), wi2, kf in zip(self._rotor_xyz_f, w2, self._kf_f, strict=True):
            thrust = kf * wi2
            hub = (
                px + r00 * hx + r01 * hy + r02 * hz,
                py + r10 * hx + r11 * hy + r12 * hz,
                pz + r20 * hx + r21 * hy + r22 * hz,
            )
            force = (r02 * thrust, r12 * thrust, r22 * thrust)
            p.applyExternalForce(body, -1, force, hub, world, physicsClientId=cid)
        wx, wy, wz = self._wind_f
        vx, vy, vz = state.velocity_mps.tolist()
        vx, vy, vz = vx - wx, vy - wy, vz - wz  # the air-relative velocity (x - 0.0 == x)
        cx, cy, cz = self._drag_f
        # body-frame velocity, scaled by the drag coefficients, rotated back to the world
        bx = -cx * (r00 * vx + r10 * vy + r20 * vz)
        by = -cy * (r01 * vx + r11 * vy + r21 * vz)
        bz = -cz * (r02 * vx + r12 * vy + r22 * vz)
        drag = (
            r00 * bx + r01 * by + r02 * bz,
            r10 * bx + r11 * by + r12 * bz,
            r20 * bx + r21 * by + r22 * bz,
        )
        p.applyExternalForce(body, -1, drag, (px, py, pz), world, physicsClientId=cid)
        yaw_torque = sum(c * x for c, x in zip(self._yaw_torque_f, w2, strict=True))
        cw = self._cfg.angular_drag_nm_per_rads
        ox, oy, oz = state.angular_velocity_rps.tolist()
        torque = (
            r02 * yaw_torque - cw * ox,
            r12 * yaw_torque - cw * oy,
            r22 * yaw_torque - cw * oz,
        )
        p.applyExternalTorque(body, -1, torque, world, physicsClientId=cid)
