"""The live estimator: sensor messages in, pose estimate and occupancy grid out.

:class:`Estimator` composes parts that each have one job, and routes the messages between them
(times are sim seconds, frames REP-103, poses ``(x, y, yaw)``):

* front end (:mod:`~slam_uav.slam.front_end`): IMU, sonar and LIDAR -> levelled scans, the
  height, KISS-ICP odometry, keyframes, and the IMU-driven motion filter the flight
  controller reads (:meth:`Estimator.flight_estimate`); late scans are processed with the
  state of their own time. A UWB epoch newer than the odometry waits for the scan of its time.
  After a long LIDAR blackout the front end locates a scan in its map before any is
  registered again (:mod:`~slam_uav.slam.relocalise`; :meth:`Estimator.relocalisations`).
* range association (:mod:`~slam_uav.slam.range_association`): UWB ranges buffered until the
  keyframe after them exists, then checked (NLOS, one innovation gate) and attached to the
  keyframe nearest in time with a lever arm for the motion since it.
* world alignment (:mod:`~slam_uav.slam.alignment`): before the graph exists the estimator
  flies on odometry and the ranges are buffered; once it has moved far enough the
  world-from-odometry transform is solved from them, never from ground truth, and the
  keyframes flown so far seed the graph.
* back end (:class:`~slam_uav.slam.factor_graph.PoseGraph`): after each keyframe an iSAM2
  update, and a rate-limited loop-closure attempt (:mod:`~slam_uav.slam.loop_closer`).
* mapping (:class:`~slam_uav.slam.mapping.MapBuilder`, the keyframe scans in a
  :class:`~slam_uav.slam.loop_closure.ScanStore`): scans integrated at the estimate, the grid
  rebuilt when the correction moved past keyframes.

The *map frame* is what planning and control work in: the odometry frame until the alignment
is solved, the world frame after (``map_frame_version`` goes 0 -> 1 and
``map_from_previous_frame`` says how to carry points across). The grid is mapped in the map
frame all along and rebuilt in the world frame at the switch, so a planner can explore from
take-off on.

Callers use the public outputs only (:meth:`~Estimator.trajectory`, :attr:`~Estimator.grid`,
:meth:`~Estimator.flight_estimate`, ...), never the parts. The estimator never reads the
``los`` flag of a range (that is the simulator's secret).
"""

from __future__ import annotations

import math
import time
from array import array
from dataclasses import dataclass

import numpy as np

from slam_uav.config import Config
from slam_uav.slam import se2
from slam_uav.slam.alignment import (
    FINAL_MAX_YAW_SIGMA_RAD,
    INIT_MAX_DISTANCE_M,
    WorldAlignment,
    fit_sigmas,
    horizontal_sigma,
    prior_sigmas,
)
from slam_uav.slam.factor_graph import GraphSize, PoseGraph
from slam_uav.slam.front_end import FrontEnd, PoseTrack, ScanStep
from slam_uav.slam.health import HealthInputs, nis_of
from slam_uav.slam.initializer import InitialAlignment
from slam_uav.slam.loop_closer import LoopCloser
from slam_uav.slam.loop_closure import ScanStore
from slam_uav.slam.map_keyframes import MapKeyframes
from slam_uav.slam.mapping import MapBuilder
from slam_uav.slam.outputs import (
    EstimatorStats,
    FlightEstimate,
    KeyframeTrajectory,
    PoseSeries,
    RangeStats,
    TagFixes,
)
from slam_uav.slam.pose_uncertainty import PoseUncertainty
from slam_uav.slam.range_association import RangeAssociation, RangeFactor
from slam_uav.slam.uwb_aid import UwbBlackoutAid
from slam_uav.slam.uwb_fixes import TrilaterationFixes
from slam_uav.types import Altitude, ImuSample, LidarScan, Pose2, PoseEstimate, UwbEpoch

__all__ = [
    "Estimator",
    "EstimatorStats",
    "FlightEstimate",
    "KeyframeTrajectory",
    "PoseSeries",
    "RangeStats",
    "TagFixes",
]


@dataclass(frozen=True)
class _WaitingEpoch:
    """A UWB epoch newer than the odometry, waiting for the scan of its time."""

    epoch: UwbEpoch
    tag_height_m: float  # tag above the floor when the epoch came, m


