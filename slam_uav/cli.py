"""The ``slam-uav`` command line (typer + rich).

User mistakes (unknown world/nav/config key, bad value, unwritable output) print one line
``slam-uav: error: ...`` and exit with code 2; a timed-out mission still exits 0.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from slam_uav.config import load_config
from slam_uav.errors import UserError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Indoor quadrotor exploration in PyBullet with KISS-ICP + GTSAM SLAM.",
)
console = Console(stderr=True)
out_console = Console()


worlds_app = typer.Typer(
    help="List the bundled worlds, describe any world (name or file), generate floor plans."
)
app.add_typer(worlds_app, name="worlds")


@worlds_app.callback(invoke_without_command=True)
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


@worlds_app.command("generate")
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


@app.command("run")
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
    out: Annotated[
        Path | None, typer.Option(help="output folder [runs/WORLD-NAV-sSTART-seedSEED]")
    ] = None,
    rrd: Annotated[Path | None, typer.Option(help="rerun recording file [OUT/run.rrd]")] = None,
    no_rrd: Annotated[bool, typer.Option("--no-rrd", help="do not record")] = False,
    max_time: Annotated[
        float | None, typer.Option(help="sim-time limit, s (mission.max_time_s)")
    ] = None,
    config: Annotated[Path | None, typer.Option(help="TOML or YAML config file")] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="override a config value: key=value")
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="no progress display")] = False,
) -> None:
    """Fly one headless mission and write results.json, trajectories and run.rrd."""

    from slam_uav.mission import run_mission

    overrides = [f"seed={seed}", *(set_ or [])]
    if max_time is not None:
        overrides.append(f"mission.max_time_s={max_time}")
    cfg = load_config(config, overrides)
    nav_label = nav.rpartition(":")[2]  # package.module:ClassName -> ClassName
    out_dir = (
        out
        if out is not None
        else Path("runs") / f"{Path(world).stem}-{nav_label}-s{start}-seed{seed}"
    )
    rrd_path = None if no_rrd else (rrd if rrd is not None else out_dir / "run.rrd")

    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("sim {task.completed:.0f}/{task.total:.0f} s"),
        TextColumn("{task.fields[rtf]}"),
        TimeElapsedColumn(),
        console=console,
        disable=quiet or not console.is_terminal,
        transient=True,
    )
    with progress:
        task = progress.add_task(
            f"{Path(world).stem} {nav}", total=cfg.mission.time_limit_for(Path(world).stem), rtf=""
        )

        def report(t: float, rtf: float) -> None:
            progress.update(task, completed=t, rtf=f"{rtf:.1f}x real time")

        outcome = run_mission(world, nav, start, cfg, out_dir, rrd_path, report)
    res = outcome.results
    keys = (
        "world",
        "nav",
        "start",
        "seed",
        "completed",
        "reason",
        "sim_time_s",
        "distance_m",
        "coverage",
        "collisions",
        "stops",
        "ate_rmse_m",
        "wall_time_s",
        "real_time_factor",
    )
    table = Table(title=f"mission {out_dir}", show_header=False)
    for key in keys:
        table.add_row(key, json.dumps(res.get(key)))
    out_console.print(table)
    out_console.print(f"wrote {out_dir / 'results.json'}" + (f", {rrd_path}" if rrd_path else ""))


@app.command("planners")
def planners_cmd() -> None:
    """List the registered planners: the built-ins and the entry points `slam_uav.planners`."""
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


bench_app = typer.Typer(no_args_is_help=True, help="Sweeps over worlds, seeds and variants.")
app.add_typer(bench_app, name="bench")


def _int_list(text: str, what: str) -> list[int]:
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UserError(
            f"{what} must be a comma-separated list of integers, got '{text}'"
        ) from None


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
ExecutorOption = Annotated[str, typer.Option(help=EXECUTOR_HELP)]
AddressOption = Annotated[str | None, typer.Option(help="Ray cluster address (HOST:PORT or auto)")]
RetryFailedOption = Annotated[bool, typer.Option("--retry-failed", help="rerun failed runs")]


def _stored_sweep(
    specs: list,
    out: Path,
    jobs: int,
    executor: str,
    address: str | None,
    retry_failed: bool,
    label: str,
) -> list[dict]:
    """Run ``specs`` through the result store in ``out/store``; the ok runs' results."""
    import os

    from slam_uav.bench.store import ResultStore
    from slam_uav.bench.sweep import EXECUTORS, run_sweep

    if executor not in EXECUTORS:
        raise UserError(f"unknown executor '{executor}' (known: {', '.join(EXECUTORS)})")
    if address is not None and executor != "ray":
        raise UserError("--address is for --executor ray")
    store = ResultStore(out / "store")
    n_jobs = jobs if jobs > 0 else (os.cpu_count() or 1)
    progress = Progress(
        TextColumn(f"[bold]{label}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TextColumn("{task.fields[last]}"),
        TimeElapsedColumn(),
        console=console,
    )
    with progress:
        task = progress.add_task(label, total=len(specs), last="")

        def done(spec, status: str) -> None:
            progress.update(
                task,
                advance=1,
                last=f"{spec.world} {spec.algorithm} start {spec.start} seed {spec.seed}: {status}",
            )

        report = run_sweep(specs, store, n_jobs, executor, address, retry_failed, done)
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
    from slam_uav.io.atomic import atomic_write_text

    manifest = {
        "kind": specs[0].kind if specs else None,
        "keys": [r["key"] for r in report.records],
    }
    atomic_write_text(out / f"sweep-{manifest['kind']}.json", json.dumps(manifest) + "\n")
    return [r["result"] for r in report.records if r["status"] == "ok"]


@bench_app.command("slam")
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
    from slam_uav.bench.report import slam_report
    from slam_uav.bench.store import RunSpec
    from slam_uav.eval.slam_bench import VARIANTS
    from slam_uav.mission import prepare_output_dir
    from slam_uav.world.world_source import materialize_world_list, parse_world_list, resolve_world

    entries = parse_world_list(worlds)
    for w in entries:
        if isinstance(w, str):
            resolve_world(w).check_tour()  # the SLAM benchmark flies the scripted tour
        else:
            raise UserError(
                "bench slam flies the worlds' scripted tours: generated worlds have none"
            )
    seed_list = _int_list(seeds, "--seeds")
    overrides = tuple(set_ or [])
    load_config(None, list(overrides))  # validate before spawning anything
    prepare_output_dir(out)
    world_list = materialize_world_list(entries, out)
    specs = [
        RunSpec("slam", w, v, 0, sd, overrides)
        for w in world_list
        for sd in seed_list
        for v in VARIANTS
    ]
    runs = _stored_sweep(specs, out, jobs, executor, address, retry_failed, "bench slam")
    table = slam_report(runs, out)
    out_console.print(table)
    out_console.print(f"wrote {out}/results.csv, results.parquet, table.md, position_error.png")


def _start_list(text: str) -> list[int]:
    """``"0-9"``, ``"0,3,5"`` or a mix, as a list of start indices."""
    out: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        if "-" in part:
            lo, _, hi = part.partition("-")
            try:
                a, b = int(lo), int(hi)
            except ValueError:
                raise UserError(f"--starts: '{part}' is not a range like 0-9") from None
            if b < a:
                raise UserError(f"--starts: empty range '{part}'")
            out.extend(range(a, b + 1))
        else:
            out.extend(_int_list(part, "--starts"))
    return out


@bench_app.command("nav")
def bench_nav_cmd(
    worlds: Annotated[str, typer.Option(help=WORLDS_HELP)] = "map1,map2",
    navs: Annotated[
        str, typer.Option(help="comma-separated algorithms: target, wall, explore")
    ] = "target,wall,explore",
    starts: Annotated[str, typer.Option(help="start indices, e.g. 0-9 or 0,2,4")] = "0-9",
    seeds: Annotated[str, typer.Option(help="comma-separated seeds")] = "0",
    jobs: JobsOption = 0,
    out: Annotated[Path, typer.Option(help="output folder")] = Path("runs/bench-nav"),
    set_: SetEveryRunOption = None,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    retry_failed: RetryFailedOption = False,
) -> None:
    """Navigation: worlds x algorithms x start positions x seeds, as in the paper's Tables 1-2."""
    from slam_uav.bench.report import nav_report
    from slam_uav.bench.store import RunSpec
    from slam_uav.mission import PLANNERS, prepare_output_dir
    from slam_uav.world.world_source import materialize_world_list, parse_world_list, resolve_world
    from slam_uav.world.world_spec import START_COUNT

    entries = parse_world_list(worlds)
    specs_by_world = {w: resolve_world(w) for w in entries if isinstance(w, str)}
    nav_list = [n.strip() for n in navs.split(",") if n.strip()]
    for n in nav_list:
        if n not in PLANNERS:
            raise UserError(f"unknown algorithm '{n}' (known: {', '.join(PLANNERS)})")
    start_list = _start_list(starts)
    for spec in specs_by_world.values():
        for st in start_list:
            spec.check_start(st)
    if len(specs_by_world) < len(entries):  # generated worlds have START_COUNT starts
        for st in start_list:
            if not 0 <= st < START_COUNT:
                raise UserError(f"start {st} out of range: generated worlds have starts 0..9")
    seed_list = _int_list(seeds, "--seeds")
    overrides = tuple(set_ or [])
    load_config(None, list(overrides))  # validate before spawning anything
    if not (entries and nav_list and start_list and seed_list):
        raise UserError("nothing to run: worlds, algorithms, starts and seeds must be non-empty")
    prepare_output_dir(out)
    world_list = materialize_world_list(entries, out)
    specs = [
        RunSpec("nav", w, n, st, sd, overrides)
        for w in world_list
        for n in nav_list
        for st in start_list
        for sd in seed_list
    ]
    runs = _stored_sweep(specs, out, jobs, executor, address, retry_failed, "bench nav")
    table = nav_report(runs, out)
    out_console.print(table)
    out_console.print(f"wrote {out}/results.csv, results.parquet, table.md and per-world figures")


@app.command("report")
def report_cmd(
    folder: Annotated[Path, typer.Argument(help="a bench output folder (with store/)")],
) -> None:
    """Rebuild table.md, the CSV/Parquet files and the figures from a sweep's result store."""
    from slam_uav.bench.report import nav_report, slam_report
    from slam_uav.bench.store import ResultStore

    store = ResultStore(folder / "store")
    if not store.records_dir.is_dir():
        raise UserError(f"{folder} holds no result store (expected {store.records_dir})")
    records = [r for r in store.records() if r["status"] == "ok"]
    manifests = sorted(folder.glob("sweep-*.json"))
    if manifests:  # the last sweep of each kind, not every record the folder ever held
        keep: set[str] = set()
        for path in manifests:
            try:
                keep.update(json.loads(path.read_text())["keys"])
            except (OSError, ValueError, KeyError, TypeError):
                raise UserError(f"{path} is not a readable sweep manifest") from None
        records = [r for r in records if r["key"] in keep]
    else:
        console.print("report: no sweep manifest, reporting every stored run", markup=False)
    if store.corrupt:
        console.print(
            f"report: {len(store.corrupt)} corrupt records ignored (rerun the sweep to redo them)",
            markup=False,
        )
    kinds = {r["spec"]["kind"] for r in records}
    if not kinds:
        raise UserError(f"the store in {folder} holds no finished run")

    def order(r: dict) -> tuple:
        spec = r["spec"]
        return (spec["world"], spec["algorithm"], spec["start"], spec["seed"])

    for kind in sorted(kinds):
        runs = [r["result"] for r in sorted(records, key=order) if r["spec"]["kind"] == kind]
        table = nav_report(runs, folder) if kind == "nav" else slam_report(runs, folder)
        out_console.print(table)
    out_console.print(f"wrote the report files into {folder}")


replay_app = typer.Typer(no_args_is_help=True, help="The estimator on recorded datasets.")
app.add_typer(replay_app, name="replay")


@replay_app.command("plaza")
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

    from slam_uav.mission import prepare_output_dir
    from slam_uav.replay import run_plaza_replay

    options = load_config(config, set_ or []).replay
    out_dir = out if out is not None else Path("runs") / f"replay-{Path(prefix).name}"
    prepare_output_dir(out_dir)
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
    table = Table(title=f"replay {prefix}", show_header=False)
    for key in ("ate_rmse_m", "ate_online_rmse_m", "ate_dead_reckoning_rmse_m"):
        table.add_row(key, json.dumps(res.get(key)))
    out_console.print(table)
    out_console.print(f"wrote {out_dir / 'results.json'}")


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the typer app, turning user errors into one line and exit code 2."""
    command = typer.main.get_command(app)
    try:
        command.main(args=argv, prog_name="slam-uav", standalone_mode=False)
    except UserError as exc:
        console.print(f"slam-uav: error: {exc}", markup=False, highlight=False, soft_wrap=True)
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
    return 0


def entry() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":
    entry()
