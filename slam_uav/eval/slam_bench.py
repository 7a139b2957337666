"""Tables for ``slam-uav bench slam`` (the runner is :func:`slam_uav.bench.runs.run_slam`).

Each case is one tour mission (recording off) with one estimator configuration; the tour is
flown on the true planar state, so the same world and seed give the same flight and the same
sensor stream whatever the estimator does, and the variants below are compared on identical
data. From each run:

* ``fused`` run: KISS-ICP odometry only, UWB-only trilateration (one epoch, no motion model),
  and the fused iSAM2 estimate without loop closures;
* ``fused+lc`` run: the same with loop closures;
* ``faults`` run: fused + loop closures with 30 % UWB dropout and 20 % NLOS/multipath ranges
  (trilateration under the same faults is reported too).

Rows and table text only: the files are written by :mod:`slam_uav.bench.files`.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np

VARIANTS: dict[str, list[str]] = {
    "fused": ["slam.loop_closure.enabled=false"],
    "fused+lc": ["slam.loop_closure.enabled=true"],
    "faults": [
        "slam.loop_closure.enabled=true",
        "uwb.dropout_probability=0.3",
        "uwb.nlos_probability=0.2",
    ],
}
# (variant run, slam-block key) -> method name in the table
METHODS: list[tuple[str, str, str]] = [
    ("odometry only", "fused", "ate_odometry_m"),
    ("UWB trilateration", "fused", "ate_trilateration_m"),
    ("fused", "fused", "ate_fused_m"),
    ("fused + loop closures", "fused+lc", "ate_fused_m"),
    ("fused + LC, heavy faults", "faults", "ate_fused_m"),
    ("trilateration, heavy faults", "faults", "ate_trilateration_m"),
]
CSV_FIELDS = [
    "world",
    "seed",
    "method",
    "variant",
    "ate_m",
    "ate_online_m",
    "rpe_m",
    "map_precision",
    "map_recall",
    "loop_closures_accepted",
    "loop_closures_rejected",
    "isam_update_ms_median",
    "isam_update_ms_p95",
    "scan_ms_median",
    "collisions",
    "sim_time_s",
    "wall_time_s",
]


def rows_of(run: dict[str, Any]) -> list[dict[str, Any]]:
    """Table rows (one per method) contributed by one case."""
    case, res = run["case"], run["results"]
    slam = res.get("slam") or {}
    rows = []
    for method, variant, key in METHODS:
        if variant != case["variant"]:
            continue
        rows.append(
            {
                "world": case["world"],
                "seed": case["seed"],
                "method": method,
                "variant": variant,
                "ate_m": slam.get(key),
                "ate_online_m": slam.get("ate_online_m") if key == "ate_fused_m" else None,
                "rpe_m": slam.get("rpe_m") if key == "ate_fused_m" else None,
                "map_precision": slam.get("map_precision"),
                "map_recall": slam.get("map_recall"),
                "loop_closures_accepted": (slam.get("loop_closures") or {}).get("accepted"),
                "loop_closures_rejected": (slam.get("loop_closures") or {}).get("rejected"),
                "isam_update_ms_median": slam.get("isam_update_ms_median"),
                "isam_update_ms_p95": slam.get("isam_update_ms_p95"),
                "scan_ms_median": slam.get("scan_ms_median"),
                "collisions": res.get("collisions"),
                "sim_time_s": res.get("sim_time_s"),
                "wall_time_s": res.get("wall_time_s"),
            }
        )
    return rows


def _fmt(values: list[float], digits: int = 3) -> str:
    vals = [v for v in values if v is not None and np.isfinite(v)]
    if not vals:
        return "n/a"
    if len(vals) == 1:
        return f"{vals[0]:.{digits}f}"
    return f"{np.mean(vals):.{digits}f} ± {np.std(vals, ddof=1):.{digits}f}"


def table_markdown(rows: list[dict[str, Any]], commit: str | None) -> str:
    """Mean ± sample std over seeds of each method's ATE, per world."""
    out = io.StringIO()
    out.write(f"# SLAM accuracy (commit {commit})\n\n")
    out.write("ATE RMSE of planar position, m, no alignment; mean ± std over seeds.\n\n")
    worlds = sorted({r["world"] for r in rows})
    for world in worlds:
        wr = [r for r in rows if r["world"] == world]
        seeds = sorted({r["seed"] for r in wr})
        out.write(f"## {world} (seeds {', '.join(map(str, seeds))})\n\n")
        out.write(
            "| method | ATE m | online ATE m | RPE m | map precision | map recall | LC acc/rej |"
            " iSAM2 ms med/p95 | scan ms med |\n|---|---|---|---|---|---|---|---|---|\n"
        )
        for method, _, key in METHODS:
            mr = [r for r in wr if r["method"] == method]
            if not mr:
                continue
            fused = key == "ate_fused_m"

            def col(name, digits=3, mr=mr, on=True):
                return _fmt([r[name] for r in mr], digits) if on else ""

            lc = (
                (
                    f"{sum(r['loop_closures_accepted'] or 0 for r in mr)}/"
                    f"{sum(r['loop_closures_rejected'] or 0 for r in mr)}"
                )
                if fused
                else ""
            )
            out.write(
                f"| {method} | {col('ate_m')} | {col('ate_online_m', on=fused)} | "
                f"{col('rpe_m', on=fused)} | {col('map_precision', on=fused)} | "
                f"{col('map_recall', on=fused)} | {lc} | "
                f"{col('isam_update_ms_median', 2, on=fused)} / "
                f"{col('isam_update_ms_p95', 2, on=fused)} | "
                f"{col('scan_ms_median', 2, on=fused)} |\n"
            )
        out.write("\n")
    return out.getvalue()
