"""The world package is pure: importing it, importing a world file and ``slam-uav worlds`` never
load pybullet (nor slam_uav.sim, whose ``__init__`` imports it).

Each case runs in a fresh interpreter on this tree's package (``PYTHONPATH``), then reports
``sys.modules``: a test process that already imported pybullet proves nothing.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from slam_uav.io.map_server import write_map

ROOT = Path(__file__).resolve().parents[2]

TWO_ROOMS = {
    "verts": [[0, 0], [4, 0], [4, 1.2], [4.12, 1.2], [4.12, 0], [8.12, 0], [8.12, 4],
              [4.12, 4], [4.12, 2.5], [4, 2.5], [4, 4], [0, 4]],
    "id": "two",
}  # fmt: skip

REPORT = """
import json, sys
print("MODULES=" + json.dumps(sorted(sys.modules)))
"""


def _modules_after(body: str, tmp_path: Path) -> list[str]:
    """``sys.modules`` of a fresh interpreter after running ``body`` (which must not fail)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    env["SLAM_UAV_CACHE_DIR"] = str(tmp_path / "cache")
    code = textwrap.dedent(body) + REPORT
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stdout + out.stderr
    line = next(s for s in out.stdout.splitlines() if s.startswith("MODULES="))
    modules = json.loads(line.removeprefix("MODULES="))
    assert any(m.startswith("slam_uav") for m in modules)  # the body did import the package
    return modules


def _assert_pure(modules: list[str]) -> None:
    assert "pybullet" not in modules
    assert not [m for m in modules if m == "slam_uav.sim" or m.startswith("slam_uav.sim.")]


@pytest.fixture
def world_files(tmp_path: Path) -> tuple[Path, Path]:
    """A HouseExpo plan and a map_server map (YAML + PGM) of two rooms."""
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(TWO_ROOMS))
    values = np.full((44, 74), -1, dtype=np.int8)
    values[2:-2, 2:-2] = 100
    values[4:-4, 4:-4] = 0
    values[4:-4, 36:38] = 100
    values[15:29, 36:38] = 0  # doorway
    _, yaml_path = write_map(tmp_path, values, (0.0, 0.0), 0.1, name="rooms")
    return plan, yaml_path


def test_importing_every_world_module_loads_no_pybullet(tmp_path):
    modules = _modules_after(
        """
        import importlib, pkgutil
        import slam_uav.world as world
        for info in pkgutil.iter_modules(world.__path__):
            importlib.import_module(f"slam_uav.world.{info.name}")
        """,
        tmp_path,
    )
    assert "slam_uav.world.world_urdf" in modules and "slam_uav.world.world_source" in modules
    _assert_pure(modules)


def test_the_importers_load_no_pybullet(tmp_path, world_files):
    plan, yaml_path = world_files
    modules = _modules_after(
        f"""
        from slam_uav.world.world_source import resolve_world
        from slam_uav.world.floorplan import generate_floor_plan
        for arg in ({str(plan)!r}, {str(yaml_path)!r}, "map2"):
            spec = resolve_world(arg)
            assert spec.urdf_file.is_file() and spec.starts, arg
        assert generate_floor_plan(0, 120.0, 4).anchors
        """,
        tmp_path,
    )
    _assert_pure(modules)


def test_slam_uav_worlds_loads_no_pybullet(tmp_path, world_files):
    plan, yaml_path = world_files
    modules = _modules_after(
        f"""
        from slam_uav.cli import main
        for argv in (
            ["worlds"],
            ["worlds", "--describe", {str(plan)!r}],
            ["worlds", "--describe", {str(yaml_path)!r}, "--write-spec", "rooms_spec.yaml"],
            ["worlds", "generate", "--out", "gen.yaml", "--seed", "1"],
        ):
            assert main(argv) == 0, argv
        """,
        tmp_path,
    )
    assert (tmp_path / "rooms_spec.yaml").is_file() and (tmp_path / "gen.yaml").is_file()
    _assert_pure(modules)


def test_the_check_would_see_pybullet(tmp_path):
    """The probe is not blind: a simulator import shows up in the child's modules."""
    modules = _modules_after("import slam_uav.sim.world", tmp_path)
    assert "pybullet" in modules


def test_python_m_slam_uav_worlds_loads_no_pybullet(tmp_path):
    """The real entry point (``python -m slam_uav``), watched with ``-X importtime``."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    out = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "slam_uav", "worlds"],
        cwd=tmp_path, env=env, capture_output=True, text=True,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert "map2" in out.stdout
    imported = {line.rsplit("|", 1)[-1].strip() for line in out.stderr.splitlines() if "|" in line}
    assert "slam_uav.world.world_spec" in imported
    assert "pybullet" not in imported and "slam_uav.sim" not in imported
