"""One quadrotor of a mission: its airframe in the simulator and everything that flies it.

A :class:`Vehicle` owns its altitude filter (IMU + sonar), flight controller, localisation
source (:mod:`slam_uav.mission.localisation`), estimator (None with ``slam.enabled`` false),
planner and safety layer (None for the scripted tour, whose path the world keeps clear). The
mission's loop calls, every physics step, :meth:`~Vehicle.sense` (the step's sensor messages),
:meth:`~Vehicle.navigate` (take-off, then the planner at the navigation rate) and
:meth:`~Vehicle.control` (rotor speeds at the controller rate). Nothing here reads the truth
in a :class:`~slam_uav.sim.simulator.StepOutput` except a truth localisation.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from slam_uav.config import ScanFilterConfig
from slam_uav.mission.failsafe import Failsafe
from slam_uav.mission.localisation import Localisation
from slam_uav.mission.schedule import Schedule
from slam_uav.nav.base import NavInput, Planner, transform_xy
from slam_uav.nav.safety import SafetyLayer
from slam_uav.sim.altitude_filter import AltitudeFilter
from slam_uav.sim.controller import FlightController
from slam_uav.sim.simulator import Simulator, StepOutput
from slam_uav.slam.estimator import Estimator
from slam_uav.slam.scan_filter import remove_speckle
from slam_uav.types import PositionCommand, Setpoint, VelocityCommand

TAKEOFF_ALTITUDE_TOLERANCE_M = 0.05
TAKEOFF_VERTICAL_SPEED_MPS = 0.1
"""Take-off is over when the altitude is this close to cruise and this still."""


class Vehicle:
    """Sensors -> estimate -> planner -> safety -> controller -> rotors, for one airframe."""

    def __init__(
        self,
        sim: Simulator,
        localisation: Localisation,
        planner: Planner,
        controller: FlightController,
        altitude: AltitudeFilter,
        estimator: Estimator | None,
        safety: SafetyLayer | None,
        cruise_altitude_m: float,
        takeoff_timeout_s: float,
        imu_dt_s: float,
        index: int = 0,
        scan_filter: ScanFilterConfig | None = None,
    ) -> None:
        self.sim, self.localisation, self.planner = sim, localisation, planner
        self.index = index  # the airframe it flies in the simulator
        #: a team run's hook: the planner's input with the shared map and the teammates
        self.team: Callable[[NavInput], NavInput] | None = None
        self.controller, self.altitude, self.estimator = controller, altitude, estimator
        self.safety = safety
        self.cruise_altitude_m = cruise_altitude_m
        self._takeoff_timeout_s = takeoff_timeout_s
        self._imu_dt_s = imu_dt_s
        #: every scan passes this filter before the estimator and the planner (None: raw)
        self.scan_filter = scan_filter
        self.setpoint: Setpoint | None = None
        self.phase = "takeoff"  # -> "navigate"
        self.takeoff_time_s: float | None = None
        self.end_reason: str | None = None  # why this vehicle ends the run, if it does
        self.gyro_rps = np.zeros(3)
        self.last_scan = None
        self._frame_version = 0
        self.rotors = RotorLog()
        #: the health monitor and failsafes (None: off, or no estimator to judge)
        self.failsafe: Failsafe | None = None

    @property
    def airborne(self) -> bool:
        """Flying (not taking off, not landing on a failsafe: a floor contact then is none)."""
        return self.phase == "navigate" and not (self.failsafe and self.failsafe.landing)

    def sense(self, out: StepOutput) -> None:
        """This step's sensor messages into the altitude filter and the estimator (a scan
        through :attr:`scan_filter` first)."""
        if out.scan is not None and self.scan_filter is not None:
            scan = remove_speckle(out.scan, self.scan_filter)
            if scan is not out.scan:
                out = replace(out, scan=scan)
        if out.imu is not None:
            self.gyro_rps = out.imu.angular_rate_rps
            self.altitude.predict(out.imu.specific_force_mps2, out.rotation, self._imu_dt_s)
        if out.altitude is not None:
            self.altitude.update_sonar(out.altitude.range_m, out.rotation)
        if out.scan is not None:
            self.last_scan = out.scan
        est = self.estimator
        if est is None:
            return
        feed_estimator(est, out)
        if est.map_frame_version != self._frame_version:
            self._frame_version = est.map_frame_version
            if self.localisation.follows_map_frame:
                self._reframe(est.map_from_previous_frame)

    def _reframe(self, moved: np.ndarray) -> None:
        self.planner.reframe(moved)
        self.controller.reframe(float(moved[2]))
        if self.setpoint is not None:
            self.setpoint = reframe_setpoint(self.setpoint, moved)

    def navigate(self, out: StepOutput, schedule: Schedule) -> None:
        """Take off, then fly the planner's commands (through the safety layer)."""
        if self.setpoint is None:
            self.setpoint = self.localisation.first_setpoint(self.cruise_altitude_m)
        if not schedule.due("nav", out.step) or self.setpoint is None:
            return
        if self.phase == "takeoff":
            self._check_takeoff(out.t)
        if self.phase != "navigate":
            return
        inp = self.localisation.nav_input(out, self.altitude, self.last_scan)
        if self.team is not None:
            inp = self.team(inp)
        fs = self.failsafe
        if fs is not None and self._check_health(out.t, fs):
            # lost: never fly on the estimate; hold on the motion filter (IMU + UWB/odometry)
            est = self.estimator
            here = est.flight_estimate().xy_m
            cmd = fs.hold(self.cruise_altitude_m, (inp.pose.x, inp.pose.y), here)
        else:
            cmd = self.planner.step(inp)
            cmd = cmd if fs is None else fs.scale(cmd)
        if self.safety is not None:
            cmd = self.safety.filter(cmd, inp.pose, inp.scan, inp.grid, inp.team)
        self.setpoint = cmd
        if self.planner.done:
            self.end_reason = self.planner.done_reason or "done"

    def _check_health(self, t: float, fs: Failsafe) -> bool:
        """Update the health monitor; True while the vehicle must hold (or is landing), and
        the run's end once landed."""
        assert self.estimator is not None
        fs.monitor.update(self.estimator.health_inputs(t, fs.cfg.nis_window))
        holding = fs.lost(t)
        if fs.landing and self.altitude.altitude_m < fs.cfg.landed_altitude_m:
            self.end_reason = "failsafe_land"
        return holding

    def _check_takeoff(self, t: float) -> None:
        alt = self.altitude
        if (
            abs(alt.altitude_m - self.cruise_altitude_m) < TAKEOFF_ALTITUDE_TOLERANCE_M
            and abs(alt.vertical_speed_mps) < TAKEOFF_VERTICAL_SPEED_MPS
        ):
            self.phase, self.takeoff_time_s = "navigate", t
        elif t > self._takeoff_timeout_s:
            self.end_reason = "takeoff_failed"

    def control(self, out: StepOutput, schedule: Schedule) -> None:
        """Rotor speeds for the current setpoint, at the controller's rate."""
        if not schedule.due("control", out.step) or self.setpoint is None:
            return
        state = self.localisation.flight_state(out, self.altitude, self.gyro_rps)
        omega = self.controller.update(self.setpoint, state, 1.0 / schedule.rate_hz("control"))
        self.sim.command_rotor_speeds(omega, self.index)
        self.rotors.add(omega, self.controller.saturated)


