"""The ``slam-uav`` command line (typer + rich).

User mistakes (unknown world/nav/config key, bad value, unwritable output) print one line
``slam-uav: error: ...`` and exit with code 2; a timed-out mission still exits 0. SIGINT or
SIGTERM stops ``slam-uav run`` after the current physics step: its outputs are written
(``reason: interrupted``), then the process ends by that signal, which the shell reports as
130 or 143 (so a shell loop stops too); a second signal abandons the run at once.

``--help`` answers fast: what a command needs (the config and its pydantic models, rich tables
and progress bars, the simulator) is imported inside the command, never at module level.
Every command's help ends with an example (``epilog``).
"""

from __future__ import annotations

import math
import numbers
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar

import typer
from rich.console import Console

from slam_uav.errors import UserError

if TYPE_CHECKING:
    from rich.progress import Progress

    from slam_uav.mission.interrupt import StopRequest
    from slam_uav.mission.recording import MissionStatus, ProgressCallback


def examples(*commands: str) -> str:
    """A command's help epilog: ``Example: CMD``, or ``Examples:`` and one command a line."""
    if len(commands) == 1:
        return f"Example: {commands[0]}"
    return "Examples:\n" + "\n".join(f"  {c}" for c in commands)


app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Indoor quadrotor exploration in PyBullet with KISS-ICP + GTSAM SLAM.",
    epilog=examples(
        "slam-uav worlds",
        "slam-uav run --world small --nav target --max-time 60",
        "slam-uav CMD --help (a command's options, with an example)",
    ),
)
console = Console(stderr=True)
out_console = Console()


def _print_version(value: bool) -> None:
    """``--version``: ``slam-uav VERSION``, and the git commit of the source tree if known."""
    if not value:
        return
    from slam_uav.provenance import git_commit, package_version

    commit = git_commit()
    line = f"slam-uav {package_version()}" + (f" (git {commit})" if commit else "")
    out_console.print(line, markup=False, highlight=False)
    raise typer.Exit()


@app.callback()
def app_options(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            callback=_print_version,
            is_eager=True,
            help="print the version (and the git commit) and exit",
        ),
    ] = False,
) -> None:
    """Options of slam-uav itself (before a command)."""


worlds_app = typer.Typer(
    help="List the bundled worlds, describe any world (name or file), generate floor plans."
)
app.add_typer(worlds_app, name="worlds")


@worlds_app.callback(
    invoke_without_command=True,
    epilog=examples("slam-uav worlds", "slam-uav worlds --describe map2"),
)
def worlds_cmd(
    ctx: typer.Context,
    describe: Annotated[
        str | None,
        typer.Option(
            help="describe this world: a name, world spec YAML, HouseExpo JSON or map_server YAML"
        ),
    ] = None,
    write_spec: Annotated[
        Path | None, typer.Option(help="with --describe: write the world's spec YAML here")
    ] = None,
) -> None:
    """List the bundled worlds (free area, obstacles, anchors, start poses), or --describe one."""
    if ctx.invoked_subcommand is not None:
        return
    if write_spec is not None and describe is None:
        raise UserError("--write-spec needs --describe WORLD")
    if describe is not None:
        _describe_world(describe, write_spec)
        return
    from rich.table import Table

    from slam_uav.world.truth_map import free_area_m2
    from slam_uav.world.world_spec import list_world_names, load_world_spec

    table = Table(title="slam_uav worlds")
    for col in ("name", "free area m²", "obstacles", "anchors", "starts", "tour m"):
        table.add_column(col, justify="left" if col == "name" else "right")
    for name in list_world_names():
        spec = load_world_spec(name)
        table.add_row(
            name,
            f"{free_area_m2(spec):.1f}",
            str(len(spec.obstacles)),
            str(len(spec.anchors)),
            str(len(spec.starts)),
            f"{spec.tour_length_m():.0f}",
        )
    out_console.print(table)


