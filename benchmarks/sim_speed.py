"""Real-time factor of the simulator on a world, in three layers.

1. physics only: rotor forces + ``stepSimulation`` + state read, hover command;
2. physics + sensors: ``Simulator.step`` (LIDAR 40 Hz, UWB, sonar, IMU, contacts);
3. the whole tour mission with the rerun recording, through :func:`run_mission` (SLAM off).

For (3) the wall time inside ``pybullet.stepSimulation`` and ``pybullet.rayTestBatch`` is
measured by wrapping those two functions, and the rest (controller, sensor models, loop,
recording) is reported as a fraction of the mission's wall time.

Usage: ``python benchmarks/sim_speed.py [--world map2] [--seconds 20]``
"""

from __future__ import annotations

import argparse
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pybullet

from slam_uav.config import Config
from slam_uav.mission import git_commit, run_mission
from slam_uav.sim.quadrotor import Quadrotor
from slam_uav.sim.simulator import Simulator
from slam_uav.world.world_spec import load_world_spec


def hover_speed(sim: Simulator) -> np.ndarray:
    prm = sim.quad.params
    return np.full(4, np.sqrt(prm.mass_kg * sim.cfg.physics.gravity_mps2 / 4 / prm.thrust_coeff))


def physics_only(world: str, seconds: float) -> float:
    cfg = Config()
    with Simulator(load_world_spec(world), cfg, 0, 0) as sim:
        sim.command_rotor_speeds(hover_speed(sim))
        n = int(seconds * cfg.physics.rate_hz)
        quad, cid = sim.quad, sim.client
        t0 = time.perf_counter()
        state = quad.read_state(0.0)
        rot = np.array(pybullet.getMatrixFromQuaternion(state.quaternion_xyzw)).reshape(3, 3)
        for k in range(n):
            quad.apply_forces(state, rot)
            pybullet.stepSimulation(physicsClientId=cid)
            state = quad.read_state(k * sim.dt)
            rot = np.array(pybullet.getMatrixFromQuaternion(state.quaternion_xyzw)).reshape(3, 3)
        return seconds / (time.perf_counter() - t0)


def physics_and_sensors(world: str, seconds: float) -> float:
    cfg = Config()
    with Simulator(load_world_spec(world), cfg, 0, 0) as sim:
        sim.command_rotor_speeds(hover_speed(sim))
        n = int(seconds * cfg.physics.rate_hz)
        t0 = time.perf_counter()
        for _ in range(n):
            sim.step()
        return seconds / (time.perf_counter() - t0)


class Stopwatch:
    """Wraps a function (of pybullet by default) and accumulates the wall time spent in it."""

    def __init__(self, name: str, owner: object = pybullet) -> None:
        self.name = name
        self.owner = owner
        self.original = getattr(owner, name)
        self.total = 0.0
        self.calls = 0

    def __enter__(self) -> Stopwatch:
        original = self.original

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.total += time.perf_counter() - t0
                self.calls += 1

        setattr(self.owner, self.name, timed)
        return self

    def __exit__(self, *exc) -> None:
        setattr(self.owner, self.name, self.original)


def full_mission(world: str) -> dict:
    cfg = Config()
    cfg.slam.enabled = False  # the simulator's own speed; benchmarks/slam_speed.py times SLAM
    with (
        tempfile.TemporaryDirectory() as tmp,
        Stopwatch("stepSimulation") as steps,
        Stopwatch("rayTestBatch") as rays,
        Stopwatch("apply_forces", Quadrotor) as forces,
    ):
        out = Path(tmp)
        t0 = time.perf_counter()
        outcome = run_mission(world, "tour", 0, cfg, out, out / "run.rrd")
        wall = time.perf_counter() - t0
        rrd_mb = (out / "run.rrd").stat().st_size / 1e6
    res = outcome.results
    other = wall - steps.total - rays.total
    return {
        "sim_time_s": res["sim_time_s"],
        "wall_s": wall,
        "rtf": res["sim_time_s"] / wall,
        "physics_s": steps.total,
        "rays_s": rays.total,
        "ray_calls": rays.calls,
        "other_s": other,
        "other_fraction": other / wall,
        "forces_s": forces.total,
        "other_without_forces_fraction": (other - forces.total) / wall,
        "completed": res["completed"],
        "collisions": res["collisions"],
        "rrd_mb": rrd_mb,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="map2")
    ap.add_argument("--seconds", type=float, default=20.0, help="sim seconds for layers 1-2")
    args = ap.parse_args()
    cpu = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    print(
        f"commit {git_commit()}  python {sys.version.split()[0]}  {platform.machine()}  "
        f"{cpu} cores  pybullet {pybullet.getAPIVersion()}"
    )
    print(f"world {args.world}")
    rtf1 = physics_only(args.world, args.seconds)
    print(f"1 physics only            RTF {rtf1:8.1f}x")
    rtf2 = physics_and_sensors(args.world, args.seconds)
    print(f"2 physics + sensors       RTF {rtf2:8.1f}x")
    m = full_mission(args.world)
    print(
        f"3 tour mission + rerun    RTF {m['rtf']:8.1f}x  ({m['sim_time_s']:.1f} s sim in "
        f"{m['wall_s']:.1f} s wall, completed={m['completed']}, collisions={m['collisions']}, "
        f"rrd {m['rrd_mb']:.1f} MB)"
    )
    print(
        f"  stepSimulation {m['physics_s']:.2f} s, rayTestBatch {m['rays_s']:.2f} s "
        f"({m['ray_calls']} calls), everything else {m['other_s']:.2f} s = "
        f"{100 * m['other_fraction']:.1f} % of wall time"
    )
    print(
        f"  of which the rotor/drag force model (Quadrotor.apply_forces) {m['forces_s']:.2f} s; "
        f"counting it as physics: {100 * m['other_without_forces_fraction']:.1f} %"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