class RotorLog:
    """What the rotors were asked for: the fastest command and how often the mixer clipped."""

    def __init__(self) -> None:
        self.max_speed_rads = 0.0
        self.saturated_steps = 0
        self.control_steps = 0

    def add(self, omega_rads: np.ndarray, saturated: bool | int) -> None:
        self.control_steps += 1
        self.saturated_steps += saturated
        self.max_speed_rads = max(self.max_speed_rads, float(omega_rads.max()))

    @property
    def saturation_fraction(self) -> float:
        return self.saturated_steps / max(self.control_steps, 1)


def feed_estimator(est: Estimator, out: StepOutput) -> None:
    """Hand the estimator this step's sensor messages (never the truth in ``out``)."""
    if out.imu is not None:
        est.on_imu(out.imu)
    if out.altitude is not None:
        est.on_altitude(out.altitude)
    if out.scan is not None:  # before UWB: a range then finds the odometry at its own time
        est.on_scan(out.scan)
    if out.uwb is not None:
        est.on_uwb(out.uwb)


def reframe_setpoint(sp: Setpoint, old_in_new: np.ndarray) -> Setpoint:
    """A setpoint of the old map frame, expressed in the new one."""
    if isinstance(sp, PositionCommand):
        xy = transform_xy(old_in_new, np.array([sp.x_m, sp.y_m]))[0]
        yaw = None if sp.yaw_rad is None else sp.yaw_rad + float(old_in_new[2])
        return PositionCommand(float(xy[0]), float(xy[1]), sp.altitude_m, yaw)
    if sp.frame == "world":
        c, s = math.cos(old_in_new[2]), math.sin(old_in_new[2])
        vx, vy = c * sp.vx_mps - s * sp.vy_mps, s * sp.vx_mps + c * sp.vy_mps
        return VelocityCommand(vx, vy, sp.altitude_m, sp.yaw_rate_rps, sp.frame)
    return sp
