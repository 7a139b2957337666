"""Run configuration: one pydantic section per stage, from TOML/YAML, overridden by ``--set``.

Every field has a unit in its name or description and a validated range, so a value out of
range is a user error with a one-line message (see :func:`load_config`).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, get_args, get_origin

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from slam_uav.errors import UserError
from slam_uav.limits import check_document_size


class Section(BaseModel):
    # no NaN or infinity in any value: no field means "unbounded" by inf, and a gain, rate or
    # noise of inf or NaN passes an open bound (gt=0) and wrecks the run that uses it
    model_config = ConfigDict(
        extra="forbid", validate_assignment=True, frozen=False, allow_inf_nan=False
    )


class PhysicsConfig(Section):
    rate_hz: int = Field(240, ge=60, le=2000, description="physics step rate, Hz")
    gravity_mps2: float = Field(9.81, gt=0.0, le=20.0)
    sensor_rays: Literal["mesh", "physics"] = Field(
        "mesh",
        description="where the ray-cast sensors test their rays: 'mesh' = a copy of the static "
        "world as one triangle mesh in a second client (same geometry, ~2.5x cheaper "
        "LIDAR casts), 'physics' = the physics client itself",
    )


class QuadrotorConfig(Section):
    """Rotor and airframe parameters not in the URDF (mass and inertia come from the URDF)."""

    urdf: str = Field("quadrotor.urdf", description="file name in the worlds data folder")
    thrust_coeff_n_per_rad2s2: float = Field(9.2e-6, gt=0.0, description="kf: thrust = kf * w^2")
    torque_coeff_nm_per_rad2s2: float = Field(
        1.47e-7, ge=0.0, description="km: rotor reaction torque = km * w^2"
    )
    motor_time_constant_s: float = Field(0.03, gt=0.0, le=1.0, description="first-order motor lag")
    rotor_speed_min_rads: float = Field(60.0, ge=0.0, description="idle rotor speed, rad/s")
    rotor_speed_max_rads: float = Field(1000.0, gt=0.0, description="rotor speed limit, rad/s")
    linear_drag_n_per_mps: list[float] = Field(
        default_factory=lambda: [0.25, 0.25, 0.35],
        min_length=3,
        max_length=3,
        description="body-frame linear drag coefficients (x, y, z), N/(m/s)",
    )
    angular_drag_nm_per_rads: float = Field(
        2e-4, ge=0.0, description="rotational drag, N*m/(rad/s)"
    )


class ControllerConfig(Section):
    """Cascaded gains: position -> velocity -> attitude -> body rate -> mixer."""

    pos_kp: float = Field(1.2, gt=0.0, description="position P gain, 1/s")
    vel_kp: float = Field(2.5, gt=0.0, description="velocity P gain, 1/s")
    vel_ki: float = Field(0.4, ge=0.0, description="velocity I gain, 1/s^2")
    alt_kp: float = Field(2.0, gt=0.0, description="altitude P gain, 1/s")
    vz_kp: float = Field(4.0, gt=0.0, description="vertical velocity P gain, 1/s")
    vz_ki: float = Field(2.0, ge=0.0, description="vertical velocity I gain, 1/s^2")
    att_kp: float = Field(8.0, gt=0.0, description="attitude P gain, 1/s")
    yaw_kp: float = Field(3.0, gt=0.0, description="yaw P gain, 1/s")
    rate_kp: float = Field(
        20.0, gt=0.0, description="body-rate P gain (torque = J * k * error), 1/s"
    )
    rate_ki: float = Field(
        60.0,
        ge=0.0,
        description="body-rate I gain (torque += J * ki * integral of the rate error), 1/s^2; "
        "as in PX4's rate PID, it takes away the steady attitude error a torque imbalance "
        "(a weak rotor, an off-centre mass) leaves under P alone. With att_kp 8 and rate_kp "
        "20 the attitude loop's poles go from -10 +- 7.8j to -8.6 +- 9.9j (damping 0.79 -> "
        "0.66) plus the integral's -2.8 1/s (0.36 s); 0 turns it off",
    )
    rate_integral_limit_nm: list[Annotated[float, Field(ge=0.0)]] = Field(
        default_factory=lambda: [0.3, 0.3, 0.05],
        min_length=3,
        max_length=3,
        description="bound of the rate integral's torque, body x, y, z, N*m (anti-windup): "
        "about 3x the 0.1 N*m roll/pitch imbalance of one rotor at 80 % thrust, and a "
        "small yaw share (yaw torque is ~1.6 % of thrust per metre)",
    )
    max_speed_mps: float = Field(1.0, gt=0.0, le=10.0, description="horizontal speed limit")
    max_vz_mps: float = Field(0.8, gt=0.0, le=5.0)
    max_tilt_deg: float = Field(20.0, gt=0.0, le=45.0)
    max_yaw_rate_rps: float = Field(1.5, gt=0.0, le=10.0)
    rate_hz: int = Field(120, ge=50, le=2000, description="control loop rate (divides physics)")


class LidarConfig(Section):
    """Planar scanner like the Hokuyo UTM-30LX, mounted under the body."""

    rate_hz: float = Field(40.0, gt=0.0, le=240.0)
    beams: int = Field(1081, ge=3, le=16383)
    fov_deg: float = Field(270.0, gt=0.0, le=360.0)
    range_min_m: float = Field(0.1, ge=0.0)
    range_max_m: float = Field(30.0, gt=0.0, le=200.0)
    range_noise_std_m: float = Field(0.01, ge=0.0, le=1.0)
    ray_threads: int = Field(
        0, ge=0, le=64, description="pybullet rayTestBatch numThreads (0 = all)"
    )
    latency_s: float = Field(
        0.025,
        ge=0.0,
        le=1.0,
        description="time from taking a scan to its delivery (the UTM-30LX sends a scan after "
        "its 25 ms sweep); rounded to physics steps",
    )
    ray_worker: bool = Field(
        True,
        description="cast the scans' rays in a worker process while the mission goes on "
        "(used when latency_s is at least one physics step; same results)",
    )
    first_segment_m: float = Field(
        8.0,
        ge=0.0,
        le=200.0,
        description="rays are cast to this range first and misses re-cast to range_max "
        "(identical ranges, less ray-test work); 0 casts full-length rays at once",
    )


class UwbConfig(Section):
    """Two-way ranging to wall anchors."""

    rate_hz: float = Field(10.0, gt=0.0, le=240.0, description="ranging epochs per second")
    range_noise_std_m: float = Field(0.1, ge=0.0, le=5.0, description="LOS range noise")
    nlos_bias_min_m: float = Field(0.2, ge=0.0, le=10.0)
    nlos_bias_max_m: float = Field(1.5, ge=0.0, le=20.0)
    nlos_noise_std_m: float = Field(0.3, ge=0.0, le=5.0)
    nlos_probability: float = Field(
        0.1, ge=0.0, le=1.0, description="chance a geometric LOS range suffers multipath like NLOS"
    )
    dropout_probability: float = Field(0.05, ge=0.0, le=1.0)
    max_range_m: float = Field(40.0, gt=0.0, le=500.0)


class CommsConfig(Section):
    """The radio link between vehicles (sim/radio.py), an indoor 2.4 GHz Wi-Fi link.

    A message reaches a teammate when the link budget closes: a log-distance path loss with
    ``path_loss_exponent`` plus ``wall_attenuation`` dB per wall the straight line crosses
    (the COST 231 multi-wall model) must stay within the budget that ``range_m`` spends in
    line of sight, so ``k`` walls shrink the range to ``range_m * 10 ** (-k * W / (10 n))``.
    Defaults: ITU-R P.1238's office distance power loss coefficient N = 30 (n = 3); 3-7 dB
    per light internal wall at 2.4 GHz (COST 231 final report ch. 4.7, ITU-R P.2040), 5 here;
    40 m line-of-sight indoor range (802.11n with an omni antenna in an office); 5 ms latency
    (one-hop Wi-Fi); 1 % packet loss after retries; 6 Mbit/s (802.11g's lowest OFDM rate,
    what a loaded link reliably gives).
    """

    range_m: float = Field(40.0, gt=0.0, le=10000.0, description="line-of-sight range, m")
    wall_attenuation: float = Field(
        5.0, ge=0.0, le=100.0, description="attenuation per wall crossed, dB"
    )
    path_loss_exponent: float = Field(3.0, ge=1.0, le=6.0, description="log-distance exponent")
    latency_s: float = Field(0.005, ge=0.0, le=10.0, description="delay after transmission, s")
    loss_probability: float = Field(0.01, ge=0.0, le=1.0, description="chance a message is lost")
    bandwidth_bps: float = Field(6.0e6, gt=0.0, le=1.0e10, description="air rate, bit/s")
    queue_limit_bytes: int = Field(
        1 << 20,
        ge=1,
        le=1 << 34,
        description="a message that does not fit in the send queue is dropped (tail drop)",
    )


class TeamConfig(Section):
    """What teammates tell each other over the radio (team/link.py) and when."""

    state_period_s: float = Field(
        0.2, gt=0.0, le=60.0, description="position + claimed goal + acknowledgements, s"
    )
    share_period_s: float = Field(
        0.5, gt=0.0, le=60.0, description="new keyframe scans and pose corrections, s"
    )
    correction_min_m: float = Field(
        0.02, ge=0.0, le=10.0, description="a shared keyframe that moved this far is corrected"
    )
    full_refresh_s: float = Field(
        10.0, gt=0.0, le=3600.0, description="every shared pose again (lost corrections), s"
    )
    resend_after_s: float = Field(
        2.0, gt=0.0, le=600.0, description="scans a teammate has not acknowledged: resent, s"
    )
    resend_batch: int = Field(40, ge=1, le=10000, description="scans resent at most at once")
    stale_after_s: float = Field(
        3.0, gt=0.0, le=600.0, description="a teammate not heard from this long is not shown"
    )


class SonarConfig(Section):
    rate_hz: float = Field(20.0, gt=0.0, le=240.0)
    range_min_m: float = Field(0.03, ge=0.0)
    range_max_m: float = Field(4.0, gt=0.0, le=20.0)
    range_noise_std_m: float = Field(0.005, ge=0.0, le=1.0)


class ImuConfig(Section):
    rate_hz: float = Field(120.0, ge=100.0, le=1000.0)
    accel_noise_std_mps2: float = Field(0.05, ge=0.0, le=5.0, description="white noise per sample")
    gyro_noise_std_rps: float = Field(0.003, ge=0.0, le=1.0, description="white noise per sample")
    accel_bias_rw_mps2_sqrts: float = Field(1e-3, ge=0.0, le=1.0, description="bias random walk")
    gyro_bias_rw_rps_sqrts: float = Field(1e-4, ge=0.0, le=1.0, description="bias random walk")


class MissionConfig(Section):
    cruise_altitude_m: float = Field(1.0, gt=0.3, le=2.2)
    takeoff_timeout_s: float = Field(10.0, gt=0.0)
    max_time_s: float | None = Field(
        None, gt=0.0, le=36000.0, description="sim-time limit of a run; unset: the world's limit"
    )
    time_limits_s: dict[str, float] = Field(
        default_factory=lambda: {"small": 400.0, "map1": 900.0, "map2": 1200.0},
        description="per-world sim-time limit, s (worlds not listed: default_time_limit_s)",
    )
    default_time_limit_s: float = Field(1800.0, gt=0.0, le=36000.0)
    coverage_complete: float = Field(
        0.95, gt=0.0, le=1.0, description="evaluator ends the run at this coverage of free space"
    )
    coverage_period_s: float = Field(
        2.0, gt=0.0, le=600.0, description="how often the evaluator measures coverage, sim s"
    )
    waypoint_tolerance_m: float = Field(0.25, gt=0.0, le=5.0)
    tour_speed_mps: float = Field(1.0, gt=0.0, le=5.0, description="carrot speed along the tour")

    def time_limit_for(self, world: str) -> float:
        """Sim-time limit (s) of a run in ``world``: ``max_time_s`` if set, else the world's."""
        if self.max_time_s is not None:
            return float(self.max_time_s)
        return float(self.time_limits_s.get(world, self.default_time_limit_s))