def _describe_world(world: str, write_spec: Path | None) -> None:
    """Print what ``world`` was built into; write its spec YAML to ``write_spec`` if given."""
    from rich.table import Table

    from slam_uav.world.truth_map import free_area_m2
    from slam_uav.world.world_completion import PASSAGE_CLEARANCE_M, navigable_space
    from slam_uav.world.world_source import resolve_world, world_kind
    from slam_uav.world.world_source import write_spec as write

    kind = world_kind(world)
    spec = resolve_world(world)
    nav = navigable_space(spec.solids())
    table = Table(title=f"world {spec.name}", show_header=False)
    rows = [
        ("source", f"{kind}: {world}"),
        ("description", spec.description),
        ("free area m²", f"{free_area_m2(spec):.1f}"),
        (
            f"free space with {PASSAGE_CLEARANCE_M:g} m clearance",
            f"{nav.region.sum() * nav.resolution_m**2:.1f} m² in the largest of "
            f"{nav.components} pieces",
        ),
        ("walls (bodies)", f"{len(spec.walls)} ({len(spec.wall_boxes())} boxes)"),
        ("obstacles", str(len(spec.obstacles))),
        ("anchors", str(len(spec.anchors))),
        ("starts", " ".join(f"({s.x:g}, {s.y:g}, {s.yaw_deg:g}°)" for s in spec.starts)),
        ("tour m", f"{spec.tour_length_m():.0f}" if spec.tour else "none"),
        ("urdf", str(spec.urdf_file)),
    ]
    for key, value in rows:
        table.add_row(key, value)
    out_console.print(table)
    if write_spec is not None:
        written = write(spec, write_spec)
        out_console.print(f"wrote {write_spec} (world '{written.name}', loads with --world)")


@worlds_app.command(
    "generate", epilog=examples("slam-uav worlds generate --out my_plan.yaml --seed 3 --area 150")
)
def worlds_generate_cmd(
    out: Annotated[Path, typer.Option(help="spec YAML to write (its stem names the world)")],
    seed: Annotated[int, typer.Option(help="random seed; the same seed gives the same plan")] = 0,
    area: Annotated[float, typer.Option(help="building footprint, m²")] = 120.0,
    obstacles: Annotated[int, typer.Option(help="free-standing obstacles")] = 4,
) -> None:
    """A procedural multi-room floor plan (rooms, doors, corridors, islands, obstacles)."""
    from slam_uav.world.floorplan import generate_floor_plan
    from slam_uav.world.world_source import write_spec

    spec = generate_floor_plan(seed, area, obstacles, name=_world_name_of(out))
    write_spec(spec, out)
    out_console.print(f"wrote {out}: {spec.description}, {len(spec.anchors)} anchors")


def _world_name_of(path: Path) -> str:
    from slam_uav.world.world_source import check_spec_path

    check_spec_path(path)
    return path.stem


VehiclesOption = Annotated[
    int,
    typer.Option(
        help="quadrotors flying together (1-8); their starts: --starts, else --start and "
        "then the world's starts farthest from those chosen"
    ),
]
StartsOption = Annotated[
    str | None, typer.Option(help="comma-separated start indices, one per vehicle")
]
FaultOption = Annotated[
    list[str] | None,
    typer.Option(
        "--fault",
        help="inject a fault KIND@T[:ARGS] (repeatable), e.g. lidar_blackout@40:3 (3 s from "
        "t = 40 s), anchor_outage@60:0.5 (half the anchors), wind@0:1.0 (1 m/s)",
    ),
]
BagOption = Annotated[
    Path | None, typer.Option(help="also write a ROS 2 bag of the run (MCAP, FILE.mcap)")
]


