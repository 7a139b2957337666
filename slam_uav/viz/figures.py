"""Matplotlib figures for benchmark reports (PNG, headless Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from slam_uav.io.atomic import atomic_path  # noqa: E402

SERIES_STYLE = {
    "odometry": ("KISS-ICP odometry only", "tab:orange"),
    "trilateration": ("UWB trilateration (per epoch)", "tab:gray"),
    "fused": ("fused (iSAM2, final)", "tab:blue"),
    "online": ("fused (online)", "tab:cyan"),
}


def plot_slam_errors(runs: list[dict[str, Any]], path: Path, seed: int | None = None) -> None:
    """Position error over time per world (one panel each) for the ``fused`` variant runs of
    one seed (the lowest by default), plus ``fused+lc`` as its own line."""
    worlds = sorted({r["case"]["world"] for r in runs})
    seeds = sorted({r["case"]["seed"] for r in runs})
    seed = seeds[0] if seed is None else seed
    fig, axes = plt.subplots(len(worlds), 1, figsize=(10, 3.6 * len(worlds)), squeeze=False)
    for ax, world in zip(axes[:, 0], worlds, strict=True):
        for run in runs:
            case = run["case"]
            if case["world"] != world or case["seed"] != seed:
                continue
            for name, (t, err) in run["series"].items():
                if case["variant"] == "fused" and name in SERIES_STYLE:
                    label, color = SERIES_STYLE[name]
                    ax.plot(
                        t,
                        err,
                        color=color,
                        lw=1.0,
                        label=label,
                        alpha=0.6 if name == "trilateration" else 1.0,
                    )
                elif case["variant"] == "fused+lc" and name == "fused":
                    ax.plot(t, err, color="tab:green", lw=1.0, label="fused + loop closures")
        ax.set_yscale("log")
        ax.set_xlabel("sim time [s]")
        ax.set_ylabel("position error [m]")
        ax.set_title(f"{world}, seed {seed}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
