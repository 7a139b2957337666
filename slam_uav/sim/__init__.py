"""Everything that touches pybullet: loading a world's URDF, the ray scene, quadrotor,
controller, sensors, the stepping loop. World authoring (specs, geometry, URDF text) is
in :mod:`slam_uav.world`."""

import os
import sys


def _import_pybullet_quietly() -> None:
    """Import pybullet once with stderr silenced: its C init prints a build-time banner there,
    which would break the CLI's one-line error contract."""
    if "pybullet" in sys.modules:
        return
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet  # noqa: F401
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


_import_pybullet_quietly()