class RecordingConfig(Section):
    """What the rerun recording logs and how often (sim-time rates; big things log slowly)."""

    pose_rate_hz: float = Field(10.0, gt=0.0, le=240.0)
    lidar_rate_hz: float = Field(5.0, ge=0.0, le=240.0, description="0 disables LIDAR logging")
    uwb_rate_hz: float = Field(5.0, ge=0.0, le=240.0, description="0 disables UWB range lines")
    scalars_rate_hz: float = Field(5.0, gt=0.0, le=240.0)
    path_rate_hz: float = Field(0.5, gt=0.0, le=240.0)


class GridConfig(Section):
    """Log-odds occupancy grid (grid.py); ROS values: -1 unknown, 0..100 occupancy."""

    resolution_m: float = Field(0.05, gt=0.005, le=1.0)
    log_odds_hit: float = Field(0.85, gt=0.0, le=10.0, description="added at a beam's endpoint")
    log_odds_miss: float = Field(-0.4, lt=0.0, ge=-10.0, description="added along a beam")
    log_odds_min: float = Field(-2.0, lt=0.0, ge=-50.0, description="clamp (lower)")
    log_odds_max: float = Field(3.5, gt=0.0, le=50.0, description="clamp (upper)")
    occupied_threshold: float = Field(0.65, gt=0.5, lt=1.0, description="probability: occupied")
    free_threshold: float = Field(0.35, gt=0.0, lt=0.5, description="probability: free")
    initial_size_m: float = Field(20.0, gt=1.0, le=1000.0, description="grows as needed")
    max_update_range_m: float = Field(
        10.0,
        gt=0.0,
        le=200.0,
        description="m: beams are integrated up to this range (a longer beam clears up to here "
        "and marks nothing); a ~1 deg heading error puts a hit further out more than 3 cells "
        "off",
    )
    protect_hit_cells: bool = Field(
        False,
        description="a scan does not clear cells within one cell of its own hits (against "
        "corridor-wall erosion by grazing beams; map2 seed 1: recall 0.82 -> 0.86, precision "
        "0.91 -> 0.89, so off by default until benchmarked over seeds)",
    )
    surface_margin_m: float = Field(
        0.05,
        ge=0.0,
        le=5.0,
        description="m: a returning beam does not clear cells closer than this (perpendicular) "
        "to the surface it hit, i.e. it stops clearing margin / cos(incidence) short of its "
        "hit; covers the pose error so that grazing beams do not erase walls (0: off)",
    )
    surface_margin_per_m: float = Field(
        0.0,
        ge=0.0,
        le=0.5,
        description="m per m of range added to surface_margin_m (heading error moves far "
        "surfaces further)",
    )


