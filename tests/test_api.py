"""The scenario API (slam_uav.api, README "Scenario scripts"): lazy and light on import, worlds
from names, files and code, user errors, and a run that is the CLI's run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import slam_uav
from slam_uav.errors import UserError
from slam_uav.world.world_spec import Door, Wall, urdf_path

ROOT = Path(__file__).resolve().parents[1]
MACHINE_KEYS = {"version", "commit", "wall_time_s", "real_time_factor"}


def box_walls(w: float = 6.0, h: float = 4.0) -> list[Wall]:
    return [
        Wall(start=(0.0, 0.0), end=(w, 0.0)),
        Wall(start=(w, 0.0), end=(w, h)),
        Wall(start=(w, h), end=(0.0, h)),
        Wall(start=(0.0, h), end=(0.0, 0.0)),
    ]


def env_for(tmp_path: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    env["SLAM_UAV_CACHE_DIR"] = str(tmp_path / "cache")
    return env


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("SLAM_UAV_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache" / "worlds"


def test_import_and_world_building_load_no_physics_engine(tmp_path: Path) -> None:
    code = (
        "import sys, slam_uav\n"
        "from slam_uav.world.world_spec import Wall\n"
        "assert 'slam_uav.api' not in sys.modules\n"
        "walls = [Wall(start=a, end=b) for a, b in "
        "[((0,0),(6,0)), ((6,0),(6,4)), ((6,4),(0,4)), ((0,4),(0,0))]]\n"
        "slam_uav.build_world('box', walls); slam_uav.load_world('map2')\n"
        "print(sorted(m for m in sys.modules if m == 'pybullet' or m.startswith('slam_uav.sim')))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=env_for(tmp_path), capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_unknown_attribute_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no_such_thing"):
        _ = slam_uav.no_such_thing  # type: ignore[attr-defined]


def test_build_world_completes_starts_and_anchors_and_caches_its_urdf(cache: Path) -> None:
    walls = [
        *box_walls(10.0),
        Wall(start=(5.0, 0.0), end=(5.0, 4.0), doors=[Door(center_m=2.0, width_m=1.2)]),
    ]
    spec = slam_uav.build_world("two_rooms", walls)
    assert len(spec.starts) == 10 and len(spec.anchors) >= 4 and not spec.tour
    assert spec.urdf_file.parent == cache and spec.urdf_file.is_file()
    assert spec.urdf_file.name.startswith("two_rooms-")
    # dicts as in a spec YAML give the same world
    same = slam_uav.build_world("two_rooms", [w.model_dump() for w in walls])
    assert same.model_dump() == spec.model_dump() and same.urdf_file == spec.urdf_file


def test_load_world_keeps_a_committed_urdf_only_for_its_own_geometry(cache: Path) -> None:
    map2 = slam_uav.load_world("map2")
    assert map2.urdf_file == urdf_path("map2")
    assert slam_uav.load_world(map2).urdf_file == urdf_path("map2")  # unchanged: kept
    changed = map2.model_copy(deep=True)
    changed.walls.pop()
    loaded = slam_uav.load_world(changed)
    assert loaded.urdf_file.parent == cache  # not the shipped map2.urdf
    assert changed.urdf_file == urdf_path("map2")  # the caller's object is left alone


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: slam_uav.load_world("no_such_world"), "unknown world 'no_such_world'"),
        (lambda: slam_uav.load_world("missing/plan.json"), "does not exist"),
        (lambda: slam_uav.load_world(42), "not int"),
        (lambda: slam_uav.build_world("Bad Name", box_walls()), "name"),
        (lambda: slam_uav.build_world("w", [{"start": (0, 0), "end": (0, 0)}]), "zero length"),
        (lambda: slam_uav.run_mission("small", "nope", out_dir="x"), "nope"),
        (lambda: slam_uav.run_mission("small", start=12, out_dir="x"), "start 12"),
        (lambda: slam_uav.run_mission("small", overrides=["mission.nope=1"]), "mission.nope"),
        (lambda: slam_uav.run_mission("small", overrides="seed=1"), "list"),
        (lambda: slam_uav.run_mission("small", "tour", out_dir="x", max_time_s=-1), "max_time"),
    ],
)
def test_user_mistakes_are_user_errors_and_write_nothing(
    call, message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, cache: Path
) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(UserError, match=message):
        call()
    assert not (tmp_path / "x").exists() and not (tmp_path / "runs").exists()


@pytest.mark.slow
def test_a_run_through_the_api_is_the_cli_run(tmp_path: Path, cache: Path) -> None:
    args = ("--world", "small", "--nav", "target", "--start", "1", "--seed", "3")
    cli = subprocess.run(
        [sys.executable, "-m", "slam_uav", "run", *args, "--max-time", "6", "--no-rrd", "-q",
         "--set", "slam.keyframes.distance_m=0.4", "--out", str(tmp_path / "cli")],
        env=env_for(tmp_path), capture_output=True, text=True,
    )  # fmt: skip
    assert cli.returncode == 0, cli.stderr
    run = slam_uav.run_mission(
        "small", "target", 1, 3, ["slam.keyframes.distance_m=0.4"],
        out_dir=tmp_path / "api", max_time_s=6, rrd=True,
    )  # fmt: skip
    assert run.results_json == tmp_path / "api" / "results.json"
    assert run.rrd == tmp_path / "api" / "run.rrd" and run.rrd.is_file()
    for path in (run.trajectory_gt, run.trajectory_est, run.map_yaml):
        assert path is not None and path.is_file()
    assert run["nav"] == "target" and run["start"] == 1 and run["seed"] == 3

    def method(folder: Path) -> dict:
        res = json.loads((folder / "results.json").read_text())
        out = {k: v for k, v in res.items() if k not in MACHINE_KEYS and "_ms_" not in k}
        for block in ("slam", "nav_stats"):  # wall-clock timings: *_ms_median, *_ms_p95
            out[block] = {k: v for k, v in out[block].items() if "_ms_" not in k}
        return out

    assert method(tmp_path / "api") == method(tmp_path / "cli")
    assert json.loads(run.results_json.read_text()) == run.results
    for name in ("trajectory_gt.tum", "trajectory_est.tum"):
        assert (tmp_path / "api" / name).read_text() == (tmp_path / "cli" / name).read_text()
