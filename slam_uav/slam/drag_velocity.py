"""The body's air-relative horizontal velocity from the accelerometer, through rotor drag.

A multirotor's accelerometer does not see gravity's direction: it reads the specific force
``(thrust + drag) / m``, and the thrust is along the body z axis. What it reads along the
body x and y axes is the drag alone, which for a rotor airframe is close to linear in the
air-relative velocity (Leishman, Macdonald, Beard and McLain, "Quadrotors and
accelerometers: state estimation with an improved dynamic model", IEEE Control Systems
34(1), 2014; PX4's EKF2 fuses it as "drag fusion")::

    f_body_xy = -(c_xy / m) * v_body_xy     =>     v_body_xy = -f_body_xy * m / c_xy

so the velocity is observable from the accelerometer alone, whatever the attitude filter's
levelling error (which hides the acceleration that error causes from a levelled dead
reckoning). It is relative to the air: in wind it is the vehicle's velocity minus the
wind's. The estimator uses it while no scans come (a LIDAR blackout), when there is nothing
else to see the velocity with.

Frames: the IMU's body frame in, the level frame out (z up, heading of the body), m/s.
"""

from __future__ import annotations

import numpy as np


def drag_velocity_level(
    specific_force_body_mps2: np.ndarray,
    rotation_level: np.ndarray,
    drag_per_mass_per_s: np.ndarray,
    vertical_mps: float = 0.0,
) -> np.ndarray:
    """Horizontal air-relative velocity (vx, vy) in the level frame, m/s.

    ``specific_force_body_mps2`` (3,) is the accelerometer's reading (body frame),
    ``rotation_level`` (3, 3) the level frame from the body (the attitude filter's),
    ``drag_per_mass_per_s`` (2,) the linear drag coefficients over the mass along body x
    and y, 1/s, and ``vertical_mps`` the level frame's vertical velocity (0: a hold). The
    drag gives the body-frame x and y velocities; with the vertical one given, the level
    frame's horizontal velocity solves ``(L^T v)_xy = v_body_xy`` (L = ``rotation_level``).
    """
    f = np.asarray(specific_force_body_mps2, dtype=float)
    v_body_xy = -f[:2] / np.asarray(drag_per_mass_per_s, dtype=float)
    body_from_level = np.asarray(rotation_level, dtype=float).T
    rhs = v_body_xy - body_from_level[:2, 2] * vertical_mps
    return np.linalg.solve(body_from_level[:2, :2], rhs)