@app.command(
    "run",
    epilog=examples(
        "slam-uav run --world small --nav target --max-time 60",
        "slam-uav run --world map2 --vehicles 2 --starts 0,5 --no-rrd",
    ),
)
def run_cmd(
    world: Annotated[
        str, typer.Option(help="world name (`slam-uav worlds`) or spec path")
    ] = "map2",
    nav: Annotated[
        str,
        typer.Option(
            help="navigation: tour or a planner (`slam-uav planners`): target, wall, explore, "
            "an installed plugin's name, or package.module:ClassName"
        ),
    ] = "target",
    start: Annotated[int, typer.Option(help="start pose index (0-9)")] = 0,
    seed: Annotated[int, typer.Option(help="random seed; the same seed gives the same run")] = 0,
    vehicles: VehiclesOption = 1,
    starts: StartsOption = None,
    out: Annotated[
        Path | None, typer.Option(help="output folder [runs/WORLD-NAV-sSTART-seedSEED]")
    ] = None,
    rrd: Annotated[Path | None, typer.Option(help="rerun recording file [OUT/run.rrd]")] = None,
    no_rrd: Annotated[bool, typer.Option("--no-rrd", help="do not record")] = False,
    bag: BagOption = None,
    max_time: Annotated[
        float | None, typer.Option(help="sim-time limit, s (mission.max_time_s)")
    ] = None,
    config: Annotated[Path | None, typer.Option(help="TOML or YAML config file")] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="override a config value: key=value")
    ] = None,
    fault: FaultOption = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="no progress display")] = False,
) -> None:
    """Fly one headless mission and write results.json, trajectories and run.rrd."""
    from slam_uav.config import load_config
    from slam_uav.mission import run_mission

    overrides = [f"seed={seed}", *(set_ or [])]
    if max_time is not None:
        overrides.append(f"mission.max_time_s={max_time}")
    cfg = load_config(config, overrides, fault or [])
    team = _team_starts(world, start, vehicles, starts)
    if team is not None:
        if bag is not None:
            raise UserError("--bag records one vehicle: not with --vehicles or --starts")
        _run_team(world, nav, team, cfg, out, (rrd, no_rrd), quiet)
        return
    out_dir = out if out is not None else _run_dir(world, nav, start, seed)
    rrd_path = None if no_rrd else (rrd if rrd is not None else out_dir / "run.rrd")
    outcome, stop = _with_mission_progress(
        f"{Path(world).stem} {nav}",
        cfg.mission.time_limit_for(Path(world).stem),
        quiet,
        lambda report, stop: run_mission(
            world, nav, start, cfg, out_dir, rrd_path, report, bag, stop
        ),
    )
    _print_summary(f"mission {out_dir}", outcome.results, RUN_SUMMARY_KEYS)
    wrote = [p for p in (rrd_path, bag) if p is not None]
    out_console.print(f"wrote {out_dir / 'results.json'}" + "".join(f", {p}" for p in wrote))
    _exit_if_interrupted(stop)


def _team_starts(world: str, start: int, vehicles: int, starts: str | None) -> list[int] | None:
    """The team's starts (None: one vehicle, today's run)."""
    from slam_uav.mission.team_mission import spread_starts
    from slam_uav.world.world_source import resolve_world

    if starts is None:
        if vehicles == 1:
            return None
        return spread_starts(resolve_world(world), vehicles, start)
    try:
        chosen = [int(s) for s in starts.split(",") if s.strip()]
    except ValueError:
        raise UserError(f"--starts takes comma-separated start indices, got '{starts}'") from None
    if vehicles not in (1, len(chosen)):
        raise UserError(f"--vehicles {vehicles} with {len(chosen)} --starts")
    return None if len(chosen) == 1 and chosen == [start] else chosen


def _run_team(
    world: str,
    nav: str,
    starts: list[int],
    cfg,
    out: Path | None,
    recording: tuple[Path | None, bool],
    quiet: bool,
) -> None:
    """Fly a team mission, print its summary (a line per vehicle too); ``recording``: the
    --rrd path (default OUT/run.rrd) and --no-rrd."""
    from slam_uav.mission.outputs import run_team_mission

    label = "-".join(map(str, starts))
    out_dir = (
        out
        if out is not None
        else _run_dir(world, nav, starts[0], cfg.seed).with_name(
            f"{Path(world).stem}-{nav.rpartition(':')[2]}-team{label}-seed{cfg.seed}"
        )
    )
    rrd, no_rrd = recording
    rrd_path = None if no_rrd else (rrd if rrd is not None else out_dir / "run.rrd")
    outcome, stop = _with_mission_progress(
        f"{Path(world).stem} {nav} x{len(starts)}",
        cfg.mission.time_limit_for(Path(world).stem),
        quiet,
        lambda report, stop: run_team_mission(
            world, nav, starts, cfg, out_dir, rrd_path, report, stop
        ),
    )
    r = outcome.results
    _print_summary(f"team mission {out_dir}", r, (*RUN_SUMMARY_KEYS, *TEAM_SUMMARY_KEYS))
    for u in r["uav"]:
        out_console.print(vehicle_line(u), markup=False, highlight=False)
    out_console.print(f"wrote {out_dir / 'results.json'}" + (f", {rrd_path}" if rrd_path else ""))
    _exit_if_interrupted(stop)


def _run_dir(world: str, nav: str, start: int, seed: int) -> Path:
    """The default output folder of a run: ``runs/WORLD-NAV-sSTART-seedSEED``."""
    nav_label = nav.rpartition(":")[2]  # package.module:ClassName -> ClassName
    return Path("runs") / f"{Path(world).stem}-{nav_label}-s{start}-seed{seed}"


