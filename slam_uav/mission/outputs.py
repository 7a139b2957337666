"""A mission's files: results.json, the trajectories and the estimated map (atomic writes)."""

from __future__ import annotations

import contextlib
import json
from pathlib import Path

import numpy as np

from slam_uav.config import Config
from slam_uav.errors import UserError
from slam_uav.io.atomic import atomic_write_text
from slam_uav.io.map_server import write_map
from slam_uav.io.tum import write_tum
from slam_uav.mission.interrupt import StopRequest
from slam_uav.mission.mission import Mission, MissionOutcome
from slam_uav.mission.recording import ProgressCallback, yaw_quaternions
from slam_uav.mission.team_mission import TeamMission
from slam_uav.viz.recorder import RerunRecorder
from slam_uav.viz.team_recorder import TeamRerunRecorder
from slam_uav.world.world_source import resolve_world
from slam_uav.world.world_spec import WorldSpec


def write_outputs(outcome: MissionOutcome, out_dir: Path) -> None:
    """results.json, the trajectories and the estimated map, each written atomically."""
    traj = outcome.trajectory_gt
    write_tum(out_dir / "trajectory_gt.tum", traj.t, traj.xyz, traj.quat_xyzw)
    est = outcome.estimator
    keyframes = est.trajectory() if est is not None else None
    if keyframes is not None and len(keyframes):  # the map's frame (results: map_frame)
        poses = keyframes.poses
        xyz = np.column_stack((poses[:, :2], keyframes.heights_m))
        write_tum(
            out_dir / "trajectory_est.tum", keyframes.times_s, xyz, yaw_quaternions(poses[:, 2])
        )
        grid = est.grid
        write_map(out_dir, grid.values(), grid.origin_xy_m, grid.resolution_m)
    atomic_write_text(out_dir / "results.json", json.dumps(outcome.results, indent=2) + "\n")


def write_team_outputs(outcome: MissionOutcome, out_dir: Path) -> None:
    """A team run's files: results.json, the merged map, and per vehicle ``uav<i>/`` with its
    true and estimated trajectories (each file written atomically)."""
    parts = outcome.team
    for i, (vehicle, evaluation) in enumerate(zip(parts.vehicles, parts.evaluations, strict=True)):
        sub = out_dir / f"uav{i}"
        sub.mkdir(exist_ok=True)
        traj = evaluation.trajectory
        write_tum(sub / "trajectory_gt.tum", traj.t, traj.xyz, traj.quat_xyzw)
        keyframes = vehicle.estimator.trajectory()
        if len(keyframes):
            poses = keyframes.poses
            xyz = np.column_stack((poses[:, :2], keyframes.heights_m))
            quats = yaw_quaternions(poses[:, 2])
            write_tum(sub / "trajectory_est.tum", keyframes.times_s, xyz, quats)
    if len(parts.team.merged):
        grid = parts.team.merged.grid
        write_map(out_dir, grid.values(), grid.origin_xy_m, grid.resolution_m)
    atomic_write_text(out_dir / "results.json", json.dumps(outcome.results, indent=2) + "\n")


def prepare_output_dir(out_dir: Path) -> None:
    """Create the output directory and prove it is writable, before any work is done."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / ".write_probe"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise UserError(f"output directory {out_dir} is not writable: {exc.strerror}") from None


def run_mission(
    world: str | Path | WorldSpec,
    nav: str,
    start: int,
    cfg: Config,
    out_dir: Path,
    rrd_path: Path | None,
    progress: ProgressCallback | None = None,
    bag_path: Path | None = None,
    stop: StopRequest | None = None,
) -> MissionOutcome:
    """Validate inputs, fly one mission, write its outputs into ``out_dir``; ``progress``
    receives a :class:`~slam_uav.mission.recording.MissionStatus` once per simulated second.

    ``world`` is anything :func:`~slam_uav.world.world_source.resolve_world` accepts, or a
    spec ready to load (:func:`slam_uav.api.load_world`). ``bag_path`` (``*.mcap``): also
    record a ROS 2 bag (:mod:`slam_uav.mission.bag_hook`; renamed into place at the end, an
    existing file replaced). ``stop`` (:func:`~slam_uav.mission.interrupt.stop_on_signals`):
    once requested, the run ends after its current step with reason ``interrupted`` and its
    outputs are written as for any other end."""
    spec = world if isinstance(world, WorldSpec) else resolve_world(world)
    mission = Mission(spec, nav, start, cfg, progress=progress)  # validates before any write
    mission.termination.stop = stop
    bag = _bag_hook(bag_path)
    prepare_output_dir(out_dir)
    if rrd_path is not None:
        prepare_output_dir(rrd_path.parent)
        mission.recorder = RerunRecorder(
            rrd_path, recording_id=f"{spec.name}-{nav}-{start}-{cfg.seed}"
        )
    if bag is not None:
        prepare_output_dir(bag.path.parent)
        mission.hooks.append(bag)
    with mission.recorder, bag if bag is not None else contextlib.nullcontext():
        outcome = mission.run()
    write_outputs(outcome, out_dir)
    return outcome


def _bag_hook(bag_path: Path | None):
    """The ROS 2 bag hook of ``bag_path`` (None: no bag); checks the name before any work."""
    if bag_path is None:
        return None
    from slam_uav.mission.bag_hook import BagHook  # rosbags loads only for a bag

    return BagHook(bag_path)


def run_team_mission(
    world: str | Path | WorldSpec,
    nav: str,
    starts: list[int],
    cfg: Config,
    out_dir: Path,
    rrd_path: Path | None = None,
    progress: ProgressCallback | None = None,
    stop: StopRequest | None = None,
) -> MissionOutcome:
    """Validate inputs, fly one team mission (``starts``: one world start per vehicle), write
    its outputs into ``out_dir`` (and its recording to ``rrd_path``); ``stop`` as for
    :func:`run_mission`."""
    spec = world if isinstance(world, WorldSpec) else resolve_world(world)
    mission = TeamMission(spec, nav, starts, cfg, progress=progress)  # validates first
    mission.termination.stop = stop
    prepare_output_dir(out_dir)
    if rrd_path is not None:
        prepare_output_dir(rrd_path.parent)
        team = "-".join(map(str, starts))
        mission.recorder = TeamRerunRecorder(
            rrd_path, len(starts), recording_id=f"{spec.name}-{nav}-team{team}-{cfg.seed}"
        )
    with mission.recorder:
        outcome = mission.run()
    write_team_outputs(outcome, out_dir)
    return outcome
