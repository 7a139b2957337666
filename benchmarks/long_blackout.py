"""Long LIDAR blackouts (issue 18 item 2): what the vehicle and the estimate do when the scans
come back after ``D`` seconds, read from the run folders of

    slam-uav run --world map2 --nav target --start S --seed 0 --no-rrd \
        --fault lidar_blackout@40:D --out RUNS/D{D}_s{S}

One row per folder: completed, the end reason, collisions, ATE, the hold's largest true
displacement (``faults[0].max_displacement_m``), the estimate's position and heading error
at the first keyframe after the scans return (``trajectory_est.tum`` against
``trajectory_gt.tum``, world frame), the largest position error over the 10 s after, the
map's precision, and the re-localisation record (``health.relocalisations``) if any.

    python benchmarks/long_blackout.py RUNS/D*_s*
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np


def read_tum(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (s), positions (N, 2) m and yaws (N,) rad of a TUM file (world frame)."""
    a = np.loadtxt(path, ndmin=2)
    qz, qw = a[:, 6], a[:, 7]
    return a[:, 0], a[:, 1:3], 2.0 * np.arctan2(qz, qw)


def errors_after(run: Path, t_return: float, span_s: float = 10.0) -> tuple[float, float, float]:
    """(position error m and heading error deg of the first keyframe at or after
    ``t_return``, largest position error over the ``span_s`` after it), nan without one."""
    te, pe, ye = read_tum(run / "trajectory_est.tum")
    tg, pg, yg = read_tum(run / "trajectory_gt.tum")
    after = np.flatnonzero((te >= t_return) & (te <= t_return + span_s) & (te <= tg[-1]))
    if after.size == 0:
        return math.nan, math.nan, math.nan
    gx = np.interp(te[after], tg, pg[:, 0])
    gy = np.interp(te[after], tg, pg[:, 1])
    gyaw = np.interp(te[after], tg, np.unwrap(yg))
    err = np.hypot(pe[after, 0] - gx, pe[after, 1] - gy)
    dyaw = math.degrees(math.remainder(float(ye[after[0]] - gyaw[0]), math.tau))
    return float(err[0]), dyaw, float(err.max())


def row(run: Path) -> str:
    r = json.loads((run / "results.json").read_text())
    fault = (r.get("faults") or [{}])[0]
    t_return = float(fault.get("t_end", math.nan))
    e0, dyaw, emax = errors_after(run, t_return)
    health = r.get("health") or {}
    reloc = health.get("relocalisations") or []
    rel = "; ".join(
        f"{x['relocalised']} after {x['relocalise_s']} s ({x['attempts']} attempts), moved "
        f"{x.get('correction_m')} m / {x.get('correction_deg')} deg"
        for x in reloc
    )
    slam = r.get("slam") or {}
    cells = [
        run.name,
        str(r["completed"]),
        str(r["reason"]),
        str(r["collisions"]),
        f"{r['ate_rmse_m']:.3f}" if r.get("ate_rmse_m") is not None else "-",
        f"{fault.get('max_displacement_m')}",
        f"{e0:.3f}",
        f"{dyaw:.2f}",
        f"{emax:.3f}",
        f"{slam.get('map_precision', math.nan):.3f}",
        f"{r['sim_time_s']:.0f}",
        rel or "-",
    ]
    return "| " + " | ".join(cells) + " |"


def main(argv: list[str]) -> None:
    print(
        "| run | completed | reason | collisions | ATE m | hold displacement m "
        "| error at return m | heading error at return deg | max error 10 s after m "
        "| map precision | sim s | re-localisation |"
    )
    print("|" + "---|" * 12)
    for name in argv:
        run = Path(name)
        if (run / "results.json").exists():
            print(row(run))


if __name__ == "__main__":
    main(sys.argv[1:])