def _pose_series(track: PoseTrack) -> PoseSeries:
    return PoseSeries(np.array(track.times_s), np.array(track.poses).reshape(-1, 3))


class Estimator:
    """Fuses KISS-ICP odometry and UWB ranges in GTSAM iSAM2; keeps the occupancy grid.

    Offsets are the sensors' mounts in the body frame, m; ``anchors`` id -> (3,) world
    position, m; ``drag_per_mass_per_s`` (2,): the airframe's linear drag over its mass
    along body x, y (1/s, a calibration), for the rotor-drag velocity through a LIDAR
    blackout (None: not used)."""

    def __init__(
        self,
        cfg: Config,
        anchors: dict[int, np.ndarray],
        lidar_offset_body_m: np.ndarray,
        sonar_offset_body_m: np.ndarray,
        tag_offset_body_m: np.ndarray,
        use_uwb: bool = True,
        use_loop_closure: bool | None = None,
        drag_per_mass_per_s: np.ndarray | None = None,
    ) -> None:
        self.cfg = cfg
        s = cfg.slam
        self.anchors = {int(k): np.asarray(v, dtype=float) for k, v in anchors.items()}
        tag = np.asarray(tag_offset_body_m, dtype=float)
        self.use_uwb = use_uwb
        self.use_loop_closure = (
            s.loop_closure.enabled if use_loop_closure is None else use_loop_closure
        )
        self._front = FrontEnd(cfg, lidar_offset_body_m, sonar_offset_body_m, tag)
        if drag_per_mass_per_s is not None:
            self._front.drag_per_mass_per_s = np.asarray(drag_per_mass_per_s, dtype=float)[:2]
        self._ranges = RangeAssociation(s, self.anchors, tag)
        self._fixes = TrilaterationFixes(self.anchors)
        self._aid = UwbBlackoutAid(self.anchors, tag, s.graph.range_sigma_m, s.range_gate_sigmas)
        self._alignment = WorldAlignment(s, self.anchors, tag)
        g = s.graph
        self._graph = PoseGraph(
            g,
            self.anchors,
            relinearize_window=g.relinearize_window_keyframes or None,
            window_keyframes=s.graph_window_keyframes or None,
            retire_batch_keyframes=s.graph_retire_batch_keyframes,
        )
        self._map_keyframes = MapKeyframes(
            s.map_keyframe_spacing_m, math.radians(s.map_keyframe_angle_deg)
        )
        self._uncertainty = PoseUncertainty()
        self._loops = LoopCloser(s.loop_closure)
        self._mapper = MapBuilder(cfg.grid)
        self._scans = ScanStore()
        self._online = PoseTrack()  # each keyframe right after its own update, world frame
        self._scan_ms = array("d")  # per scan, ms (8 bytes each: a mission holds 144 k/h)
        self._scan_count = 0
        self._latest_t = 0.0
        self._last_scan: LidarScan | None = None
        self._uwb_waiting: list[_WaitingEpoch] = []
        self._last_imu_t: float | None = None
        self._last_altitude_t: float | None = None
        self._last_range_t: float | None = None
        self.map_frame_version = 0
        #: pose (x, y, yaw) of the previous map frame in the current one (identity at first)
        self.map_from_previous_frame = np.zeros(3)

    # ------------------------------------------------------------------ message handlers

    def on_imu(self, imu: ImuSample) -> None:
        self._last_imu_t = imu.t
        self._front.on_imu(imu)

    def on_altitude(self, msg: Altitude) -> None:
        self._last_altitude_t = msg.t
        self._front.on_altitude(msg)

    def on_uwb(self, epoch: UwbEpoch) -> None:
        if not self.use_uwb or not epoch.ranges:
            return
        self._last_range_t = epoch.t
        if not math.isfinite(self.height_m):
            return
        waiting = _WaitingEpoch(epoch, self._front.tag_height_m())
        track = self._front.track
        if len(track) and epoch.t > track.last_time_s:
            self._uwb_waiting.append(waiting)  # for the scan of its time
            self._aid_blackout(waiting)
            return
        self._take_uwb(waiting)

    def _aid_blackout(self, w: _WaitingEpoch) -> None:
        """No scan for ``blackout_aid_after_s``: the epoch's fix corrects the motion filter
        (:mod:`slam_uav.slam.uwb_aid`); the ranges still wait for the graph."""
        after = self.cfg.slam.blackout_aid_after_s
        scan_t, last_odom = self._front.last_scan_t, self._front.last_odom  # registered scans'
        if not (after > 0 and self.initialised and scan_t is not None and last_odom is not None):
            return
        if w.epoch.t - scan_t < after:
            return
        flight = self.flight_estimate()
        body = np.array([flight.xy_m[0], flight.xy_m[1], flight.yaw_rad])
        fix = self._aid.fix(w.epoch, w.tag_height_m, body, self._front.motion_sigma_m, self.grid)
        if fix is None:
            return
        odom_from_map = se2.compose(last_odom, se2.inverse(self.current_pose()))
        xy_odom = se2.transform_points(odom_from_map, fix.xy_m[None, :])[0]
        self._front.aid_position(xy_odom, fix.sigma_m)

    def _take_uwb(self, w: _WaitingEpoch) -> None:
        odom = self._front.track.at(w.epoch.t) if len(self._front.track) else None
        self._ranges.buffer(w.epoch, w.tag_height_m, self._last_scan, odom)
        self._fixes.add(w.epoch, w.tag_height_m)

    def on_scan(self, scan: LidarScan) -> None:
        t0 = time.perf_counter()
        self._latest_t = scan.t
        self._last_scan = scan
        step = self._front.on_scan(scan)
        if step is None:  # not registered: re-localising after a long blackout
            self._scan_ms.append((time.perf_counter() - t0) * 1e3)
            return
        if step.keyframe is not None:
            self._scans.add(step.keyframe.index, step.points_body)
            self._on_keyframe(step.keyframe.index, step.relative)
        self._map_scan(step)
        self._scan_ms.append((time.perf_counter() - t0) * 1e3)
        while self._uwb_waiting and self._uwb_waiting[0].epoch.t <= scan.t:
            self._take_uwb(self._uwb_waiting.pop(0))

    def _map_scan(self, step: ScanStep) -> None:
        """Integrate a scan into the grid at the current estimate (keyframes, and every
        ``grid_every_n_scans``-th scan)."""
        self._scan_count += 1
        every = max(1, self.cfg.slam.grid_every_n_scans)
        kf = step.keyframe
        if kf is not None or self._scan_count % every == 0:
            pose = self.current_pose()  # map frame: the odometry frame until initialised
            self._mapper.integrate(pose, step.points_body)
            if kf is not None:
                self._mapper.note_keyframe(kf.index, pose)

    # ------------------------------------------------------------------ keyframes and graph

    @property
    def initialised(self) -> bool:
        return self._alignment.world_from_odom is not None

    @property
    def map_frame_settled(self) -> bool:
        """The map frame will not change any more: aligned with the world, or never to be
        (no UWB, no anchors, or ``INIT_MAX_DISTANCE_M`` flown with too few ranges to try)."""
        return (
            self.initialised
            or not self.use_uwb
            or not self.anchors
            or self._front.path_m >= INIT_MAX_DISTANCE_M
        )

    def _on_keyframe(self, index: int, relative: np.ndarray | None) -> None:
        if not self.initialised:
            self._try_initialise()
            return
        kfs = self._front.keyframes
        self._graph.add_keyframe(index, kfs[index].t, relative)
        self._attach_ranges(index)
        self._graph.update()
        self._uncertainty.on_keyframe(index, self._graph)
        self._online.append(kfs[index].t, self._graph.pose(index))
        if self.use_loop_closure and self._loops.try_close(
            index, kfs[index].t, self._graph, self._scans
        ):
            self._maybe_rebuild(index, force_check=True)
        self._thin_retired()
        self._maybe_rebuild(index)

    def _thin_retired(self) -> None:
        """Drop the scans of the keyframes that left the graph where the map already has a
        view (:class:`~slam_uav.slam.map_keyframes.MapKeyframes`)."""
        for i in self._graph.take_retired():
            if not self._map_keyframes.keep(self._graph.pose(i)):
                self._scans.discard(i)
                self._mapper.forget(i)

    def _attach_ranges(self, newest: int) -> None:
        """Hand the ranges taken up to keyframe ``newest`` to the range association, with
        the graph's current guesses of that keyframe and the one before."""
        kfs = self._front.keyframes
        prev = newest - 1 if (newest - 1) in kfs else newest
        guesses = {k: self._graph.pose(k) for k in {prev, newest}}
        sigmas = self._uncertainty.sigmas(
            self._alignment.yaw_sigma_rad, self._alignment.position_sigma_m
        )
        self._add_ranges(self._ranges.attach(newest, kfs, guesses, sigmas, self.grid))

    def _add_ranges(self, factors: list[RangeFactor]) -> None:
        for f in factors:
            self._graph.add_range(f.keyframe, f.anchor_id, f.range_m, f.tag_height_m, f.lever_xy_m)

    def _try_initialise(self, force: bool = False, max_yaw_sigma_rad: float = math.inf) -> None:
        """Solve the world alignment once the odometry has flown far enough (``force``: now,
        with whatever ranges there are, accepted if its heading sigma is at most
        ``max_yaw_sigma_rad``), and seed the graph with it."""
        self._alignment.add(self._ranges.take_pending())
        # the scans only: the grid is still in the odometry frame, not the candidate's world
        fit = self._alignment.try_solve(
            self._front.path_m,
            lambda r, body, sigmas: self._ranges.seen_blocked(r, body, sigmas, None),
            force,
            max_yaw_sigma_rad,
        )
        if fit is not None:
            self._seed_graph(fit)

    def _seed_graph(self, fit: InitialAlignment) -> None:
        """Put the keyframes flown so far into the graph, in the world frame, with their ranges."""
        kfs = self._front.keyframes
        indices = sorted(kfs)
        first = indices[0]
        world_from_odom = fit.transform
        world = se2.compose(world_from_odom, kfs[first].odom_pose)
        self._graph.add_first_pose(kfs[first].t, world, prior_sigmas(fit), index=first)
        for a, b in zip(indices[:-1], indices[1:], strict=True):
            self._graph.add_keyframe(b, kfs[b].t, se2.between(kfs[a].odom_pose, kfs[b].odom_pose))
        # re-map the keyframes flown so far at the aligned poses first (the grid was in the
        # odometry frame): the NLOS test of the buffered ranges can then use the map for the
        # scanner's blind zone
        self.map_frame_version += 1
        self.map_from_previous_frame = world_from_odom.copy()
        poses = [se2.compose(world_from_odom, kfs[i].odom_pose) for i in indices]
        self._mapper.remap(indices, poses, self._scans)
        self._add_ranges(
            self._ranges.attach_initial(
                self._alignment.take_ranges(),
                kfs,
                world_from_odom,
                fit_sigmas(fit),
                self._alignment.position_sigma_m,
                self.grid,
            )
        )
        self._graph.update()
        for i, pose in zip(indices, self._graph.poses(), strict=True):
            self._online.append(kfs[i].t, pose)
        # what the map frame actually moved by: the first update also moves the poses away
        # from the alignment's guess
        last_odom = self._front.last_odom
        if last_odom is not None:
            self.map_from_previous_frame = se2.compose(self.current_pose(), se2.inverse(last_odom))
        self._maybe_rebuild(indices[-1], force_check=True)

    def _maybe_rebuild(
        self, index: int, force_check: bool = False, threshold_m: float | None = None
    ) -> None:
        if not force_check and index % 10:
            return
        if threshold_m is None:
            threshold_m = self.cfg.slam.rebuild_threshold_m
        indices, poses = self._graph.indices, self._graph.poses()
        kept = self._scans.stored(indices)  # the rebuild's scans: the map's, not every one
        self._mapper.rebuild_if_shifted(indices[kept], poses[kept], self._scans, threshold_m)

    def finish(self) -> None:
        """End of the run: align with the world now if that has not happened yet (a short run)
        and the ranges pin the heading to ``FINAL_MAX_YAW_SIGMA_RAD`` — the keyframes are then
        re-mapped in the world frame, as the in-flight alignment does — then
        :meth:`settle_map`. Without an alignment the map and the trajectory stay in the
        odometry frame (:attr:`map_frame` says which)."""
        if not self.initialised and self._front.keyframes:
            self._try_initialise(force=True, max_yaw_sigma_rad=FINAL_MAX_YAW_SIGMA_RAD)
        self.settle_map()

    @property
    def map_frame(self) -> str:
        """``"world"`` once aligned with the anchors, ``"odometry"`` before."""
        return "world" if self.initialised else "odometry"

    def settle_map(self) -> None:
        """Rebuild the map from the keyframe scans at the current (smoothed) estimates when any
        keyframe moved more than ``final_rebuild_threshold_m`` from where its scan was
        integrated: the map a run writes. During the flight scans are integrated at the
        online pose; the smoothed poses are better, and a few centimetres matter on a 5 cm
        grid. The rebuilt map keeps only keyframe scans, so it can know a little less floor
        than the live one; the mission settles the map before it accepts a coverage-complete
        verdict."""
        if self.initialised and self._graph.num_keyframes:
            self._maybe_rebuild(
                max(self._front.keyframes),
                force_check=True,
                threshold_m=self.cfg.slam.final_rebuild_threshold_m,
            )

    # ------------------------------------------------------------------ outputs

    @property
    def height_m(self) -> float:
        """Body centre above the floor, from the sonar, m (nan before a reading)."""
        return self._front.height_m

    def current_pose(self) -> np.ndarray:
        """Body pose (x, y, yaw) now: the newest keyframe's estimate plus odometry since."""
        last_odom = self._front.last_odom
        if last_odom is None:
            return np.zeros(3)
        if not self.initialised:
            return last_odom.copy()
        kfs = self._front.keyframes
        last = max(kfs)  # after initialisation every keyframe is in the graph
        kf_pose = self._graph.pose(last)
        return se2.compose(kf_pose, se2.between(kfs[last].odom_pose, last_odom))

    def odometry_pose(self) -> np.ndarray | None:
        """The newest scan's body pose (x m, y m, yaw rad) in the odometry frame (KISS-ICP,
        continuous and drifting), None before the first scan. ``current_pose()`` composed with
        its inverse is the map frame's correction (the ROS ``map -> odom``)."""
        last_odom = self._front.last_odom
        return None if last_odom is None else last_odom.copy()

    def flight_estimate(self) -> FlightEstimate:
        """What the flight controller needs now (map frame)."""
        return self._front.flight_estimate(self.current_pose())

    def trajectory(self) -> KeyframeTrajectory:
        """Every keyframe's pose and height in the map frame (what the run writes)."""
        kfs = self._front.keyframes
        if self.initialised:
            indices, times, poses = self._graph.indices, self._graph.times(), self._graph.poses()
        else:
            indices = np.array(sorted(kfs), dtype=np.int64)
            times = np.array([kfs[int(i)].t for i in indices])
            poses = np.array([kfs[int(i)].odom_pose for i in indices]).reshape(-1, 3)
        heights = [kfs[int(i)].height_m if int(i) in kfs else math.nan for i in indices]
        heights_m = np.array([h if math.isfinite(h) else 0.0 for h in heights], dtype=float)
        return KeyframeTrajectory(indices, times, poses, heights_m)

    def keyframe_points(self, index: int) -> np.ndarray:
        """Keyframe ``index``'s stored scan, the returns the grid is rebuilt from: (N, 2) body
        frame (levelled), m, downsampled; (0, 2) once a retired keyframe dropped it (the map
        had that view, :class:`~slam_uav.slam.map_keyframes.MapKeyframes`)."""
        if index not in self._scans and self._graph.is_retired(index):
            return np.zeros((0, 2), dtype=np.float32)
        return self._scans.get(index).points_xy

    def loop_edges(self) -> list[tuple[int, int]]:
        """Accepted loop closures as (keyframe, older keyframe) index pairs."""
        return list(self._loops.edges)

    def range_stats(self) -> RangeStats:
        """The UWB ranges' innovations and rejection counts so far."""
        r = self._ranges
        return RangeStats(tuple(r.innovations_m), r.rejected_nlos, r.rejected_gate)

    def health_inputs(self, t: float, nis_window: int) -> HealthInputs:
        """What the health monitor judges at sim time ``t`` (s): sensor ages (UWB: the last
        epoch with ranges), the latest scan's returning beams, the NIS of the last
        ``nis_window`` accepted ranges, the position standard deviation
        (:mod:`slam_uav.slam.health`)."""
        innovations = self._ranges.innovations_m
        scan = self._last_scan
        returns = float(np.isfinite(scan.ranges_m).mean()) if scan is not None else 0.0
        recent = innovations[-nis_window:]
        sigma_m = self.cfg.slam.graph.range_sigma_m
        nis = nis_of(np.array(recent), sigma_m) if len(recent) >= 3 else None
        cov = self.estimate().covariance
        std = horizontal_sigma(cov) if np.isfinite(cov).all() else math.nan
        return HealthInputs(
            t=t,
            last_imu_t=self._last_imu_t,
            last_scan_t=None if scan is None else scan.t,
            last_altitude_t=self._last_altitude_t,
            last_range_t=self._last_range_t,
            return_fraction=returns,
            uwb_nis=nis,
            position_std_m=std,
            aligned=self.initialised,
            relocalising=self._front.relocaliser.status,
        )

    @property
    def relocalise_state(self) -> float | None:
        """For the recording: None before any long blackout, then 0 (re-localised), 1
        (pending) or 2 (failed) (:mod:`slam_uav.slam.relocalise`)."""
        reloc = self._front.relocaliser
        if not reloc.records:
            return None
        return float({None: 0, "pending": 1, "failed": 2}[reloc.status])

    def relocalisations(self) -> list[dict]:
        """One record per long LIDAR blackout (:mod:`slam_uav.slam.relocalise`): ``t`` (sim s)
        of the first scan after it, ``blackout_s``, ``relocalised`` (True, False: timed out,
        None: still trying), ``relocalise_s`` (s from ``t``), ``attempts``, the last
        attempt's ``reason``, and once located the ``correction_m`` / ``correction_deg`` from
        the prediction, the ``score`` and ``runner_up`` inlier fractions, the window."""
        return [dict(r) for r in self._front.relocaliser.records]

    @property
    def has_odometry(self) -> bool:
        """At least one scan has been registered (the pose estimate exists)."""
        return self._front.last_odom is not None

    def estimate(self) -> PoseEstimate:
        """What planning may know: the current planar pose, its covariance, the altitude."""
        pose = self.current_pose()
        cov = np.full((3, 3), np.nan)
        if self.initialised and self._graph.num_keyframes:
            # marginals are not free: once per keyframe
            cov = self._uncertainty.of(max(self._front.keyframes), self._graph)
        return PoseEstimate(
            t=self._latest_t,
            pose=Pose2(float(pose[0]), float(pose[1]), float(pose[2])),
            covariance=cov,
            altitude_m=self.height_m,
        )

    @property
    def grid(self):
        """The occupancy grid, map frame."""
        return self._mapper.grid

    # ------------------------------------------------------------------ for evaluation

    @property
    def world_from_odometry(self) -> np.ndarray | None:
        """The odometry frame's pose (x, y, yaw) in the world, once aligned (else None)."""
        return self._alignment.world_from_odom

    def odometry_track(self) -> PoseSeries:
        """Every scan's odometry body pose, odometry frame."""
        return _pose_series(self._front.track)

    def online_track(self) -> PoseSeries:
        """Each keyframe's estimate right after its own update (what the planner had), world
        frame; empty before the alignment."""
        return _pose_series(self._online)

    def tag_fixes(self) -> TagFixes:
        """The single-epoch trilateration fixes of the tag, world frame."""
        xy = np.array(self._fixes.xy).reshape(-1, 2)
        return TagFixes(np.array(self._fixes.times_s), xy)

    def graph_size(self) -> GraphSize:
        """The pose graph's size now (keyframes, those still in iSAM2, factors)."""
        return self._graph.size()

    @property
    def isam_update_count(self) -> int:
        """iSAM2 updates so far (``stats().isam_update_ms`` without copying it)."""
        return len(self._graph.update_ms)

    @property
    def scan_count(self) -> int:
        """Scans processed so far (``stats().scan_ms`` without copying it)."""
        return len(self._scan_ms)

    def stats(self) -> EstimatorStats:
        """Counts and timings so far."""
        return EstimatorStats(
            keyframes=self._graph.num_keyframes,
            ranges=self._graph.num_ranges,
            loop_closures_accepted=self._loops.accepted,
            loop_closures_rejected=self._loops.rejected,
            grid_rebuilds=self._mapper.rebuilds,
            init_yaw_sigma_rad=self._alignment.yaw_sigma_rad,
            isam_update_ms=tuple(self._graph.update_ms),
            scan_ms=tuple(self._scan_ms),
        )