class OdometryConfig(Section):
    """KISS-ICP scan odometry on levelled 2D scans (slam/odometry.py)."""

    voxel_size_m: float = Field(0.1, gt=0.01, le=2.0)
    max_range_m: float = Field(30.0, gt=0.5, le=200.0)
    min_range_m: float = Field(0.2, ge=0.0, le=10.0)
    max_points_per_voxel: int = Field(10, ge=1, le=100)
    floor_margin_m: float = Field(
        0.15, ge=0.0, le=2.0, description="points this close to the floor (from the sonar) drop"
    )
    z_band_m: float = Field(
        0.6,
        gt=0.0,
        le=5.0,
        description="levelled points further than this from the scan plane drop",
    )


class KeyframeConfig(Section):
    distance_m: float = Field(0.3, gt=0.0, le=10.0, description="new keyframe after this motion")
    angle_deg: float = Field(10.0, gt=0.0, le=180.0, description="or after this rotation")
    max_interval_s: float = Field(1.0, gt=0.0, le=60.0, description="or after this time")


class FactorGraphConfig(Section):
    """GTSAM iSAM2 pose graph: Pose2 keyframes, odometry and UWB range factors."""

    odom_sigma_xy_m: float = Field(0.02, gt=0.0, le=10.0, description="per keyframe step")
    odom_sigma_yaw_rad: float = Field(0.005, gt=0.0, le=1.0, description="per keyframe step")
    odom_sigma_per_m: float = Field(
        0.02, ge=0.0, le=1.0, description="extra xy sigma per metre of step"
    )
    range_sigma_m: float = Field(0.1, gt=0.0, le=10.0)
    robust_kernel: str = Field("cauchy", pattern="^(huber|cauchy|tukey|none)$")
    robust_k: float = Field(1.345, gt=0.0, le=100.0, description="kernel width in sigmas")
    estimate_range_bias: bool = Field(False, description="one constant bias state per anchor")
    range_bias_prior_sigma_m: float = Field(1.0, gt=0.0, le=100.0)
    relinearize_threshold: float = Field(0.1, gt=0.0, le=10.0)
    relinearize_skip: int = Field(10, ge=1, le=1000)
    relinearize_window_keyframes: int = Field(
        100,
        ge=0,
        le=1000000,
        description="keyframes older than this are not relinearised (bounds update spikes); 0 off",
    )
    prior_sigma_xy_m: float = Field(0.5, gt=0.0, le=100.0)
    prior_sigma_yaw_rad: float = Field(0.3, gt=0.0, le=10.0)


class RangeOnlyGraphConfig(FactorGraphConfig):
    """The replay's back end: the live graph defaults with per-beacon bias states on and the
    convex Huber kernel. Uncalibrated radios are estimated there (bias and scale states start
    at zero), and while they are wrong every range looks like an outlier: a redescending kernel
    (Cauchy, the live default, where the LIDAR already removes the NLOS ranges) would lock them
    out before the calibration converges."""

    estimate_range_bias: bool = Field(True, description="one constant bias state per beacon")
    robust_kernel: str = Field("huber", pattern="^(huber|cauchy|tukey|none)$")


class ReplayConfig(Section):
    """Front-end choices of the range-only replay (slam_uav/mission/replay.py); none is tuned to a
    particular dataset.

    * ``keyframe_distance_m`` 0.5: the back-end's cost grows with keyframes, the information
      does not (odometry between keyframes is integrated exactly); half a metre keeps the lever
      arms of the associated ranges well below the distance between keyframes' ranges.
      The three keyframe thresholds drive the shared
      :class:`~slam_uav.slam.odometry.KeyframeSelector` (motion measured as the straight-line
      displacement and the turn since the last keyframe, as in the live pipeline).
    * ``keyframe_angle_deg`` 10 and ``keyframe_max_interval_s`` 1: the live pipeline's
      :class:`KeyframeConfig` defaults (turns in place and stops still get keyframes, so no
      range is associated across a long gap).
    * ``estimate_range_scale`` True with prior sigma 0.1: ranging radios have a scale error
      (clock rate / propagation speed calibration) as well as an offset, so the range model is
      ``(1 + s) d + b`` per beacon. A 10 % prior admits any plausible radio calibration.
    * ``init_window_m`` 25: the start heading is chosen over the first 25 m of travel; a 15
      degree heading error then moves the window's end by ~6.5 m, far above range noise,
      while odometry drift over 25 m stays small.
    * ``init_stationary_m`` 0.3: ranges taken before the odometry has moved this far are used
      to trilaterate the start without any heading (their lever arms are below 0.3 m).
    * ``heading_hypotheses`` 12 (30 degree spacing) and ``heading_refine`` 3: every heading
      is scored by a robust trilateration along the window; the best three are solved as a
      pose graph over the window and the lowest graph cost wins.
    * ``heading_score_loss_m`` 1: the soft-L1 scale of that scoring, which sees uncalibrated
      ranges; 1 m lets a few metres of calibration error count smoothly instead of flatly.
      It only ranks hypotheses: the pose-graph solve of the best three decides.
    * ``relinearize_window`` 100 keyframes: older keyframes keep their linearisation point in
      iSAM2 (still optimised), which bounds the update time (see
      :class:`~slam_uav.slam.factor_graph.PoseGraph`); the final batch smoothing relinearises
      everything. 100 keyframes (~50 m) is far beyond where a new range moves a pose.
    * ``calibrate_range_sigma`` True: a dataset's radio noise is not known beforehand; the
      main graph uses ``max(graph.range_sigma_m, 1.4826 * MAD)`` of the window solution's
      range residuals (a robust standard deviation), so a noisy radio is not over-trusted
      against the odometry and a clean one keeps the configured sigma.
    * ``graph``: the factor graph's settings, :class:`RangeOnlyGraphConfig` (its docstring
      says why its defaults differ from the live ``slam.graph``).
    """

    keyframe_distance_m: float = Field(
        0.5, gt=0.0, le=10.0, description="new keyframe after moving this far from the last, m"
    )
    keyframe_angle_deg: float = Field(10.0, gt=0.0, le=180.0, description="or this turn, deg")
    keyframe_max_interval_s: float = Field(1.0, gt=0.0, le=60.0, description="or this time, s")
    estimate_range_scale: bool = Field(True, description="one range scale state per beacon")
    range_scale_prior_sigma: float = Field(
        0.1, gt=0.0, le=10.0, description="prior sigma of the scale error s (unitless)"
    )
    init_window_m: float = Field(
        25.0, gt=0.0, le=100000.0, description="travel over which the start heading is chosen, m"
    )
    init_stationary_m: float = Field(
        0.3, ge=0.0, le=1000.0, description="ranges before this much travel fix the start xy, m"
    )
    heading_hypotheses: int = Field(12, ge=1, le=3600, description="evenly spaced start headings")
    heading_refine: int = Field(
        3, ge=1, le=3600, description="best-scored headings solved as a window pose graph"
    )
    heading_score_loss_m: float = Field(
        1.0, gt=0.0, le=1000.0, description="soft-L1 scale of the heading scoring, m"
    )
    calibrate_range_sigma: bool = Field(
        True, description="main graph's range sigma from the window's residuals (never lower)"
    )
    relinearize_window: int | None = Field(
        100, ge=1, le=1000000, description="keyframes relinearised by iSAM2 (None: all)"
    )
    graph: RangeOnlyGraphConfig = Field(default_factory=RangeOnlyGraphConfig)

    def keyframe_config(self) -> KeyframeConfig:
        """The shared keyframe selector's thresholds (:class:`KeyframeConfig`)."""
        return KeyframeConfig(
            distance_m=self.keyframe_distance_m,
            angle_deg=self.keyframe_angle_deg,
            max_interval_s=self.keyframe_max_interval_s,
        )

    def options(self) -> dict[str, Any]:
        """The front-end choices as a mapping (the graph's settings left out)."""
        return self.model_dump(exclude={"graph"})


