"""LIDAR ray casts in a worker process, overlapping the rest of the mission.

The scanner delivers a scan ``lidar.latency_s`` after taking it (the UTM-30LX sends a scan
once its 25 ms sweep is over), so the ranges for the pose at which a scan is taken are not
needed until then. The simulator sends that pose here and goes on stepping; the worker casts
the 1081 rays on its own mesh copy of the world (:class:`~slam_uav.sim.ray_scene.RayScene`,
one ray-test thread) and the simulator collects the noise-free ranges when the scan is due.
Range noise is still drawn in the simulator, in scan order, so a run's results do not depend
on where the rays were cast (a test checks).

With several vehicles one worker casts every vehicle's scans, in the order requested: the
request carries the scanner's ray mask and every airframe's true pose at the scan, which the
worker's :class:`~slam_uav.sim.ray_scene.AirframeCopies` take before the cast.

The worker is a fresh interpreter (``python -m slam_uav.sim.ray_worker``) talking over two
inherited pipes, not a ``multiprocessing`` child: that would re-run the caller's main script.
"""

from __future__ import annotations

import os
import subprocess
import sys
from multiprocessing.connection import Connection
from pathlib import Path

import numpy as np
import pybullet as p

from slam_uav.config import LidarConfig
from slam_uav.sim.lidar import Lidar
from slam_uav.sim.ray_scene import AirframeCopies, AirframePose, RayScene
from slam_uav.sim.world import load_world
from slam_uav.world.world_spec import WorldSpec


class RayWorker:
    """Client side: :meth:`request` a cast, later :meth:`collect` its ranges, in order."""

    def __init__(
        self,
        spec: WorldSpec,
        cfg: LidarConfig,
        airframe_urdf: Path | None = None,
        airframes: int = 0,
    ) -> None:
        """``airframes`` copies of ``airframe_urdf`` go into the worker's scene (0: none)."""
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        env = dict(os.environ)
        package_root = str(Path(__file__).resolve().parents[2])  # the same slam_uav as here
        env["PYTHONPATH"] = os.pathsep.join(filter(None, (package_root, env.get("PYTHONPATH"))))
        self._proc: subprocess.Popen | None = subprocess.Popen(
            [sys.executable, "-m", "slam_uav.sim.ray_worker", str(to_child_r), str(from_child_w)],
            pass_fds=(to_child_r, from_child_w),
            stdout=subprocess.DEVNULL,  # pybullet prints its banner there
            env=env,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        self._send = Connection(to_child_w, readable=False)
        self._recv = Connection(from_child_r, writable=False)
        self._ready = False  # the worker starts while the simulator sets itself up
        try:
            self._send.send((spec, cfg, airframe_urdf, airframes))
        except BaseException:
            self.close()
            raise

    def _expect(self, kind: str):
        try:
            tag, payload = self._recv.recv()
        except EOFError:
            raise RuntimeError("the LIDAR ray worker died (see its traceback above)") from None
        if tag == "error":
            raise RuntimeError(f"the LIDAR ray worker failed: {payload}")
        if tag != kind:
            raise RuntimeError(f"the LIDAR ray worker sent {tag!r}, expected {kind!r}")
        return payload

    def request(
        self,
        origin_world: np.ndarray,
        rotation_world_from_sensor: np.ndarray,
        ray_mask: int | None = None,
        airframe_poses: list[AirframePose] | None = None,
    ) -> None:
        """Start casting a scan from this sensor pose (world frame, m; 3x3), with the rays'
        collision mask (None: the scanner's default) and the airframes' poses now (None
        when the scene has no airframes)."""
        if not self._ready:
            self._expect("ready")
            self._ready = True
        self._send.send(
            (
                np.asarray(origin_world, float),
                np.asarray(rotation_world_from_sensor),
                ray_mask,
                airframe_poses,
            )
        )

    def collect(self) -> np.ndarray:
        """Noise-free ranges (m, ``inf`` = no return) of the oldest requested cast."""
        return self._expect("ranges")

    def close(self) -> None:
        if self._proc is None:
            return
        for conn in (self._send, self._recv):
            conn.close()  # the worker reads EOF and ends
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        self._proc = None


def _serve(read_fd: int, write_fd: int) -> None:
    recv = Connection(read_fd, writable=False)
    send = Connection(write_fd, readable=False)
    spec, cfg, airframe_urdf, n_airframes = recv.recv()
    try:
        client = p.connect(p.DIRECT)
        try:
            world = load_world(client, spec)
            scene = RayScene(client, [world.body_id])
        finally:
            p.disconnect(client)
        copies = AirframeCopies(scene.client, airframe_urdf, n_airframes) if n_airframes else None
        # one thread: the mission's process needs the other core
        lidar = Lidar(  # its generator is unused: cast() draws no noise
            scene.client, cfg.model_copy(update={"ray_threads": 1}), np.random.default_rng(0)
        )
    except Exception as exc:  # noqa: BLE001 - reported to the simulator, which raises
        send.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    send.send(("ready", None))
    try:
        while True:
            origin, rotation, mask, poses = recv.recv()
            if copies is not None and poses is not None:
                copies.move(poses)
            send.send(("ranges", lidar.cast(origin, rotation, mask)))
    except (EOFError, BrokenPipeError):
        pass
    finally:
        scene.close()


if __name__ == "__main__":  # python -m slam_uav.sim.ray_worker READ_FD WRITE_FD
    import signal

    from slam_uav.sim.ray_worker import _serve as serve  # the package's module, not __main__

    # a Ctrl-C in the terminal reaches the whole process group: the simulator, not the
    # worker, decides (it finishes the step, or the run); the worker ends when its pipe does
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    serve(int(sys.argv[1]), int(sys.argv[2]))