RUN_SUMMARY_KEYS = (
    "world", "nav", "start", "seed", "completed", "reason", "sim_time_s", "distance_m",
    "coverage", "collisions", "stops", "ate_rmse_m", "wall_time_s", "real_time_factor",
)  # fmt: skip
"""The results.json keys `slam-uav run` prints."""
TEAM_SUMMARY_KEYS = ("vehicles", "starts", "t95_s", "min_separation_m", "overlap_rate", "comms")


def format_value(value: Any, nested: bool = False) -> str:
    """A results.json value as the summary tables show it: strings plain, null ``—``,
    booleans yes/no, integers whole, other numbers to 4 significant digits (fixed-point from
    1e-4 to 1e4, whole above), lists ``a, b`` and dicts ``key: value, ...`` (bracketed when
    ``nested`` in another), empty ones ``none``. Units are the key's (``_m``, ``_s``...)."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return _format_float(float(value))
    if isinstance(value, str):
        return value
    if isinstance(value, dict | list | tuple) and not value:
        return "none"
    if isinstance(value, dict):
        text = ", ".join(f"{k}: {format_value(v, True)}" for k, v in value.items())
        return f"{{{text}}}" if nested else text
    if isinstance(value, list | tuple):
        text = ", ".join(format_value(v, True) for v in value)
        return f"[{text}]" if nested else text
    return str(value)


def _format_float(x: float) -> str:
    """4 significant digits; whole from 1e4 on; ``nan``, ``inf``, ``-inf`` as such."""
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    if abs(x) >= 1e4:
        return f"{x:.0f}"
    return f"{x:.4g}"


def _quantity(value: Any, unit: str) -> str:
    """``value unit``, or ``—`` for a missing value."""
    return "—" if value is None else f"{format_value(value)} {unit}"


def vehicle_line(u: dict[str, Any]) -> str:
    """One vehicle of a team run (a ``uav`` block of results.json) as one line."""
    return (
        f"uav{u['index']} start {u['start']}: {_quantity(u['distance_m'], 'm')}, "
        f"{format_value(u['collisions'])} collisions, ATE {_quantity(u['ate_rmse_m'], 'm')}, "
        f"planner ended: {u['end_reason'] or 'no'}"
    )


def _print_summary(title: str, results: dict[str, Any], keys: tuple[str, ...]) -> None:
    """``keys`` of ``results`` as a two-column table (missing keys: ``—``)."""
    from rich.table import Table

    table = Table(title=title, show_header=False)
    for key in keys:
        table.add_row(key, format_value(results.get(key)))
    out_console.print(table)


def status_fields(status: MissionStatus | None) -> dict[str, str]:
    """The progress bar's text fields for a mission's status (blank before the first)."""
    if status is None:
        return {"coverage": "", "state": "", "rtf": ""}
    coverage = (
        "no coverage yet"  # no map aligned with the world measured yet
        if status.coverage is None
        else f"coverage {100 * status.coverage:.0f}%"
    )
    return {
        "coverage": coverage,
        "state": status.state,
        "rtf": f"{status.real_time_factor:.1f}x real time",
    }


T = TypeVar("T")


def _with_mission_progress(
    label: str,
    total_s: float,
    quiet: bool,
    fly: Callable[[ProgressCallback, StopRequest], T],
) -> tuple[T, StopRequest]:
    """``fly(report, stop)`` under a progress bar (none with ``quiet`` or off a terminal) of
    sim time done of ``total_s`` (s), coverage, the vehicles' state and the real-time factor,
    with SIGINT and SIGTERM turned into ``stop`` (:mod:`slam_uav.mission.interrupt`)."""
    from slam_uav.mission.interrupt import stop_on_signals

    progress = _mission_progress(disable=quiet or not console.is_terminal)
    with progress, stop_on_signals() as stop:
        task = progress.add_task(label, total=total_s, **status_fields(None))

        def report(status: MissionStatus) -> None:
            progress.update(task, completed=status.t_s, **status_fields(status))

        return fly(report, stop), stop


def _exit_if_interrupted(stop: StopRequest) -> None:
    """After a run a signal stopped (its outputs written): say so, exit 128 + the signal."""
    if stop.requested:
        import signal

        name = signal.Signals(stop.signum).name
        console.print(f"slam-uav: interrupted by {name}; the outputs hold the run so far")
        raise typer.Exit(stop.exit_code)


def _mission_progress(disable: bool) -> Progress:
    """The progress bar of one mission: sim time done of the limit, coverage, the vehicles'
    state, the real-time factor."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("sim {task.completed:.0f}/{task.total:.0f} s"),
        TextColumn("{task.fields[coverage]}", markup=False),
        TextColumn("{task.fields[state]}", markup=False),
        TextColumn("{task.fields[rtf]}", markup=False),
        TimeElapsedColumn(),
        console=console,
        disable=disable,
        transient=True,
    )


