"""The run specs of a sweep, from the command line's lists, checked before anything runs.

``slam-uav bench nav`` and ``bench slam`` pass their options as typed (``--starts 0-9``,
``--seeds 0,1``); every mistake in them raises one :class:`~slam_uav.errors.UserError`
(its message names the option) before a worker is spawned or a file is written. Then the
output folder is prepared and generated worlds are written into ``OUT/worlds``.
"""

from __future__ import annotations

from pathlib import Path

from slam_uav.bench.spec import RunSpec
from slam_uav.errors import UserError


def parse_ints(text: str, what: str) -> list[int]:
    """``"0,1,2"`` as a list of integers (``what`` names the option in the error)."""
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UserError(
            f"{what} must be a comma-separated list of integers, got '{text}'"
        ) from None


def parse_starts(text: str) -> list[int]:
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
            out.extend(parse_ints(part, "--starts"))
    return out


def _check_overrides(overrides: tuple[str, ...], faults: tuple[str, ...] = ()) -> None:
    from slam_uav.config import load_config

    load_config(None, list(overrides), list(faults))  # validate before spawning anything


def _worlds_in(entries: list, out: Path) -> list[str]:
    """The output folder made ready, and the sweep's worlds (generated ones written there)."""
    from slam_uav.mission import prepare_output_dir
    from slam_uav.world.world_source import materialize_world_list

    prepare_output_dir(out)
    return materialize_world_list(entries, out)


def slam_specs(worlds: str, seeds: str, overrides: tuple[str, ...], out: Path) -> list[RunSpec]:
    """Every (world, seed, variant) run of ``bench slam``: the worlds' scripted tours."""
    from slam_uav.eval.slam_bench import VARIANTS
    from slam_uav.world.world_source import parse_world_list, resolve_world

    entries = parse_world_list(worlds)
    for w in entries:
        if isinstance(w, str):
            resolve_world(w).check_tour()  # the SLAM benchmark flies the scripted tour
        else:
            raise UserError(
                "bench slam flies the worlds' scripted tours: generated worlds have none"
            )
    seed_list = parse_ints(seeds, "--seeds")
    _check_overrides(overrides)
    return [
        RunSpec.slam(w, v, sd, overrides)
        for w in _worlds_in(entries, out)
        for sd in seed_list
        for v in VARIANTS
    ]


def _nav_list(navs: str) -> list[str]:
    """The planners of a sweep: registered names (built-ins and entry points)."""
    from slam_uav.nav import registry

    known = list(registry.registered())
    nav_list = [n.strip() for n in navs.split(",") if n.strip()]
    for n in nav_list:
        if n not in known:
            raise UserError(f"unknown algorithm '{n}' (known: {', '.join(known)})")
    return nav_list


def _check_starts(named: dict, generated: bool, starts: list[int]) -> None:
    """Every start exists in every named world (``named``: name -> spec) and, when the sweep
    has ``generated`` worlds, in theirs (START_COUNT starts each)."""
    from slam_uav.world.world_spec import START_COUNT

    for spec in named.values():
        for st in starts:
            spec.check_start(st)
    if generated:
        for st in starts:
            if not 0 <= st < START_COUNT:
                raise UserError(f"start {st} out of range: generated worlds have starts 0..9")


def nav_specs(
    worlds: str,
    navs: str,
    starts: str,
    seeds: str,
    overrides: tuple[str, ...],
    out: Path,
    vehicles: str = "1",
    faults: tuple[str, ...] = (),
) -> list[RunSpec]:
    """Every (world, algorithm, start, seed, team size) mission of ``bench nav``; a team of
    N flies from the start and the N - 1 starts farthest from it; every run with
    ``faults``."""
    from slam_uav.world.world_source import parse_world_list, resolve_world

    entries = parse_world_list(worlds)
    named = {w: resolve_world(w) for w in entries if isinstance(w, str)}
    nav_list = _nav_list(navs)
    start_list = parse_starts(starts)
    _check_starts(named, len(named) < len(entries), start_list)
    seed_list = parse_ints(seeds, "--seeds")
    team_sizes = parse_ints(vehicles, "--vehicles")
    _check_team_sizes(named, team_sizes)
    _check_overrides(overrides, faults)
    if not (entries and nav_list and start_list and seed_list):
        raise UserError("nothing to run: worlds, algorithms, starts and seeds must be non-empty")
    return [
        RunSpec.nav(w, n, st, sd, overrides, v, faults)
        for w in _worlds_in(entries, out)
        for n in nav_list
        for v in team_sizes
        for st in start_list
        for sd in seed_list
    ]


def _check_team_sizes(named: dict, sizes: list[int]) -> None:
    """Team sizes 1..MAX_VEHICLES that every named world has starts for."""
    from slam_uav.sim.collision_groups import MAX_VEHICLES

    for n in sizes:
        if not 1 <= n <= MAX_VEHICLES:
            raise UserError(f"--vehicles: a team has 1 to {MAX_VEHICLES} vehicles, got {n}")
        for spec in named.values():
            if n > len(spec.starts):
                raise UserError(
                    f"world '{spec.name}' has {len(spec.starts)} starts, {n} vehicles asked"
                )