class LoopClosureConfig(Section):
    enabled: bool = True
    search_radius_m: float = Field(2.0, gt=0.0, le=50.0)
    min_keyframe_gap: int = Field(30, ge=1, le=100000, description="skip recent keyframes")
    max_position_sigma_m: float = Field(1.0, gt=0.0, le=100.0, description="covariance gate")
    min_fitness: float = Field(0.6, ge=0.0, le=1.0)
    max_inlier_rmse_m: float = Field(0.08, gt=0.0, le=5.0)
    max_correction_m: float = Field(0.5, gt=0.0, le=50.0, description="agreement with estimate")
    max_correspondence_m: float = Field(0.3, gt=0.0, le=10.0)
    sigma_xy_m: float = Field(0.05, gt=0.0, le=10.0)
    sigma_yaw_rad: float = Field(0.01, gt=0.0, le=1.0)
    min_interval_s: float = Field(2.0, ge=0.0, le=600.0, description="between attempts")


class RelocaliseConfig(Section):
    """Re-localisation after a long LIDAR blackout (slam/relocalise.py): when the scans come
    back after more than ``after_blackout_s`` without one, the motion filter's prediction has
    drifted on IMU + UWB for that long, so no scan is registered from it until one has been
    located in the odometry map over a search window around it (a correlative search of a
    grid of positions and headings, ICP from its best peaks, accepted only when one pose fits
    clearly best). Until then the estimate stays ``lost`` (the vehicle holds); after
    ``timeout_s`` it has failed and the failsafe lands (``relocalise_failed``)."""

    enabled: bool = Field(True, description="re-localise after a long blackout (false: never)")
    after_blackout_s: float = Field(
        5.0,
        gt=0.0,
        le=3600.0,
        description="no registered scan for longer than this (s): re-localise the next ones "
        "(map2, 3 s blackouts: the prediction is centimetres off and KISS-ICP registers the "
        "first scan from it; those runs are left as they were)",
    )
    timeout_s: float = Field(
        5.0, gt=0.0, le=600.0, description="not re-localised this long after the scans came back"
    )
    interval_s: float = Field(
        0.5, ge=0.0, le=60.0, description="between attempts (one costs ~0.1-0.5 s of CPU)"
    )
    window_sigmas: float = Field(
        3.0, gt=0.0, le=20.0, description="search window half-width, in the prediction's sigmas"
    )
    min_window_m: float = Field(0.5, gt=0.0, le=20.0, description="half-width at least, m")
    max_window_m: float = Field(2.0, gt=0.0, le=20.0, description="half-width at most, m")
    min_window_deg: float = Field(5.0, gt=0.0, le=180.0, description="heading half-width at least")
    max_window_deg: float = Field(20.0, gt=0.0, le=180.0, description="heading half-width at most")
    yaw_drift_rad_per_s: float = Field(
        0.002,
        ge=0.0,
        le=1.0,
        description="the gyro heading's 1-sigma growth per second of blackout (rad/s; the IMU's "
        "gyro bias walk of 1e-4 rad/s/sqrt(s) gives ~0.0008 after a minute: doubled, plus a "
        "margin)",
    )
    step_m: float = Field(0.1, gt=0.0, le=1.0, description="search grid step, m")
    step_deg: float = Field(1.5, gt=0.0, le=30.0, description="search grid heading step, deg")
    field_sigma_m: float = Field(
        0.1, gt=0.0, le=1.0, description="the search's likelihood field: exp(-d^2 / 2 sigma^2)"
    )
    candidates: int = Field(5, ge=1, le=50, description="search peaks refined with ICP")
    inlier_m: float = Field(
        0.1, gt=0.0, le=1.0, description="a scan point this near the map is an inlier (the score)"
    )
    min_score: float = Field(
        0.6, ge=0.0, le=1.0, description="inlier fraction the accepted pose needs at least"
    )
    ambiguity_margin: float = Field(
        0.1,
        ge=0.0,
        le=1.0,
        description="refused when another pose (0.2 m or 3 deg away) scores within this of the "
        "best (a corridor, a symmetric room)",
    )
    max_correspondence_m: float = Field(0.3, gt=0.0, le=10.0, description="the ICP's")
    max_inlier_rmse_m: float = Field(0.05, gt=0.0, le=5.0, description="the ICP's gate")


class SlamConfig(Section):
    enabled: bool = Field(True, description="run the estimator live in a mission")
    odometry: OdometryConfig = Field(default_factory=OdometryConfig)
    keyframes: KeyframeConfig = Field(default_factory=KeyframeConfig)
    graph: FactorGraphConfig = Field(default_factory=FactorGraphConfig)
    loop_closure: LoopClosureConfig = Field(default_factory=LoopClosureConfig)
    relocalise: RelocaliseConfig = Field(default_factory=RelocaliseConfig)
    rebuild_threshold_m: float = Field(
        0.1, gt=0.0, le=10.0, description="rebuild the grid when a correction moves keyframes more"
    )
    final_rebuild_threshold_m: float = Field(
        0.0,
        ge=0.0,
        le=10.0,
        description="at the end of a run, rebuild the grid from the keyframe scans at the final "
        "estimates when a keyframe moved more than this (m) from its integration pose (0: on "
        "any move; the online poses are centimetres worse than the smoothed ones)",
    )
    grid_log_rate_hz: float = Field(0.5, ge=0.0, le=50.0, description="occupancy grid recording")
    range_gate_sigmas: float = Field(
        3.0,
        ge=0.0,
        le=100.0,
        description="drop ranges this many combined sigmas from the prediction (0: keep all)",
    )
    # The bound of the live estimator's graph (slam/graph_window.py; the replay smooths its
    # whole graph offline). 200 keyframes are about 80 s of flight (2.5 keyframes/s): UWB
    # ranges pin the position within seconds, so a keyframe that old no longer moves when
    # newer evidence comes (the archived pose is final), and a loop closure inside the window
    # re-eliminates at most 300 keyframes. Retiring 100 at a
    # time puts the retirement step (a batch step over the window) on one update in 100,
    # beyond the p95, and no mission under 300 keyframes (about two minutes) ever retires one.
    graph_window_keyframes: int = Field(
        200,
        ge=0,
        le=1000000,
        description="keyframes iSAM2 keeps once the graph outgrows the bound; 0: unbounded",
    )
    graph_retire_batch_keyframes: int = Field(
        100, ge=1, le=1000000, description="keyframes retired at a time beyond the window"
    )
    # Retired keyframes keep their scans (for the grid's rebuild and loop closures) only
    # where the map has none yet: a revisit adds no scan, so the stored scans grow with the
    # area flown, not the mission's length. 1 m and 60 degrees: the LIDAR sees 30 m over 270
    # degrees, so a scan 1 m and less than 60 degrees from a kept one adds little to the map.
    map_keyframe_spacing_m: float = Field(
        1.0, ge=0.0, le=100.0, description="a retired keyframe this near a map keyframe..."
    )
    map_keyframe_angle_deg: float = Field(
        60.0, ge=0.0, le=180.0, description="...and turned less than this drops its scan"
    )
    grid_every_n_scans: int = Field(
        4, ge=1, le=1000, description="integrate every n-th scan (keyframe scans always)"
    )
    blackout_aid_after_s: float = Field(
        0.1,
        ge=0.0,
        le=60.0,
        description="no scan for this long (s; 4 scan periods at 40 Hz, the health monitor's "
        "lidar_stale_s): the rotor-drag velocity and UWB fixes correct the motion filter "
        "(slam/drag_velocity.py, slam/uwb_aid.py; 0: never)",
    )
    blackout_accel_sigma_mps2: float = Field(
        1.0,
        gt=0.0,
        le=100.0,
        description="the motion filter's acceleration noise while no scans come (m/s^2): "
        "a multirotor's accelerometer reads thrust, so a levelling error of the attitude "
        "filter hides the acceleration it causes (1.6 deg measured on map2: 0.27 m/s^2 "
        "unseen); this lets the UWB fixes correct the dead reckoning",
    )
    drag_velocity_sigma_mps: float = Field(
        0.5,
        gt=0.0,
        le=100.0,
        description="1-sigma of one IMU sample's rotor-drag velocity (slam/drag_velocity.py), "
        "m/s, used while no scans come: the accelerometer's noise (0.05 m/s^2) times "
        "m / c (~5 s) is 0.25 m/s; doubled for unmodelled rotor and wind effects",
    )


