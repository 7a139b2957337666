"""Resident memory of the mission's 40 Hz logs over a long mission, without the mission.

Appends ``--hours`` of samples at 40 Hz to the evaluation's true trajectory
(:class:`slam_uav.eval.trajectory.TrajectoryLog`, 64 B a sample) and the odometry track
(:class:`slam_uav.slam.front_end.PoseTrack`, 32 B), with one small long-lived allocation per
simulated second as a mission makes them, and prints the process's resident memory above its
start every tenth and around 131,072 samples (where a doubling buffer would grow), then the
commit. Usage (from the repository root)::

    python benchmarks/log_memory.py [--hours 1]
"""

from __future__ import annotations

import argparse

import numpy as np
import psutil

from slam_uav.eval.trajectory import TrajectoryLog
from slam_uav.mission import git_commit
from slam_uav.slam.front_end import PoseTrack

RATE_HZ = 40
MB = 2**20


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0)
    args = ap.parse_args()
    proc = psutil.Process()
    traj, track, kept = TrajectoryLog(), PoseTrack(), []
    quat, zero = np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3)
    n = int(RATE_HZ * 3600 * args.hours)
    probes = {n * k // 10 for k in range(1, 11)} | {131_071, 131_073}
    start = proc.memory_info().rss / MB
    for k in range(1, n + 1):
        traj.append(k / RATE_HZ, zero, quat)
        track.append(k / RATE_HZ, zero)
        if k % RATE_HZ == 0:
            kept.append(np.ones(16))
        if k in probes:
            rss = proc.memory_info().rss / MB - start
            print(f"t {k / RATE_HZ:7.0f} s  samples {k:7d}  RSS +{rss:5.1f} MB")
    data = (len(traj) * 64 + len(track) * 32) / MB
    print(f"samples' data {data:.1f} MB; commit {git_commit()}")


if __name__ == "__main__":
    main()
