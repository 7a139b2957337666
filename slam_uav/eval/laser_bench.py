"""The laser-log benchmark's table: our replays beside the published figures (issue 19).

Rows come from ``slam-uav replay laser`` results (``results.json`` dictionaries); the published
figures are those of the SLAM benchmark's relations (Kümmerle et al. 2009): Cartographer and
graph mapping from Hess et al. 2016, Table II, and Kümmerle's scan matching and RBPF rows (a
second-hand transcription, translation only). Translational errors m, rotational deg, mean
and sample standard deviation over the relations.
"""

from __future__ import annotations

import math
from typing import Any

PUBLISHED: dict[str, list[tuple[str, float, float | None, float | None, float | None]]] = {
    "intel": [
        ("Cartographer (Hess et al. 2016)", 0.0229, 0.0239, 0.453, 1.335),
        ("Graph mapping (Hess et al. 2016)", 0.031, 0.026, 1.3, 4.7),
        ("Scan matching (Kümmerle et al. 2009)", 0.220, None, None, None),
        ("RBPF (Kümmerle et al. 2009)", 0.070, None, None, None),
    ],
    "aces": [
        ("Cartographer (Hess et al. 2016)", 0.0375, 0.0426, 0.373, 0.469),
        ("Graph mapping (Hess et al. 2016)", 0.044, 0.044, 0.4, 0.4),
        ("Scan matching (Kümmerle et al. 2009)", 0.173, None, None, None),
        ("RBPF (Kümmerle et al. 2009)", 0.060, None, None, None),
    ],
    "mit_csail": [("Cartographer (Hess et al. 2016)", 0.0319, None, 0.369, None)],
    "fr079": [("Cartographer (Hess et al. 2016)", 0.0452, None, 0.538, None)],
}
"""Published relation errors per dataset: (method, trans mean m, trans std m, rot mean deg,
rot std deg); None where the source gives none."""

CSV_FIELDS = [
    "log", "dataset", "method", "trans_error_m_mean", "trans_error_m_std", "rot_error_deg_mean",
    "rot_error_deg_std", "relations_used", "loop_closures", "real_time_factor", "source",
]  # fmt: skip


def dataset_of(log_name: str) -> str | None:
    """The benchmark dataset a log's file name names (``intel``, ``aces``, ``mit_csail``,
    ``fr079``), or None."""
    name = log_name.lower()
    for key, marks in (("intel", ("intel",)), ("aces", ("aces",)), ("mit_csail", ("csail",))):
        if any(m in name for m in marks):
            return key
    return "fr079" if "079" in name else None


def _row(log: str, method: str, metric: dict[str, Any], source: str, **extra) -> dict[str, Any]:
    keys = ("trans_error_m_mean", "trans_error_m_std", "rot_error_deg_mean", "rot_error_deg_std")
    row = {"log": log, "dataset": dataset_of(log), "method": method, "source": source}
    row.update({k: metric.get(k) for k in (*keys, "relations_used")})
    row.update(extra)
    return row


def rows_of(log: str, line: dict[str, Any], kiss: dict[str, Any] | None) -> list[dict[str, Any]]:
    """Our rows of one log: the replay (``line``: point-to-line front end + loops) and its
    scan-matching-only track, KISS-ICP's replay when run, the wheel odometry; then the
    published rows of the log's dataset."""
    extra = {
        "loop_closures": line.get("loop_closures"),
        "real_time_factor": line.get("real_time_factor"),
    }
    rows = [_row(log, "slam_uav (point-to-line + loop closure)", line, "measured", **extra)]
    rows.append(
        _row(log, "slam_uav scan matching only", line.get("scan_matching_only", {}), "measured")
    )
    if kiss is not None:
        kx = {
            "loop_closures": kiss.get("loop_closures"),
            "real_time_factor": kiss.get("real_time_factor"),
        }
        rows.append(_row(log, "slam_uav KISS-ICP + loop closure", kiss, "measured", **kx))
        rows.append(_row(log, "KISS-ICP only", kiss.get("scan_matching_only", {}), "measured"))
    if "odometry_only" in line:
        rows.append(_row(log, "wheel odometry only", line["odometry_only"], "measured"))
    for method, tm, ts, rm, rs in PUBLISHED.get(dataset_of(log) or "", []):
        metric = {"trans_error_m_mean": tm, "trans_error_m_std": ts}
        metric.update({"rot_error_deg_mean": rm, "rot_error_deg_std": rs})
        rows.append(_row(log, method, metric, "published"))
    return rows


def _pm(mean: Any, std: Any, digits: int) -> str:
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return "—"
    text = f"{mean:.{digits}f}"
    return (
        text
        if std is None or (isinstance(std, float) and math.isnan(std))
        else f"{text} ± {std:.{digits}f}"
    )


def table_markdown(rows: list[dict[str, Any]], commit: str | None) -> str:
    """The Markdown table of ``rows`` (one block per log)."""
    lines = [
        f"Relations metric (translational m, rotational deg; mean ± sample std); commit {commit}",
        "",
    ]
    lines += [
        "| log | method | trans. error m | rot. error deg | relations | loops | × real time |"
    ]
    lines += ["|---|---|---|---|---|---|---|"]
    for r in rows:
        rtf = r.get("real_time_factor")
        cells = [
            r["log"], r["method"], _pm(r["trans_error_m_mean"], r["trans_error_m_std"], 4),
            _pm(r["rot_error_deg_mean"], r["rot_error_deg_std"], 3),
            "—" if r.get("relations_used") is None else str(r["relations_used"]),
            "—" if r.get("loop_closures") is None else str(r["loop_closures"]),
            "—" if rtf is None else f"{rtf:.1f}",
        ]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