class SafetyConfig(Section):
    """Shared safety layer (nav/safety.py): limits the speed toward nearby LIDAR returns."""

    enabled: bool = True
    clearance_m: float = Field(
        0.45, gt=0.0, le=5.0, description="no approach closer than this to a return (body centre)"
    )
    slow_zone_m: float = Field(
        1.0, gt=0.0, le=10.0, description="approach speed ramps from 0 at clearance to full here"
    )
    map_radius_m: float = Field(
        1.5, ge=0.0, le=10.0, description="occupied map cells this near also count (blind zone)"
    )
    push_speed_mps: float = Field(
        0.5,
        ge=0.0,
        le=3.0,
        description="inside the clearance, the speed away from a return at push_depth_m in "
        "(a gust that carries the vehicle in is flown back out; 0: only the slow zone's gentle "
        "slope, the layer before issue 18's wind runs)",
    )
    push_depth_m: float = Field(
        0.1, gt=0.0, le=1.0, description="depth inside the clearance of the full push_speed_mps"
    )
    team_margin_m: float = Field(
        0.45,
        ge=0.0,
        le=5.0,
        description="a teammate is a disc this wide around its reported position (airframe "
        "radius 0.32 m + its report's age at cruise speed); the clearance applies outside it",
    )
    team_yield_margin_m: float = Field(
        0.9,
        ge=0.0,
        le=5.0,
        description="the disc of a teammate with a lower id (priority by id): the vehicle of "
        "the higher id backs off first where two meet, e.g. in a doorway",
    )


class WallConfig(Section):
    """Right-hand wall following (nav/wall_follow.py), the paper's Algorithm 1."""

    side: str = Field("right", pattern="^(right|left)$", description="wall kept on this side")
    wall_distance_m: float = Field(1.0, gt=0.3, le=5.0, description="held distance to the wall")
    front_distance_m: float = Field(
        1.2, gt=0.3, le=5.0, description="a wall sensed this near ahead makes a 90 deg turn"
    )
    lost_distance_m: float = Field(
        2.2, gt=0.5, le=10.0, description="side wall farther than this: an outer corner"
    )
    speed_mps: float = Field(0.6, gt=0.0, le=3.0, description="forward speed along a wall")
    distance_gain: float = Field(0.8, ge=0.0, le=10.0, description="rad/s per m of distance error")
    angle_gain: float = Field(1.5, ge=0.0, le=10.0, description="yaw rate per rad of wall angle")
    yaw_gain: float = Field(1.5, gt=0.0, le=10.0, description="P gain of 90-degree turns, 1/s")
    max_yaw_rate_rps: float = Field(0.8, gt=0.0, le=5.0)
    corner_advance_m: float = Field(
        0.35, ge=0.0, le=5.0, description="flown on past a wall's end before turning round it"
    )
    lateral_gain: float = Field(
        0.5, ge=0.0, le=5.0, description="sideways speed per m of distance error, 1/s (added)"
    )
    circuit_return_m: float = Field(
        1.0, gt=0.0, le=10.0, description="back this near the first wall contact: circuit closed"
    )
    circuit_min_path_m: float = Field(
        20.0, gt=0.0, le=1000.0, description="path flown before a circuit can close"
    )
    island_escapes: int = Field(
        3,
        ge=0,
        le=100,
        description="circuits closed round an island (the wall side inside the loop) after "
        "which the follower turns away and seeks a new wall; 0: the pure rule, any closed "
        "circuit ends the run",
    )


class ExploreConfig(Section):
    """Opening-based exploration (nav/explore.py), the paper's Eqs. 1-5."""

    ratio_threshold: float = Field(
        1.5, gt=1.0, le=100.0, description="consecutive-range ratio that marks an opening (Eq. 1)"
    )
    target_offset_deg: float = Field(10.0, ge=0.0, le=45.0, description="target beyond the corner")
    k0_mps: float = Field(0.1, ge=0.0, le=3.0, description="Eq. 4 constant speed K0")
    kp: float = Field(0.3, ge=0.0, le=3.0, description="Eq. 4 gain Kp, m^(2/3)/s")
    avoid_gain: float = Field(
        0.4, ge=0.0, le=10.0, description="Eq. 5 K: m^2/s, summed over beams, divided by beams"
    )
    avoid_radius_m: float = Field(
        1.5, gt=0.0, le=30.0, description="only returns nearer than this push (Eq. 5)"
    )
    max_speed_mps: float = Field(0.8, gt=0.0, le=3.0)
    station_tolerance_m: float = Field(0.35, gt=0.0, le=5.0, description="target reached")
    min_corner_distance_m: float = Field(
        1.0, gt=0.0, le=30.0, description="openings nearer than this are ignored"
    )
    stall_timeout_s: float = Field(
        20.0, gt=0.0, le=600.0, description="a target not reached in this time is given up"
    )
    escape_distance_m: float = Field(
        3.0, gt=0.0, le=30.0, description="flight toward open space from a station without openings"
    )
    max_empty_stations: int = Field(
        3, ge=1, le=100, description="stations in a row without an opening end the run"
    )
    yaw_gain: float = Field(1.5, gt=0.0, le=10.0)
    max_yaw_rate_rps: float = Field(0.8, gt=0.0, le=5.0)


class TargetConfig(Section):
    """Target-based frontier exploration (nav/target.py), the paper's Algorithms 2-4."""

    planning_resolution_m: float = Field(
        0.1, gt=0.01, le=1.0, description="A* / frontier lattice (a multiple of the grid's)"
    )
    clearance_m: float = Field(
        0.36,
        gt=0.0,
        le=5.0,
        description="drone radius (0.32 m) + margin, from occupied cells; the lattice's "
        "clearance is a lower bound (up to 0.06 m short), so 1.2 m doorways mapped ~0.1 m "
        "narrow stay open",
    )
    min_frontier_cells: int = Field(
        6, ge=1, le=10000, description="frontier clusters (lattice cells) smaller are noise"
    )
    min_unknown_area_m2: float = Field(
        0.1, ge=0.0, le=100.0, description="unknown regions smaller than this are holes, not space"
    )
    visit_radius_m: float = Field(
        1.0, gt=0.0, le=10.0, description="candidates this near a visited destination are done"
    )
    reach_tolerance_m: float = Field(0.3, gt=0.0, le=5.0)
    speed_mps: float = Field(0.8, gt=0.0, le=3.0)
    lookahead_m: float = Field(0.8, gt=0.0, le=10.0, description="carrot distance along the path")
    turn_in_place_rad: float = Field(
        1.0, gt=0.0, le=3.2, description="heading error above which it turns before moving"
    )
    stall_timeout_s: float = Field(
        12.0, gt=0.0, le=600.0, description="no progress for this long: blacklist the target"
    )
    min_progress_m: float = Field(0.3, gt=0.0, le=10.0)
    check_period_s: float = Field(
        1.0, gt=0.0, le=60.0, description="re-check the path and the goal against the map"
    )
    drop_explored_goals: bool = Field(
        True, description="give up a goal once the map no longer shows unknown space next to it"
    )
    yaw_gain: float = Field(1.5, gt=0.0, le=10.0)
    max_yaw_rate_rps: float = Field(1.0, gt=0.0, le=5.0)
    explored_rule: Literal["checked", "paper"] = Field(
        "checked",
        description="when an empty destination list means explored: 'checked' = only once "
        "the map can support it (a full turn, leftover frontier looked at, map frame "
        "aligned; nav/verdict.py), 'paper' = at once, as Algorithm 2 reads",
    )
    team_claim_radius_m: float = Field(
        5.0,
        gt=0.0,
        le=50.0,
        description="teams: a candidate's utility falls linearly to 0 at a teammate's claimed "
        "goal within this distance (Burgard et al. 2005)",
    )
    team_utility_m: float = Field(
        15.0,
        ge=0.0,
        le=200.0,
        description="teams: a full utility is worth this many metres of travel in the "
        "choice of the next destination (0: no coordination)",
    )


