"""Hector-class X quadrotor airframe and the URDF generated from it.

All mass sits in the base link, whose inertia is composed from the parts below with the
parallel-axis theorem, so the URDF's inertia is consistent with its mass distribution.
Rotors, LIDAR, sonar and UWB tag are massless child links on fixed joints: frames that the
dynamics and sensors find by name. The base link frame is the centre of mass (pybullet
reports base poses at the inertial frame, so keeping them equal avoids an offset).

Body frame FLU (x forward, y left, z up). Rotor layout, seen from above::

        front
     r0 (ccw)   r1 (cw)        r0 = front-left,  r1 = front-right
          \\   /
           [ ]
          /   \\
     r3 (cw)    r2 (ccw)       r2 = rear-right,  r3 = rear-left
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ROTOR_LINKS = ("rotor_0", "rotor_1", "rotor_2", "rotor_3")
ROTOR_SPIN_CCW = {"rotor_0": 1, "rotor_1": -1, "rotor_2": 1, "rotor_3": -1}
LIDAR_LINK = "lidar"
SONAR_LINK = "sonar"
UWB_TAG_LINK = "uwb_tag"


@dataclass(frozen=True)
class Part:
    """A solid part: a box (size_m) of uniform density, or a point mass (size_m all zero)."""

    name: str
    mass_kg: float
    center_m: tuple[float, float, float]
    size_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Airframe:
    """Geometry and masses of the vehicle (positions relative to the body's geometric centre)."""

    arm_length_m: float = 0.2
    body_size_m: tuple[float, float, float] = (0.18, 0.18, 0.07)
    body_mass_kg: float = 0.49
    battery_mass_kg: float = 0.36
    battery_size_m: tuple[float, float, float] = (0.15, 0.05, 0.04)
    motor_mass_kg: float = 0.07
    arm_mass_kg: float = 0.025
    prop_radius_m: float = 0.12
    lidar_mass_kg: float = 0.21  # Hokuyo UTM-30LX
    lidar_offset_m: tuple[float, float, float] = (0.0, 0.0, -0.095)
    lidar_size_m: tuple[float, float, float] = (0.06, 0.06, 0.085)
    sonar_offset_m: tuple[float, float, float] = (0.06, 0.0, -0.04)
    uwb_tag_offset_m: tuple[float, float, float] = (-0.07, 0.05, 0.05)
    leg_mass_kg: float = 0.015
    leg_height_m: float = 0.2

    def rotor_positions(self) -> np.ndarray:
        """(4, 3) rotor hub positions about the geometric centre, order of ROTOR_LINKS."""
        d = self.arm_length_m / np.sqrt(2.0)
        z = self.body_size_m[2] / 2 + 0.02
        return np.array([[d, d, z], [d, -d, z], [-d, -d, z], [-d, d, z]])

    def leg_positions(self) -> np.ndarray:
        """(4, 3) centres of the landing legs (thin vertical boxes under the arms)."""
        d = 0.6 * self.arm_length_m / np.sqrt(2.0)
        z = -self.leg_height_m / 2
        return np.array([[d, d, z], [d, -d, z], [-d, -d, z], [-d, d, z]])

    def parts(self) -> list[Part]:
        parts = [
            Part("body", self.body_mass_kg, (0.0, 0.0, 0.0), self.body_size_m),
            Part("battery", self.battery_mass_kg, (0.0, 0.0, 0.055), self.battery_size_m),
            Part("lidar", self.lidar_mass_kg, self.lidar_offset_m, self.lidar_size_m),
        ]
        for i, p in enumerate(self.rotor_positions()):
            parts.append(Part(f"motor_{i}", self.motor_mass_kg, tuple(p)))
            mid = p / 2
            parts.append(Part(f"arm_{i}", self.arm_mass_kg, (mid[0], mid[1], 0.0)))
        for i, p in enumerate(self.leg_positions()):
            parts.append(Part(f"leg_{i}", self.leg_mass_kg, tuple(p)))
        return parts

    @property
    def mass_kg(self) -> float:
        return float(sum(p.mass_kg for p in self.parts()))

    def center_of_mass(self) -> np.ndarray:
        parts = self.parts()
        m = np.array([p.mass_kg for p in parts])
        c = np.array([p.center_m for p in parts])
        return (m[:, None] * c).sum(axis=0) / m.sum()

    def inertia_about_com(self) -> np.ndarray:
        """3x3 inertia tensor about the centre of mass, body axes, kg m^2."""
        com = self.center_of_mass()
        inertia = np.zeros((3, 3))
        for p in self.parts():
            sx, sy, sz = p.size_m
            own = (p.mass_kg / 12.0) * np.diag([sy**2 + sz**2, sx**2 + sz**2, sx**2 + sy**2])
            r = np.asarray(p.center_m) - com
            inertia += own + p.mass_kg * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
        return inertia

    def max_radius_m(self) -> float:
        """Horizontal radius of the airframe including the rotor discs, m."""
        return float(self.arm_length_m + self.prop_radius_m)


def _f(x: float) -> str:
    return f"{0.0 if abs(x) < 1e-12 else x:.6g}"


def _xyz(v) -> str:
    return " ".join(_f(float(c)) for c in v)


def quadrotor_urdf_text(frame: Airframe = Airframe()) -> str:
    """The vehicle URDF. Deterministic text; the base frame is the centre of mass."""
    com = frame.center_of_mass()
    inertia = frame.inertia_about_com()
    ixx, iyy, izz = inertia[0, 0], inertia[1, 1], inertia[2, 2]
    ixy, ixz, iyz = inertia[0, 1], inertia[0, 2], inertia[1, 2]

    def rel(p) -> np.ndarray:
        return np.asarray(p, dtype=float) - com

    lines = [
        '<?xml version="1.0"?>',
        "<!-- generated by tools/build_worlds.py from slam_uav/sim/airframe.py; do not edit -->",
        '<robot name="slam_uav_quadrotor">',
        '  <link name="base_link">',
        "    <inertial>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'      <mass value="{_f(frame.mass_kg)}"/>',
        f'      <inertia ixx="{_f(ixx)}" ixy="{_f(ixy)}" ixz="{_f(ixz)}" iyy="{_f(iyy)}"'
        f' iyz="{_f(iyz)}" izz="{_f(izz)}"/>',
        "    </inertial>",
    ]

    def box(kind: str, center, size, rgba: str | None = None) -> None:
        lines.append(f"    <{kind}>")
        lines.append(f'      <origin xyz="{_xyz(rel(center))}" rpy="0 0 0"/>')
        lines.append(f'      <geometry><box size="{_xyz(size)}"/></geometry>')
        if rgba is not None:
            lines.append(f'      <material name="m"><color rgba="{rgba}"/></material>')
        lines.append(f"    </{kind}>")

    def cylinder(kind: str, center, radius: float, length: float, rgba: str | None = None):
        lines.append(f"    <{kind}>")
        lines.append(f'      <origin xyz="{_xyz(rel(center))}" rpy="0 0 0"/>')
        lines.append(
            f'      <geometry><cylinder radius="{_f(radius)}" length="{_f(length)}"/></geometry>'
        )
        if rgba is not None:
            lines.append(f'      <material name="m"><color rgba="{rgba}"/></material>')
        lines.append(f"    </{kind}>")

    for kind in ("visual", "collision"):
        rgba = "0.2 0.2 0.25 1" if kind == "visual" else None
        box(kind, (0, 0, 0), frame.body_size_m, rgba)
        box(kind, frame.lidar_offset_m, frame.lidar_size_m, rgba)
        for p in frame.rotor_positions():
            cylinder(kind, p, frame.prop_radius_m, 0.02, rgba)
        for p in frame.leg_positions():
            box(kind, p, (0.02, 0.02, frame.leg_height_m), rgba)
    for i, p in enumerate(frame.rotor_positions()):
        mid = p / 2
        length = float(np.hypot(p[0], p[1]))
        yaw = float(np.arctan2(p[1], p[0]))
        lines += [
            "    <visual>",
            f'      <origin xyz="{_xyz(rel((mid[0], mid[1], 0.0)))}" rpy="0 0 {_f(yaw)}"/>',
            f'      <geometry><box size="{_f(length)} 0.025 0.02"/></geometry>',
            '      <material name="m"><color rgba="0.1 0.1 0.1 1"/></material>',
            "    </visual>",
        ]
        del i
    lines.append("  </link>")

    frames = [(name, p) for name, p in zip(ROTOR_LINKS, frame.rotor_positions(), strict=True)]
    frames += [
        (LIDAR_LINK, frame.lidar_offset_m),
        (SONAR_LINK, frame.sonar_offset_m),
        (UWB_TAG_LINK, frame.uwb_tag_offset_m),
    ]
    for name, p in frames:
        lines += [
            f'  <link name="{name}">',
            "    <inertial>",
            '      <origin xyz="0 0 0"/>',
            '      <mass value="0"/>',
            '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
            "    </inertial>",
            "  </link>",
            f'  <joint name="{name}_joint" type="fixed">',
            '    <parent link="base_link"/>',
            f'    <child link="{name}"/>',
            f'    <origin xyz="{_xyz(rel(p))}" rpy="0 0 0"/>',
            "  </joint>",
        ]
    for name in ROTOR_LINKS:
        spin = "ccw" if ROTOR_SPIN_CCW[name] > 0 else "cw"
        lines.append(f'  <slam_uav_rotor link="{name}" spin="{spin}"/>')
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
