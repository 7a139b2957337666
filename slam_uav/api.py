"""Scenario scripts: the public Python API (README: "Scenario scripts").

Three functions a headless script needs, re-exported (lazily) as ``slam_uav.run_mission``,
``slam_uav.load_world``, ``slam_uav.build_world`` and ``slam_uav.generate_world``:

* :func:`load_world` turns a shipped world's name, a world file (spec YAML, HouseExpo JSON,
  map_server YAML) or a :class:`~slam_uav.world.world_spec.WorldSpec` object into a spec
  ready to fly (starts and anchors completed as the importers do, a URDF that holds exactly
  its geometry);
* :func:`build_world` makes a world written in code from its walls and obstacles, and
  :func:`generate_world` a procedural one (the worlds of ``bench nav --worlds generated:N``);
* :func:`run_mission` flies one mission exactly as ``slam-uav run`` does (same config order,
  same outputs) and returns a :class:`MissionRun`: the results and the paths it wrote.

Nothing here computes anything of its own: a run through this API gives the ``results.json``
of the same run through the CLI.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from slam_uav.config import load_config
from slam_uav.errors import UserError
from slam_uav.world.world_spec import Obstacle, Wall, WorldSpec

WorldSource = str | Path | WorldSpec


@dataclass(frozen=True)
class MissionRun:
    """What :func:`run_mission` returns: ``results`` (the ``results.json`` dict) and the paths
    of the files it wrote (``None`` for one a run does not write, e.g. no map without SLAM)."""

    results: dict[str, Any]
    out_dir: Path
    results_json: Path
    trajectory_gt: Path
    trajectory_est: Path | None
    map_yaml: Path | None
    rrd: Path | None
    bag: Path | None = None

    def __getitem__(self, key: str) -> Any:
        """``run["coverage"]`` is ``run.results["coverage"]``."""
        return self.results[key]


def load_world(source: WorldSource) -> WorldSpec:
    """The world ``source`` names, ready to fly: a shipped world's name (``"map2"``), a world
    file, or a :class:`WorldSpec` (copied; its URDF generated into the cache when it has no
    up-to-date one). :class:`UserError` for an unknown name or a bad file."""
    from slam_uav.world.world_source import own_urdf, resolve_world

    if isinstance(source, WorldSpec):
        spec = source.model_copy(deep=True)
        own_urdf(spec)
        return spec
    if not isinstance(source, str | Path):
        raise UserError(
            f"world must be a name, a file path or a WorldSpec, not {type(source).__name__}"
        )
    return resolve_world(source)


def build_world(
    name: str,
    walls: Sequence[Wall | dict[str, Any]],
    obstacles: Sequence[Obstacle | dict[str, Any]] = (),
    *,
    description: str = "",
    wall_height_m: float = 2.5,
) -> WorldSpec:
    """A world written in code: ``walls`` and ``obstacles`` (models or their dicts, as in a
    spec YAML) with 10 start poses and UWB anchors placed as the importers place them (no
    scripted tour). :class:`UserError` for invalid geometry or no free space for the starts."""
    from pydantic import ValidationError

    from slam_uav.world.world_completion import complete_world

    try:
        wall_models = [Wall.model_validate(w) for w in walls]
        obstacle_models = [Obstacle.model_validate(o) for o in obstacles]
        spec, _ = complete_world(
            name,
            wall_models,
            obstacle_models,
            description=description,
            wall_height_m=wall_height_m,
        )
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"])
        raise UserError(f"world '{name}': {where + ': ' if where else ''}{err['msg']}") from None
    return load_world(spec)


def generate_world(
    seed: int, area_m2: float | None = None, obstacles: int | None = None
) -> WorldSpec:
    """The procedural world of ``seed`` (``slam-uav worlds generate``), by default the one
    ``bench nav --worlds generated:1:SEED`` flies (120 m², 4 obstacles, named ``gen_s<seed>``)."""
    from slam_uav.world.floorplan import generate_floor_plan
    from slam_uav.world.world_source import GENERATED_AREA_M2, GENERATED_OBSTACLES

    spec = generate_floor_plan(
        seed,
        GENERATED_AREA_M2 if area_m2 is None else area_m2,
        GENERATED_OBSTACLES if obstacles is None else obstacles,
        name=f"gen_s{seed}",
    )
    return load_world(spec)


def run_mission(
    world: WorldSource,
    nav: str = "target",
    start: int = 0,
    seed: int = 0,
    overrides: Sequence[str] = (),
    *,
    config: str | Path | None = None,
    out_dir: str | Path | None = None,
    rrd: bool | str | Path = False,
    bag: str | Path | None = None,
    max_time_s: float | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> MissionRun:
    """Fly one headless mission, as ``slam-uav run`` does, and write its outputs.

    ``world``: see :func:`load_world`. ``nav``: ``tour`` or a planner (a registered name or
    ``package.module:ClassName``). ``overrides``: ``"key=value"`` strings as for ``--set``,
    applied after ``config`` (a TOML/YAML file) and ``seed``; ``max_time_s`` sets
    ``mission.max_time_s``. ``out_dir`` defaults to the CLI's
    ``runs/WORLD-NAV-sSTART-seedSEED``. ``rrd``: False (no recording), True (``out_dir/run.rrd``)
    or a path. ``bag``: also write a ROS 2 bag (MCAP) there (``*.mcap``; ``slam-uav run
    --bag``). ``progress(t_sim, real_time_factor)`` is called once per sim second.
    :class:`UserError` for anything a user can get wrong, before any file is written."""
    from slam_uav import mission

    if isinstance(overrides, str):
        raise UserError("overrides must be a list of 'key=value' strings, not one string")
    sets = [f"seed={seed}", *overrides]
    if max_time_s is not None:
        sets.append(f"mission.max_time_s={max_time_s}")
    cfg = load_config(None if config is None else Path(config), sets)
    spec = load_world(world)
    if out_dir is None:
        label = nav.rpartition(":")[2]
        out_dir = Path("runs") / f"{spec.name}-{label}-s{start}-seed{seed}"
    out_dir = Path(out_dir)
    rrd_path = (out_dir / "run.rrd" if rrd else None) if isinstance(rrd, bool) else Path(rrd)
    report = None if progress is None else _progress_reporter(progress)
    bag_path = None if bag is None else Path(bag)
    outcome = mission.run_mission(spec, nav, start, cfg, out_dir, rrd_path, report, bag_path)
    est = outcome.estimator  # write_outputs writes the estimate and map only with keyframes
    has_map = est is not None and len(est.trajectory()) > 0
    return MissionRun(
        results=dict(outcome.results),
        out_dir=out_dir,
        results_json=out_dir / "results.json",
        trajectory_gt=out_dir / "trajectory_gt.tum",
        trajectory_est=out_dir / "trajectory_est.tum" if has_map else None,
        map_yaml=out_dir / "map.yaml" if has_map else None,
        rrd=rrd_path,
        bag=bag_path,
    )


def _progress_reporter(progress: Callable[[float, float], None]) -> Callable[[Any], None]:
    """The mission's status reports as the API's ``progress(t_sim s, real-time factor)``."""

    def report(status: Any) -> None:  # a slam_uav.mission.recording.MissionStatus
        progress(status.t_s, status.real_time_factor)

    return report