class NavConfig(Section):
    """The safety layer's and the built-in planners' sections; a planner plugin's section
    ``nav.<its name>`` is held here as given (a mapping) and validated against the planner's
    own ``config_type`` once the mission resolves the planner (:meth:`section`; unknown keys
    and bad values are user errors then, and a section naming no known planner is one too:
    :func:`slam_uav.nav.registry.check_sections`)."""

    model_config = ConfigDict(extra="allow", validate_assignment=True, frozen=False)

    safety: SafetyConfig = Field(default_factory=SafetyConfig)
    wall: WallConfig = Field(default_factory=WallConfig)
    explore: ExploreConfig = Field(default_factory=ExploreConfig)
    target: TargetConfig = Field(default_factory=TargetConfig)

    def plugin_sections(self) -> list[str]:
        """Names of the sections given for planners that are not built in."""
        return list(self.model_extra or {})

    def section(self, name: str, config_type: type[Section]) -> Section:
        """The planner ``name``'s section as a ``config_type``: a built-in's field, or the
        plugin section ``nav.<name>`` validated (its defaults when none was given)."""
        if name in type(self).model_fields:
            value = getattr(self, name)
            if not isinstance(value, config_type):
                raise UserError(
                    f"config section 'nav.{name}' is the built-in {type(value).__name__}, "
                    f"not {config_type.__name__}: give the planner another name"
                )
            return value
        raw = (self.model_extra or {}).get(name, {})
        if not isinstance(raw, dict):
            raise UserError(f"config key 'nav.{name}' is a section; set one of its fields")
        try:
            return config_type.model_validate(raw)
        except ValidationError as exc:
            raise UserError(validation_message(exc, f"nav.{name}")) from None


class HealthConfig(Section):
    """The estimator's health monitor (:mod:`slam_uav.slam.health`) and the failsafes it
    triggers (:mod:`slam_uav.mission.vehicle`). Times in sim seconds."""

    enabled: bool = Field(True, description="monitor and failsafes (false: neither)")
    imu_lost_s: float = Field(0.2, gt=0.0, le=60.0, description="no IMU for this: lost")
    lidar_stale_s: float = Field(
        0.1, gt=0.0, le=60.0, description="no scan (4 periods at 40 Hz): degraded"
    )
    lidar_lost_s: float = Field(
        0.15,
        gt=0.0,
        le=60.0,
        description="no scan for this: lost (hold at once: a healthy scan is at most 0.05 s "
        "old; every 0.15 s flown on at cruise speed is 0.15 m more to brake from: map2, a "
        "3 s blackout at 40 s, starts 0-3: the hold's largest displacement 0.25-0.44 m with "
        "0.3 s)",
    )
    uwb_stale_s: float = Field(
        1.0, gt=0.0, le=600.0, description="aligned, no UWB epoch with ranges: degraded"
    )
    sonar_stale_s: float = Field(0.5, gt=0.0, le=60.0, description="no sonar: degraded")
    min_return_fraction: float = Field(
        0.5, ge=0.0, le=1.0, description="fewer beams returning than this: degraded"
    )
    nis_window: int = Field(20, ge=3, le=1000, description="accepted ranges in the NIS mean")
    max_nis: float = Field(
        150.0,
        gt=0.0,
        le=1e6,
        description="median NIS above this (range sigmas squared): degraded; healthy map2 "
        "runs reach 104 (NLOS-biased accepted ranges), a 1.2 m bias gives 150",
    )
    degraded_position_std_m: float = Field(0.5, gt=0.0, le=100.0)
    lost_position_std_m: float = Field(2.0, gt=0.0, le=100.0)
    recover_s: float = Field(1.0, ge=0.0, le=60.0, description="better state held this long")
    degraded_speed_scale: float = Field(
        0.5, gt=0.0, le=1.0, description="degraded: planner commands scaled by this"
    )
    land_after_lost_s: float = Field(
        10.0, gt=0.0, le=600.0, description="lost this long while holding: land"
    )
    landed_altitude_m: float = Field(0.15, gt=0.0, le=1.0, description="landing ends here")


FAULT_WINDOW_FIELDS = ("kind", "t_s", "duration_s", "t_end_s")
"""The fields every fault has; the others are its kind's arguments."""


class FaultEvent(Section):
    """A timed fault (sim/faults.py): in effect from ``t_s`` (sim time, s) to ``t_end_s`` or
    for ``duration_s`` (at most one of the two; neither: until the run ends), i.e. on the
    physics steps that start, and for the sensor messages delivered, at ``t_s <= t < end``.
    ``POSITIONAL`` names the fields ``--fault KIND@T:A,B`` fills in order (:func:`parse_fault`).
    """

    POSITIONAL: ClassVar[tuple[str, ...]] = ("duration_s",)
    kind: str
    t_s: float = Field(0.0, ge=0.0, le=36000.0, description="start, sim time s")
    duration_s: float | None = Field(None, gt=0.0, le=36000.0, description="length, s")
    t_end_s: float | None = Field(None, gt=0.0, le=72000.0, description="end, sim time s")

    @model_validator(mode="after")
    def _one_end(self) -> FaultEvent:
        if self.duration_s is not None and self.t_end_s is not None:
            raise ValueError("give duration_s or t_end_s, not both")
        if self.t_end_s is not None and self.t_end_s <= self.t_s:
            raise ValueError(f"t_end_s ({self.t_end_s}) must be after t_s ({self.t_s})")
        return self

    @property
    def end_s(self) -> float:
        """When the fault stops, sim s (``inf``: it lasts to the end of the run)."""
        if self.t_end_s is not None:
            return float(self.t_end_s)
        if self.duration_s is None:
            return math.inf
        return round(self.t_s + self.duration_s, 9)  # 0.8 + 0.4 ends at 1.2, not 1.2 + 2e-16

    def args(self) -> dict[str, Any]:
        """The kind's own arguments (everything but the kind and the window)."""
        return self.model_dump(exclude=set(FAULT_WINDOW_FIELDS))


class OnboardFault(FaultEvent):
    """A fault of one vehicle's own hardware: ``vehicle`` (None: every vehicle of the run)."""

    vehicle: int | None = Field(None, ge=0, le=63, description="vehicle index; None: all")