@app.command("planners", epilog=examples("slam-uav planners"))
def planners_cmd() -> None:
    """List the registered planners: the built-ins and the entry points `slam_uav.planners`."""
    from rich.table import Table

    from slam_uav.nav.registry import ENTRY_POINT_GROUP, describe, registered

    table = Table(title="slam_uav planners (--nav NAME, or --nav package.module:ClassName)")
    for col in ("name", "config section", "source", "class", "description"):
        table.add_column(col)
    for entry in registered().values():
        section, summary = describe(entry)
        table.add_row(entry.name, section, entry.source, entry.target, summary)
    out_console.print(table)
    out_console.print(
        f"tour (the world's scripted tour) is not a planner; plugins register in the "
        f"entry-point group '{ENTRY_POINT_GROUP}'",
        markup=False,
        highlight=False,
    )


BENCH_NAV_EXAMPLE = (
    "slam-uav bench nav --worlds small --navs target,wall --starts 0-2 "
    "--set mission.max_time_s=120 --out runs/bench-small"
)
bench_app = typer.Typer(
    no_args_is_help=True,
    help="Sweeps over worlds, seeds and variants.",
    epilog=examples(BENCH_NAV_EXAMPLE),
)
app.add_typer(bench_app, name="bench")


EXECUTOR_HELP = "where runs execute: local (process pool) or ray (a Ray cluster)"
WORLDS_HELP = (
    "comma-separated worlds: names, world spec / map_server .yaml or HouseExpo .json paths, "
    "and generated:N[:SEED] (N generated floor plans, written into OUT/worlds)"
)
# options shared by the bench commands
JobsOption = Annotated[int, typer.Option(help="worker processes / Ray CPUs [cores]")]
SetEveryRunOption = Annotated[
    list[str] | None, typer.Option("--set", help="config override for every run: key=value")
]
FaultEveryRunOption = Annotated[
    list[str] | None,
    typer.Option(
        "--fault", help="inject a fault in every run, KIND@T[:ARGS] (repeatable; as for run)"
    ),
]
ExecutorOption = Annotated[str, typer.Option(help=EXECUTOR_HELP)]
AddressOption = Annotated[str | None, typer.Option(help="Ray cluster address (HOST:PORT or auto)")]
RetryFailedOption = Annotated[bool, typer.Option("--retry-failed", help="rerun failed runs")]


def _sweep_progress(label: str) -> Progress:
    """The progress bar of a sweep: runs done of all, and the last run's outcome."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn(f"[bold]{label}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TextColumn("{task.fields[last]}"),
        TimeElapsedColumn(),
        console=console,
    )


def _stored_sweep(
    specs: list,
    out: Path,
    jobs: int,
    executor: str,
    address: str | None,
    retry_failed: bool,
    label: str,
) -> list[dict]:
    """Run ``specs`` through the result store in ``out/store`` with a progress bar, print what
    the sweep did; the ok runs' results."""
    from slam_uav.bench.folder import check_executor, run_stored_sweep

    check_executor(executor, address)
    progress = _sweep_progress(label)
    with progress:
        task = progress.add_task(label, total=len(specs), last="")

        def done(spec, status: str) -> None:
            progress.update(
                task,
                advance=1,
                last=f"{spec.world} {spec.algorithm} start {spec.start} seed {spec.seed}: {status}",
            )

        report, runs = run_stored_sweep(specs, out, jobs, executor, address, retry_failed, done)
    console.print(
        f"{label}: {report.ran} ran ({report.failed} failed), {report.reused} from the store, "
        f"{report.skipped_failed} failed before (--retry-failed reruns them), "
        f"{report.corrupt} corrupt records rerun",
        markup=False,
        highlight=False,
    )
    if report.lost:
        console.print(
            f"{label}: {report.lost} runs lost their worker once (retried alone)", markup=False
        )
    return runs


