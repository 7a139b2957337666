"""``slam-uav bench laser LOG ...``: replay every log with our front ends and tabulate the
relations metric beside the published figures (issue 19).

Per log (``OUT/<stem>/``): the default replay (point-to-line front end, loop closure, with
``run.rrd``) in ``line/`` and, unless ``--no-kiss``, the KISS-ICP front end's in ``kiss/``;
the map image ``OUT/<stem>.png``. Then ``results.csv`` and ``table.md`` in ``OUT``. A log's
relations are the ``--relations`` file given for it (in the logs' order) or the
``<stem>.relations`` beside it; without any, the log is mapped and timed, not scored.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from slam_uav.bench import files
from slam_uav.errors import UserError
from slam_uav.eval.laser_bench import CSV_FIELDS, rows_of, table_markdown
from slam_uav.io.atomic import atomic_path
from slam_uav.io.map_server import read_map, values_to_pixels
from slam_uav.mission.laser_replay import LaserReplayOptions, run_laser_replay
from slam_uav.provenance import git_commit

ProgressFn = Callable[[str], None]


def relations_for(logs: list[Path], given: list[Path]) -> list[Path | None]:
    """Each log's relations file: ``given`` in order, else ``<stem>.relations`` beside it."""
    if given and len(given) != len(logs):
        raise UserError(f"{len(given)} --relations files for {len(logs)} logs: give one per log")
    if given:
        return list(given)
    found = [log.with_name(log.stem + ".relations") for log in logs]
    return [p if p.is_file() else None for p in found]


def _map_png(map_dir: Path, png: Path) -> None:
    from PIL import Image

    values, _, _ = read_map(map_dir / "map.yaml")
    image = np.flipud(values_to_pixels(values))
    with atomic_path(png) as tmp:
        Image.fromarray(image).save(tmp, format="PNG")


def bench_laser(
    logs: list[Path],
    out: Path,
    relations: list[Path] | None = None,
    kiss: bool = True,
    say: ProgressFn | None = None,
) -> str:
    """Run the replays, write the files, return the table (Markdown)."""
    commit = git_commit()
    rows = []
    for log, rel in zip(logs, relations_for(logs, relations or []), strict=True):
        stem = log.stem
        if say:
            say(f"{log}: point-to-line front end")
        line = run_laser_replay(log, out / stem / "line", rel, LaserReplayOptions())
        _map_png(out / stem / "line", out / f"{stem}.png")
        kiss_res = None
        if kiss:
            if say:
                say(f"{log}: KISS-ICP front end")
            options = LaserReplayOptions(scan_matcher="kiss", record=False)
            kiss_res = run_laser_replay(log, out / stem / "kiss", rel, options)
        rows += rows_of(stem, line, kiss_res)
    table = table_markdown(rows, commit)
    files.write_csv(rows, CSV_FIELDS, out / "results.csv")
    files.write_text(table, out / "table.md")
    return table
