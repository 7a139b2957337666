"""Fault x outcome over the world's starts (issue 18, item 6): one `bench nav` sweep per fault.

Each fault of FAULTS is injected into every run of ``slam-uav bench nav --worlds WORLD --navs
NAV --starts STARTS`` (its own folder under ``--out``, so every sweep resumes from its store)
and the table prints, per fault: completed runs, collisions, ATE (median / max), T_95, and
for faults with an end the largest true displacement while the fault lasted (the hold of a
LIDAR blackout). The goals of issue 18 are checked and said beside the figures.

    python benchmarks/fault_table.py --starts 0-9 --jobs 2 --out runs/faults
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import subprocess
import sys
from pathlib import Path

FAULTS = {
    "anchor outage, half the anchors from 30 s": ["anchor_outage@30:0.5"],
    "LIDAR blackout 3 s at 40 s": ["lidar_blackout@40:3"],
    "motor degradation 20 % (rotor 0) from 10 s": ["motor_degradation@10:0.2"],
    "wind 1 m/s + gusts (2 m/s horizontal RMS) from 0 s": ["wind@0:1.0,0,1.414"],
    "20 % of the beams dropped (+2 % glints) from 10 s": ["lidar_degraded@10:drop_fraction=0.2"],
}
GOAL_COMPLETION = 0.9
GOAL_ATE_M = 0.10
GOAL_HOLD_M = 0.5


def run_sweep(name: str, faults: list[str], args: argparse.Namespace) -> Path:
    out = args.out / "".join(c if c.isalnum() else "_" for c in name)[:40]
    cmd = [sys.executable, "-m", "slam_uav", "bench", "nav", "--worlds", args.world]
    cmd += ["--navs", args.nav, "--starts", args.starts, "--jobs", str(args.jobs)]
    cmd += ["--out", str(out)]
    for f in faults:
        cmd += ["--fault", f]
    subprocess.run(cmd, check=True)
    return out


def displacements(out: Path) -> list[float]:
    """The largest ``max_displacement_m`` of each stored run's faults (faults with an end)."""
    found = []
    for path in sorted((out / "store" / "records").glob("*/*.json")):
        record = json.loads(path.read_text())
        result = (record.get("result") or {}).get("results") or {}
        moved = [f.get("max_displacement_m") for f in result.get("faults", [])]
        moved = [m for m in moved if m is not None]
        if moved:
            found.append(max(moved))
    return found


def row(name: str, faults: list[str], out: Path) -> tuple[str, list[str]]:
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    n = len(rows)
    done = sum(r["completed"] == "True" for r in rows)
    collisions = sum(int(r["collisions"]) for r in rows)
    ates = [float(r["ate_rmse_m"]) for r in rows if r["ate_rmse_m"]]
    t95 = [float(r["t95_s"]) for r in rows if r["t95_s"]]
    moved = displacements(out)
    misses = []
    if done < GOAL_COMPLETION * n:
        misses.append("completion")
    if collisions:
        misses.append("collisions")
    if ates and max(ates) > GOAL_ATE_M:
        misses.append("ATE")
    if "lidar_blackout" in " ".join(faults) and moved and max(moved) > GOAL_HOLD_M:
        misses.append("hold")
    cells = [
        name,
        " ".join(f"`{f}`" for f in faults),
        f"{done}/{n}",
        str(collisions),
        f"{statistics.median(ates):.3f} / {max(ates):.3f}" if ates else "–",
        f"{statistics.median(t95):.0f}" if t95 else "–",
        f"{max(moved):.2f}" if moved and "lidar_blackout" in " ".join(faults) else "–",
        "met" if not misses else "missed: " + ", ".join(misses),
    ]
    return "| " + " | ".join(cells) + " |", misses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default="map2")
    parser.add_argument("--nav", default="target")
    parser.add_argument("--starts", default="0-9")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("runs/faults"))
    args = parser.parse_args()
    lines = [
        "| fault | `--fault` | completed | collisions | ATE m median / max | T_95 s median "
        "| blackout: max displacement m | goals |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, faults in FAULTS.items():
        out = run_sweep(name, faults, args)
        lines.append(row(name, faults, out)[0])
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    print(f"\nfault table: {args.world}, {args.nav}, starts {args.starts}, commit {commit}")
    print(
        f"goals: completion >= {GOAL_COMPLETION:.0%}, 0 collisions, ATE <= {GOAL_ATE_M} m, "
        f"blackout hold within {GOAL_HOLD_M} m\n"
    )
    print("\n".join(lines))


if __name__ == "__main__":
    main()