@bench_app.command(
    "slam",
    epilog=examples("slam-uav bench slam --worlds small --seeds 0,1 --out runs/bench-slam-small"),
)
def bench_slam_cmd(
    worlds: Annotated[str, typer.Option(help=WORLDS_HELP)] = "map1,map2",
    seeds: Annotated[str, typer.Option(help="comma-separated seeds")] = "0,1,2",
    jobs: JobsOption = 0,
    out: Annotated[Path, typer.Option(help="output folder")] = Path("runs/bench-slam"),
    set_: SetEveryRunOption = None,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    retry_failed: RetryFailedOption = False,
) -> None:
    """SLAM accuracy: odometry, trilateration, fused, fused + loop closures, heavy faults."""
    from slam_uav.bench.plans import slam_specs
    from slam_uav.bench.report import slam_report

    specs = slam_specs(worlds, seeds, tuple(set_ or []), out)
    runs = _stored_sweep(specs, out, jobs, executor, address, retry_failed, "bench slam")
    out_console.print(slam_report(runs, out))
    out_console.print(f"wrote {out}/results.csv, results.parquet, table.md, position_error.png")


BENCH_LASER_EXAMPLE = (
    "slam-uav bench laser ../shared/datasets/slam_benchmark/intel.bag "
    "../shared/datasets/slam_benchmark/aces.bag --out runs/bench-laser"
)


@bench_app.command("laser", epilog=examples(BENCH_LASER_EXAMPLE))
def bench_laser_cmd(
    logs: Annotated[list[Path], typer.Argument(help="2D LIDAR logs (bags or CARMEN logs)")],
    relations: Annotated[
        list[Path] | None,
        typer.Option(help="a .relations file per log, in order [LOG's <stem>.relations]"),
    ] = None,
    kiss: Annotated[bool, typer.Option(help="also replay with the KISS-ICP front end")] = True,
    out: Annotated[Path, typer.Option(help="output folder")] = Path("runs/bench-laser"),
) -> None:
    """The laser-log SLAM on several logs, tabulated beside the published figures."""
    from slam_uav.bench.laser import bench_laser

    table = bench_laser(logs, out, relations, kiss, say=lambda text: console.print(text))
    out_console.print(table, markup=False)
    out_console.print(f"wrote {out / 'table.md'}")


@bench_app.command("nav", epilog=examples(BENCH_NAV_EXAMPLE))
def bench_nav_cmd(
    worlds: Annotated[str, typer.Option(help=WORLDS_HELP)] = "map1,map2",
    navs: Annotated[
        str, typer.Option(help="comma-separated algorithms: target, wall, explore")
    ] = "target,wall,explore",
    starts: Annotated[str, typer.Option(help="start indices, e.g. 0-9 or 0,2,4")] = "0-9",
    seeds: Annotated[str, typer.Option(help="comma-separated seeds")] = "0",
    vehicles: Annotated[
        str,
        typer.Option(
            help="comma-separated team sizes, e.g. 1,2,3,4 (a team flies from each start and "
            "the starts farthest from it; the table gains the speed-up against 1)"
        ),
    ] = "1",
    jobs: JobsOption = 0,
    out: Annotated[Path, typer.Option(help="output folder")] = Path("runs/bench-nav"),
    set_: SetEveryRunOption = None,
    fault: FaultEveryRunOption = None,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    retry_failed: RetryFailedOption = False,
) -> None:
    """Navigation: worlds x algorithms x start positions x seeds, as in the paper's Tables 1-2."""
    from slam_uav.bench.plans import nav_specs
    from slam_uav.bench.report import nav_report

    faults = tuple(fault or [])
    specs = nav_specs(worlds, navs, starts, seeds, tuple(set_ or []), out, vehicles, faults)
    runs = _stored_sweep(specs, out, jobs, executor, address, retry_failed, "bench nav")
    out_console.print(nav_report(runs, out))
    out_console.print(f"wrote {out}/results.csv, results.parquet, table.md and per-world figures")


@app.command("report", epilog=examples("slam-uav report runs/bench-small"))
def report_cmd(
    folder: Annotated[Path, typer.Argument(help="a bench output folder (with store/)")],
) -> None:
    """Rebuild table.md, the CSV/Parquet files and the figures from a sweep's result store."""
    from slam_uav.bench.folder import stored_runs
    from slam_uav.bench.report import report_of

    stored = stored_runs(folder)
    if not stored.from_manifests:
        console.print("report: no sweep manifest, reporting every stored run", markup=False)
    if stored.corrupt:
        console.print(
            f"report: {stored.corrupt} corrupt records ignored (rerun the sweep to redo them)",
            markup=False,
        )
    if not stored.by_kind:
        raise UserError(f"the store in {folder} holds no finished run")
    for kind, runs in stored.by_kind.items():
        out_console.print(report_of(kind, runs, folder))
    out_console.print(f"wrote the report files into {folder}")


