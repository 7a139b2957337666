"""A mission hook that records one vehicle's run as a ROS 2 bag (MCAP; ``slam-uav run --bag``).

It reads what the recording reads (:mod:`slam_uav.mission.recording`): the step's sensor
messages as they came out of the simulator, the vehicle's estimator (scan-odometry pose,
map-frame pose, height, grid) and the truth, which goes to the ``base_link_truth`` frame only.
Topics, frames and message conventions are :mod:`slam_uav.io.ros2_bag`'s.

Rates: every sensor message as delivered (LIDAR 40 Hz, IMU, sonar, UWB at their config rates),
the estimate on each scan (stamped with the scan's acquisition time, the pose it gives),
``/clock`` at :data:`CLOCK_RATE_HZ`, the truth at :data:`TRUTH_RATE_HZ` and the grid at
:data:`MAP_RATE_HZ`; at the end, the final ``map -> odom`` (the alignment may come only as the
run ends) and the final (settled) map, the one ``map.pgm`` holds.

The bag is written under a temporary name and renamed onto its path when the run is over
(:meth:`BagHook.finish`): a crashed run leaves no bag, an existing file is replaced (as the
rerun recording is). The hook only reads; a run with a bag gives the results of one without.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from slam_uav.io.ros2_bag import (
    MAP,
    ODOM,
    BagSensors,
    EstimateSample,
    GridSample,
    Ros2BagWriter,
    check_bag_path,
)
from slam_uav.mission.evaluation import VehicleEvaluation
from slam_uav.mission.schedule import Schedule
from slam_uav.mission.vehicle import Vehicle
from slam_uav.sim.simulator import Simulator, StepOutput
from slam_uav.slam import se2
from slam_uav.slam.estimator import Estimator
from slam_uav.world.world_spec import WorldSpec

CLOCK_RATE_HZ = 120.0  # every 2nd step of the default 240 Hz physics clock
TRUTH_RATE_HZ = 40.0
MAP_RATE_HZ = 1.0


class BagHook:
    """Writes a ROS 2 bag of the run to ``path`` (``*.mcap``); a :class:`MissionHook`.

    Use it as a context manager around the run: leaving it on an error drops the unfinished
    bag. ``compress``: zstd chunks (MCAP's own compression)."""

    def __init__(self, path: str | Path, compress: bool = True) -> None:
        self.path = check_bag_path(path)
        self.compress = compress
        self.writer: Ros2BagWriter | None = None
        self.schedule: Schedule | None = None
        self._last_t = 0.0
        self._estimator: Estimator | None = None
        #: wall time spent on the bag (opening, writing, closing), s: what it costs a run
        self.write_s = 0.0

    def start(self, spec: WorldSpec, sim: Simulator) -> None:
        t0 = time.perf_counter()
        cfg, quad = sim.cfg, sim.quad
        sensors = BagSensors(
            laser_offset_m=quad.lidar_offset_m,
            sonar_offset_m=quad.sonar_offset_m,
            tag_offset_m=quad.uwb_tag_offset_m,
            anchors={a.id: np.asarray(a.position, dtype=float) for a in spec.anchors},
            scan_period_s=1.0 / cfg.lidar.rate_hz,
            sonar_range_m=(cfg.sonar.range_min_m, cfg.sonar.range_max_m),
            uwb_max_range_m=cfg.uwb.max_range_m,
            gyro_noise_std_rps=cfg.imu.gyro_noise_std_rps,
            accel_noise_std_mps2=cfg.imu.accel_noise_std_mps2,
        )
        rates = {"clock": CLOCK_RATE_HZ, "truth": TRUTH_RATE_HZ, "map": MAP_RATE_HZ}
        self.schedule = Schedule(cfg.physics.rate_hz, rates)
        self.writer = Ros2BagWriter(self.path, sensors, compress=self.compress)
        self.write_s += time.perf_counter() - t0

    def after_step(self, out: StepOutput, vehicle: Vehicle, evaluation: VehicleEvaluation):
        w, due = self.writer, self.schedule.due
        assert w is not None, "BagHook.start was not called"
        t0 = time.perf_counter()
        t, k = out.t, out.step
        if due("clock", k):
            w.write_clock(t)
        if out.imu is not None:
            w.write_imu(out.imu, t)
        if out.altitude is not None:
            w.write_altitude(out.altitude, t)
        est = vehicle.estimator
        if out.scan is not None:
            w.write_scan(out.scan, t)
            if est is not None and est.has_odometry:
                w.write_estimate(estimate_sample(est, out.scan.t, vehicle.gyro_rps), t)
        if out.uwb is not None and out.uwb.ranges:
            w.write_uwb(out.uwb, t)
        if due("truth", k):
            w.write_truth(t, out.truth.position_m, out.truth.quaternion_xyzw)
        if est is not None and est.has_odometry and due("map", k):
            w.write_map(grid_sample(est, t), t)
        self._last_t, self._estimator = t, est
        self.write_s += time.perf_counter() - t0

    def finish(self, results: dict[str, Any]) -> None:
        """The final map (the estimator's, settled by the results builder) and the results as
        bag metadata (``custom_data["slam_uav.results"]``, JSON), then the rename."""
        w, estimator = self.writer, self._estimator
        assert w is not None, "BagHook.start was not called"
        t0 = time.perf_counter()
        if estimator is not None and estimator.has_odometry:
            correction = map_from_odom(estimator)
            if correction is not None:  # perhaps aligned only as the run ended
                w.write_correction(self._last_t, correction)
            w.write_map(grid_sample(estimator, self._last_t), self._last_t)
        w.set_metadata("slam_uav.results", json.dumps(results, default=str))
        w.close()
        self.writer = None
        self.write_s += time.perf_counter() - t0

    def abort(self) -> None:
        """Drop the unfinished bag (nothing appears at :attr:`path`)."""
        if self.writer is not None:
            self.writer.abort()
            self.writer = None

    def __enter__(self) -> BagHook:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is not None or self.writer is not None:
            self.abort()  # an error, or a run that never finished: no bag


def estimate_sample(est: Estimator, stamp_t: float, gyro_rps: np.ndarray) -> EstimateSample:
    """The estimator's output for the bag at the newest scan (taken at ``stamp_t``, s):
    scan-odometry pose, height, ``map -> odom`` once aligned with the world (the map frame is
    the odometry frame before), body-frame velocity and the gyro's yaw rate."""
    odom = est.odometry_pose()
    assert odom is not None
    flight = est.flight_estimate()
    c, s = math.cos(flight.yaw_rad), math.sin(flight.yaw_rad)
    vx, vy = flight.velocity_mps
    body_v = np.array([c * vx + s * vy, -s * vx + c * vy])
    correction = map_from_odom(est)
    return EstimateSample(stamp_t, odom, est.height_m, correction, body_v, float(gyro_rps[2]))


def map_from_odom(est: Estimator) -> np.ndarray | None:
    """The pose (x, y, yaw) of the odometry frame in the world (``map``) once the estimator
    is aligned with it, else None (its map frame is then the odometry frame itself)."""
    odom = est.odometry_pose()
    if est.map_frame != "world" or odom is None:
        return None
    return se2.compose(est.current_pose(), se2.inverse(odom))


def grid_sample(est: Estimator, t: float) -> GridSample:
    """The estimator's grid for ``/map``: in ``map`` once aligned, in ``odom`` before."""
    grid = est.grid
    frame = MAP if est.map_frame == "world" else ODOM
    return GridSample(t, grid.values(), grid.origin_xy_m, grid.resolution_m, frame)