class AnchorOutageFault(FaultEvent):
    """Anchors that give no ranges in the window: ``anchor_ids``, or a ``fraction`` of the
    world's anchors chosen from the fault's own random stream (``round(fraction * n)``
    anchors; neither given: half of them)."""

    POSITIONAL: ClassVar[tuple[str, ...]] = ("fraction", "duration_s")
    kind: Literal["anchor_outage"] = "anchor_outage"
    fraction: float | None = Field(None, gt=0.0, le=1.0, description="share of the anchors")
    anchor_ids: list[int] | None = Field(None, min_length=1, description="anchors that fail")

    @model_validator(mode="after")
    def _which(self) -> AnchorOutageFault:
        if self.fraction is not None and self.anchor_ids is not None:
            raise ValueError("give fraction or anchor_ids, not both")
        return self


class UwbMultipathBurstFault(OnboardFault):
    """Ranges read long: every range gets ``bias_m`` more, and with ``outlier_probability``
    an NLOS-like outlier ``U(outlier_bias_min_m, outlier_bias_max_m)`` on top (``los``
    false)."""

    POSITIONAL: ClassVar[tuple[str, ...]] = ("duration_s", "bias_m", "outlier_probability")
    kind: Literal["uwb_multipath_burst"] = "uwb_multipath_burst"
    bias_m: float = Field(0.3, ge=0.0, le=20.0, description="added to every range, m")
    outlier_probability: float = Field(0.3, ge=0.0, le=1.0, description="chance per range")
    outlier_bias_min_m: float = Field(0.5, ge=0.0, le=50.0, description="outlier excess, m")
    outlier_bias_max_m: float = Field(3.0, ge=0.0, le=50.0, description="outlier excess, m")

    @model_validator(mode="after")
    def _bounds(self) -> UwbMultipathBurstFault:
        if self.outlier_bias_min_m > self.outlier_bias_max_m:
            raise ValueError("outlier_bias_min_m exceeds outlier_bias_max_m")
        return self


class LidarBlackoutFault(OnboardFault):
    """The scanner delivers no scans (the driver sends no messages)."""

    kind: Literal["lidar_blackout"] = "lidar_blackout"


class LidarDegradedFault(OnboardFault):
    """Each beam is dropped (no return, ``inf``) with ``drop_fraction``, and with
    ``spurious_fraction`` gets a spurious short return ``U(range_min, spurious_max_m)`` in
    front of what it sees (glass, dust: the first echo wins)."""

    POSITIONAL: ClassVar[tuple[str, ...]] = ("duration_s", "drop_fraction", "spurious_fraction")
    kind: Literal["lidar_degraded"] = "lidar_degraded"
    drop_fraction: float = Field(0.3, ge=0.0, le=1.0, description="chance a beam is dropped")
    spurious_fraction: float = Field(0.02, ge=0.0, le=1.0, description="chance of a glint")
    spurious_max_m: float = Field(1.5, gt=0.0, le=200.0, description="glints are nearer, m")


class ImuBiasStepFault(OnboardFault):
    """Constant biases added to the IMU's readings (body frame FLU): ``gyro_bias_rps`` to the
    angular rate, ``accel_bias_mps2`` to the specific force (defaults: a MEMS turn-on bias,
    about 1 deg/s and 0.1-0.2 m/s^2)."""

    POSITIONAL: ClassVar[tuple[str, ...]] = ("gyro_bias_rps", "accel_bias_mps2", "duration_s")
    kind: Literal["imu_bias_step"] = "imu_bias_step"
    gyro_bias_rps: list[float] = Field(
        default_factory=lambda: [0.01, 0.01, 0.02], min_length=3, max_length=3
    )
    accel_bias_mps2: list[float] = Field(
        default_factory=lambda: [0.1, 0.1, 0.2], min_length=3, max_length=3
    )


class SonarDropoutFault(OnboardFault):
    """The altimeter fails: ``mode`` ``no_echo`` reads ``inf`` (nothing heard), ``silent``
    sends no readings."""

    kind: Literal["sonar_dropout"] = "sonar_dropout"
    mode: Literal["no_echo", "silent"] = "no_echo"


class MotorDegradationFault(OnboardFault):
    """Rotor ``rotor`` (0 front-left, 1 front-right, 2 rear-right, 3 rear-left) loses a
    ``fraction`` of its thrust constant: ``thrust = (1 - fraction) kf w^2`` (its reaction
    torque ``km w^2`` is unchanged)."""

    POSITIONAL: ClassVar[tuple[str, ...]] = ("fraction", "rotor", "duration_s")
    kind: Literal["motor_degradation"] = "motor_degradation"
    fraction: float = Field(0.2, ge=0.0, le=1.0, description="thrust lost, share of kf")
    rotor: int = Field(0, ge=0, le=3, description="rotor index")


class WindFault(OnboardFault):
    """Moving air, world frame: steady ``velocity_mps`` (x, y, z), or ``speed_mps`` toward
    ``direction_deg`` (counter-clockwise from +x, horizontal), plus horizontal gusts: a
    first-order Gauss-Markov process per axis with stationary std ``gust_std_mps`` and time
    constant ``gust_tau_s``. It acts through the airframe's drag: ``F = -R diag(c) R^T
    (v - v_wind)``."""

    POSITIONAL: ClassVar[tuple[str, ...]] = (
        "speed_mps", "direction_deg", "gust_std_mps", "gust_tau_s", "duration_s",
    )  # fmt: skip
    kind: Literal["wind"] = "wind"
    speed_mps: float = Field(1.0, ge=0.0, le=50.0, description="steady horizontal speed")
    direction_deg: float = Field(0.0, ge=-360.0, le=360.0, description="toward, from +x, CCW")
    velocity_mps: list[float] | None = Field(
        None, min_length=3, max_length=3, description="steady wind vector (replaces speed)"
    )
    gust_std_mps: float = Field(0.0, ge=0.0, le=20.0, description="gust std per axis, m/s")
    gust_tau_s: float = Field(2.0, gt=0.0, le=600.0, description="gust time constant, s")

    def steady_mps(self) -> list[float]:
        """The steady wind vector, world frame, m/s."""
        if self.velocity_mps is not None:
            return [float(v) for v in self.velocity_mps]
        a = math.radians(self.direction_deg)
        return [self.speed_mps * math.cos(a), self.speed_mps * math.sin(a), 0.0]


class CommsLossFault(FaultEvent):
    """Teams: the radio delivers nothing (messages that would leave the air or arrive in
    the window are dropped)."""

    kind: Literal["comms_loss"] = "comms_loss"


Fault = Annotated[
    AnchorOutageFault
    | UwbMultipathBurstFault
    | LidarBlackoutFault
    | LidarDegradedFault
    | ImuBiasStepFault
    | SonarDropoutFault
    | MotorDegradationFault
    | WindFault
    | CommsLossFault,
    Field(discriminator="kind"),
]
FAULT_KINDS: dict[str, type[FaultEvent]] = {
    cls.model_fields["kind"].annotation.__args__[0]: cls  # type: ignore[union-attr]
    for cls in get_args(get_args(Fault)[0])
}
"""Fault kind -> its model."""


class ScanFilterConfig(Section):
    """What every scan goes through on board before the estimator and the planner see it
    (slam/scan_filter.py: remove_speckle)."""

    speckle_filter: bool = Field(
        True,
        description="drop returns that no neighbouring beam backs (spurious echoes from glass "
        "or dust: lone short returns that map phantom obstacles and stop the safety layer)",
    )
    window: int = Field(
        2,
        ge=1,
        le=20,
        description="beams on each side that may back a return; 2 keeps a surface's returns "
        "when one neighbour in between was dropped",
    )
    max_difference_m: float = Field(
        0.05, ge=0.0, le=5.0, description="a neighbour backs a return this near in range, m"
    )
    max_difference_per_m: float = Field(
        0.03,
        ge=0.0,
        le=1.0,
        description="plus this share of the range: neighbours 0.25 deg apart on a wall seen "
        "at 80 deg incidence differ by 2.5 % of the range (5 m: 0.12 m of 0.2 m allowed)",
    )