PLAZA_EXAMPLE = "slam-uav replay plaza ../shared/datasets/plaza2/Plaza2 --out runs/plaza2"
replay_app = typer.Typer(
    no_args_is_help=True,
    help="The estimator on recorded datasets.",
    epilog=examples(PLAZA_EXAMPLE),
)
app.add_typer(replay_app, name="replay")


@replay_app.command("plaza", epilog=examples(PLAZA_EXAMPLE))
def replay_plaza_cmd(
    prefix: Annotated[
        str, typer.Argument(help="dataset prefix, e.g. ../shared/datasets/plaza2/Plaza2")
    ],
    out: Annotated[Path | None, typer.Option(help="output folder [runs/replay-NAME]")] = None,
    config: Annotated[
        Path | None, typer.Option(help="TOML or YAML config file (its replay section)")
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set", help="override a config value: key=value, e.g. replay.init_window_m=30"
        ),
    ] = None,
) -> None:
    """Range-only SLAM on a Plaza dataset (PREFIX_DR.txt, PREFIX_TD.txt, PREFIX_.mat)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from slam_uav.config import load_config
    from slam_uav.mission.replay import run_plaza_replay

    options = load_config(config, set_ or []).replay
    out_dir = out if out is not None else Path("runs") / f"replay-{Path(prefix).name}"
    progress = Progress(
        TextColumn("[bold]replay"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} keyframes"),
        TimeElapsedColumn(),
        console=console,
        disable=not console.is_terminal,
        transient=True,
    )
    with progress:
        task = progress.add_task("replay", total=None)

        def report(done: int, total: int) -> None:
            progress.update(task, completed=done, total=total)

        res = run_plaza_replay(prefix, out_dir, progress=report, options=options)
    keys = ("ate_rmse_m", "ate_online_rmse_m", "ate_dead_reckoning_rmse_m")
    _print_summary(f"replay {prefix}", res, keys)
    out_console.print(f"wrote {out_dir / 'results.json'}")


@replay_app.command(
    "bag", epilog=examples("slam-uav replay bag runs/small.mcap --out runs/replay-small")
)
def replay_bag_cmd(
    bag: Annotated[Path, typer.Argument(help="a ROS 2 bag: FILE.mcap (or a rosbag2 folder)")],
    out: Annotated[Path | None, typer.Option(help="output folder [runs/replay-NAME]")] = None,
    config: Annotated[
        Path | None, typer.Option(help="TOML or YAML config file (its slam and grid sections)")
    ] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="override a config value: key=value")
    ] = None,
) -> None:
    """The estimator on a ROS 2 bag with /scan and /imu (and /altitude, /uwb, /uwb/anchors)."""
    from slam_uav.config import load_config
    from slam_uav.mission.bag_replay import run_bag_replay

    cfg = load_config(config, set_ or [])
    out_dir = out if out is not None else Path("runs") / f"replay-{bag.stem}"
    res = run_bag_replay(bag, out_dir, cfg)
    keys = ("scans_used", "keyframes", "loop_closures", "map_frame", "ate_rmse_m")
    _print_summary(f"replay {bag}", res, (*keys, "real_time_factor"))
    out_console.print(f"wrote {out_dir / 'results.json'}")


LASER_EXAMPLE = (
    "slam-uav replay laser ../shared/datasets/slam_benchmark/aces.bag "
    "--relations ../shared/datasets/slam_benchmark/aces.relations --out runs/aces"
)


@replay_app.command("laser", epilog=examples(LASER_EXAMPLE))
def replay_laser_cmd(
    log: Annotated[Path, typer.Argument(help="a ROS 1 / ROS 2 bag or a CARMEN log (.log, .gz)")],
    relations: Annotated[
        Path | None, typer.Option(help="the benchmark's .relations file: score the trajectory")
    ] = None,
    odometry: Annotated[
        str, typer.Option(help="wheel: the log's odometry is the front end's prior; none")
    ] = "wheel",
    scan_matcher: Annotated[
        str, typer.Option(help="line: point-to-line scan-to-submap; kiss: KISS-ICP")
    ] = "line",
    scan_topic: Annotated[str, typer.Option(help="a bag's LaserScan topic")] = "/scan",
    odom_topic: Annotated[str, typer.Option(help="a bag's Odometry topic")] = "/odom",
    out: Annotated[Path | None, typer.Option(help="output folder [runs/replay-NAME]")] = None,
    rrd: Annotated[bool, typer.Option(help="write run.rrd")] = True,
) -> None:
    """2D LIDAR SLAM on a robot's log (scans + wheel odometry), scored on relations if given."""
    from slam_uav.mission.laser_replay import LaserReplayOptions, run_laser_replay

    if odometry not in ("wheel", "none"):
        raise UserError(f"--odometry must be wheel or none, not {odometry!r}")
    if scan_matcher not in ("line", "kiss"):
        raise UserError(f"--scan-matcher must be line or kiss, not {scan_matcher!r}")
    options = LaserReplayOptions(odometry, scan_matcher, scan_topic, odom_topic, rrd)
    out_dir = out if out is not None else Path("runs") / f"replay-{log.stem}"
    res = _with_progress(
        "replay", "scans", lambda report: run_laser_replay(log, out_dir, relations, options, report)
    )
    keys = ("scans", "keyframes", "loop_closures", "trans_error_m_mean", "trans_error_m_std")
    keys += ("rot_error_deg_mean", "rot_error_deg_std", "relations_used", "real_time_factor")
    _print_summary(f"replay {log}", res, tuple(k for k in keys if k in res))
    out_console.print(f"wrote {out_dir / 'results.json'}")


def _with_progress(label: str, unit: str, work: Callable[[Callable[[int, int], None]], Any]) -> Any:
    """Run ``work(report)`` under a progress bar (shown on a terminal only)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    progress = Progress(
        TextColumn(f"[bold]{label}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} " + unit),
        TimeElapsedColumn(),
        console=console,
        disable=not console.is_terminal,
        transient=True,
    )
    with progress:
        task = progress.add_task(label, total=None)
        return work(lambda done, total: progress.update(task, completed=done, total=total))


def _print_help_directly(command: Any, args: list[str]) -> bool:
    """``slam-uav [GROUP ...] COMMAND --help``: print that command's help without parsing
    the groups above it (typer validates their unset options through pydantic, ~0.1 s of
    imports); False (typer parses) when anything else comes before ``--help``."""
    if "--help" not in args:
        return False
    ctx = command.context_class(command, info_name="slam-uav")
    for word in args[: args.index("--help")]:
        sub = ctx.command.get_command(ctx, word) if hasattr(ctx.command, "get_command") else None
        if sub is None:  # an option or a value: not a plain help request
            return False
        ctx = sub.context_class(sub, info_name=word, parent=ctx)
    typer.echo(ctx.get_help(), color=ctx.color)
    return True


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the typer app, turning user errors into one line and exit code 2."""
    command = typer.main.get_command(app)
    args = sys.argv[1:] if argv is None else list(argv)
    if _print_help_directly(command, args):
        return 0
    try:
        code = command.main(args=args, prog_name="slam-uav", standalone_mode=False)
    except UserError as exc:
        message = " ".join(str(exc).splitlines())  # one line, whatever a name in it holds
        console.print(f"slam-uav: error: {message}", markup=False, highlight=False, soft_wrap=True)
        return 2
    except typer.Abort:
        console.print("slam-uav: aborted", markup=False)
        return 130
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except Exception as exc:
        # typer vendors click (typer._click) in recent versions: match its UsageError by name
        if not any(cls.__name__ == "UsageError" for cls in type(exc).__mro__):
            raise
        message = exc.format_message().replace("\n", " ")
        console.print(f"slam-uav: error: {message}", markup=False, highlight=False, soft_wrap=True)
        return 2
    return code if isinstance(code, int) else 0  # a command's typer.Exit(code) comes back here


def entry() -> None:
    """Console-script entry point: exit with :func:`main`'s code; after a run that SIGINT or
    SIGTERM stopped (130, 143) end by that signal, as Python does after an unhandled
    KeyboardInterrupt, so that a shell loop around the command stops as well."""
    code = main()
    signum = {130: 2, 143: 15}.get(code)
    if signum is not None:
        import os
        import signal

        sys.stdout.flush()
        sys.stderr.flush()
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
    sys.exit(code)


if __name__ == "__main__":
    entry()