class Config(Section):
    seed: int = Field(0, ge=0, le=2**32 - 1)
    physics: PhysicsConfig = Field(default_factory=PhysicsConfig)
    quadrotor: QuadrotorConfig = Field(default_factory=QuadrotorConfig)
    controller: ControllerConfig = Field(default_factory=ControllerConfig)
    lidar: LidarConfig = Field(default_factory=LidarConfig)
    scan_filter: ScanFilterConfig = Field(default_factory=ScanFilterConfig)
    uwb: UwbConfig = Field(default_factory=UwbConfig)
    comms: CommsConfig = Field(default_factory=CommsConfig)
    team: TeamConfig = Field(default_factory=TeamConfig)
    sonar: SonarConfig = Field(default_factory=SonarConfig)
    imu: ImuConfig = Field(default_factory=ImuConfig)
    mission: MissionConfig = Field(default_factory=MissionConfig)
    recording: RecordingConfig = Field(default_factory=RecordingConfig)
    grid: GridConfig = Field(default_factory=GridConfig)
    slam: SlamConfig = Field(default_factory=SlamConfig)
    nav: NavConfig = Field(default_factory=NavConfig)
    replay: ReplayConfig = Field(default_factory=ReplayConfig)
    health: HealthConfig = Field(default_factory=HealthConfig)
    faults: list[Fault] = Field(
        default_factory=list, description="timed faults (sim/faults.py); none: a clean run"
    )


def _read_file(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text()
    except OSError as exc:
        raise UserError(f"cannot read config file {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise UserError(f"config file {path} is not a text file (UTF-8)") from None
    try:
        if path.suffix.lower() == ".toml":
            data = tomllib.loads(text)
        elif path.suffix.lower() in (".yaml", ".yml"):
            data = yaml.safe_load(text) or {}
        else:
            raise UserError(f"config file {path} must end in .toml, .yaml or .yml")
    except (tomllib.TOMLDecodeError, yaml.YAMLError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(f"config file {path} is not valid: {first}") from None
    except RecursionError:  # both parsers recurse once per nesting level
        raise UserError(f"config file {path} is not valid: it nests too deeply") from None
    if not isinstance(data, dict):
        raise UserError(f"config file {path} must hold a mapping of sections")
    check_document_size(data, f"config file {path}")  # YAML aliases, before validation
    return data


def _set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node: Any = Config()
    target = data
    for i, part in enumerate(parts):
        fields = type(node).model_fields if isinstance(node, BaseModel) else {}
        if part not in fields:
            open_section = isinstance(node, BaseModel) and node.model_config.get("extra") == "allow"
            if not open_section or i == len(parts) - 1:
                raise UserError(f"unknown config key '{key}'")
            # a planner plugin's section (nav.NAME.key): kept as given, validated once the
            # planner is known (NavConfig.section)
            for j, sub in enumerate(parts[i:-1], start=i):
                target = target.setdefault(sub, {})
                if not isinstance(target, dict):
                    raise UserError(f"config key '{'.'.join(parts[: j + 1])}' must be a section")
            target[parts[-1]] = value
            return
        node = getattr(node, part)
        if i == len(parts) - 1:
            if isinstance(node, BaseModel):
                raise UserError(f"config key '{key}' is a section; set one of its fields")
            target[part] = value
        else:
            if not isinstance(node, BaseModel):
                raise UserError(f"unknown config key '{key}'")
            target = target.setdefault(part, {})
            if not isinstance(target, dict):
                raise UserError(f"config key '{'.'.join(parts[: i + 1])}' must be a section")


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``a.b=value``; the value is parsed as YAML (numbers, bools, lists)."""
    key, sep, raw = text.partition("=")
    if not sep or not key.strip():
        raise UserError(f"--set expects key=value, got '{text}'")
    try:
        value = yaml.safe_load(raw) if raw.strip() else raw
    except (yaml.YAMLError, RecursionError):
        value = raw
    check_document_size(value, f"--set {key.strip()}")  # a recursive alias: &a [*a]
    return key.strip(), value


def load_config(
    path: Path | None = None,
    overrides: list[str] | tuple[str, ...] = (),
    faults: list[str] | tuple[str, ...] = (),
) -> Config:
    """Build a :class:`Config` from an optional file, ``key=value`` overrides and ``--fault``
    strings (:func:`parse_fault`, appended to the file's ``faults``).

    Raises :class:`UserError` with one line naming the bad key or value.
    """
    data: dict[str, Any] = _read_file(path) if path is not None else {}
    for key in data:
        if key not in Config.model_fields:
            raise UserError(f"unknown config key '{key}' in {path}")
    for text in overrides:
        key, value = parse_override(text)
        _set_dotted(data, key, value)
    events = [parse_fault(text) for text in faults]
    try:
        cfg = Config.model_validate(data)
    except ValidationError as exc:
        raise UserError(validation_message(exc)) from None
    if events:
        cfg.faults = [*cfg.faults, *events]
    return cfg


def parse_fault(text: str) -> FaultEvent:
    """``KIND@T[:ARGS]`` as a fault event: start ``T`` (sim s); ``ARGS`` comma-separated, each
    a value for the kind's next positional field (``FaultEvent.POSITIONAL``) or
    ``field=value``; a list field takes ``a/b/c``. E.g. ``lidar_blackout@40:3`` (3 s from
    40 s), ``anchor_outage@60:0.5`` (half the anchors), ``wind@0:1.0,gust_std_mps=0.3``.
    Bad syntax or values: one-line :class:`UserError`."""
    head, _, args = text.partition(":")
    kind, at, start = (part.strip() for part in head.partition("@"))
    cls = FAULT_KINDS.get(kind)
    if cls is None or not at:
        why = f"unknown fault kind '{kind}'" if cls is None else "no start time"
        raise UserError(
            f"--fault '{text}': {why}; expected KIND@T[:ARGS] with KIND one of "
            f"{', '.join(FAULT_KINDS)}, e.g. lidar_blackout@40:3"
        )
    data: dict[str, Any] = {"kind": kind, "t_s": start}
    positional = list(cls.POSITIONAL)
    for item in filter(None, (a.strip() for a in args.split(","))):
        name, eq, value = (part.strip() for part in item.partition("="))
        if not eq and not positional:
            raise UserError(f"--fault '{text}': too many values for {kind}")
        key, raw = (name, value) if eq else (positional.pop(0), name)
        if key in FAULT_WINDOW_FIELDS[:2] or key not in cls.model_fields or key in data:
            taken = key in data and key in cls.model_fields
            raise UserError(f"--fault '{text}': {'repeated' if taken else 'unknown'} field '{key}'")
        data[key] = raw.split("/") if _is_list_field(cls, key) else raw
    try:
        return cls.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        raise UserError(f"--fault '{text}': {where + ': ' if where else ''}{err['msg']}") from None


def _is_list_field(cls: type[BaseModel], key: str) -> bool:
    ann = cls.model_fields[key].annotation
    return any(get_origin(a) is list for a in (ann, *get_args(ann)))


def validation_message(exc: ValidationError, prefix: str = "") -> str:
    """One line naming the first bad key or value of ``exc`` (keys under ``prefix``)."""
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in ([prefix] if prefix else []) + list(err["loc"]))
    if err["type"] == "extra_forbidden":
        return f"unknown config key '{loc}'"
    return f"config value {loc}: {err['msg']}"
