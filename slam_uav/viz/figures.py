"""Matplotlib figures for benchmark reports (headless Agg backend).

Each function draws from a sweep's runs and returns the :class:`~matplotlib.figure.Figure`;
it writes nothing. The caller saves and closes it (:func:`slam_uav.bench.files.save_figure`).
"""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

SERIES_STYLE = {
    "odometry": ("KISS-ICP odometry only", "tab:orange"),
    "trilateration": ("UWB trilateration (per epoch)", "tab:gray"),
    "fused": ("fused (iSAM2, final)", "tab:blue"),
    "online": ("fused (online)", "tab:cyan"),
}


def plot_slam_errors(runs: list[dict[str, Any]], seed: int | None = None) -> Figure:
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
    return fig


NAV_STYLE = {
    "target": ("target-based", "tab:blue"),
    "wall": ("wall following", "tab:red"),
    "explore": ("exploration", "tab:green"),
    "tsp": ("frontier tour (tsp)", "tab:orange"),
    "explore_lite": ("explore_lite", "tab:brown"),
}
PATH_RATE_HZ = 4.0  # the rate of a nav run's ``path_xy`` (slam_uav.bench.runs)


def _nav_order(runs: list[dict[str, Any]]) -> list[str]:
    present = {r["case"]["nav"] for r in runs}
    return [n for n in NAV_STYLE if n in present] + sorted(present - set(NAV_STYLE))


def plot_nav_trajectories(
    runs: list[dict[str, Any]],
    world: str,
    occupied: Any,
    origin_xy_m: tuple[float, float],
    resolution_m: float,
) -> Figure:
    """The world's walls (truth raster ``occupied``, rows = y) with every run's true path, one
    panel per algorithm (the paper's Figs. 3 and 6); start points marked."""
    import numpy as np

    navs = _nav_order([r for r in runs if r["case"]["world"] == world])
    fig, axes = plt.subplots(1, len(navs), figsize=(6.5 * len(navs), 5.5), squeeze=False)
    extent = raster_extent(occupied, origin_xy_m, resolution_m)
    for ax, nav in zip(axes[0], navs, strict=True):
        ax.imshow(occupied, origin="lower", extent=extent, cmap="Greys", interpolation="nearest")
        label, color = NAV_STYLE.get(nav, (nav, "tab:purple"))
        sel = [r for r in runs if r["case"]["world"] == world and r["case"]["nav"] == nav]
        for r in sel:
            xy = np.asarray(r["path_xy"], dtype=float).reshape(-1, 2)
            if len(xy) == 0:
                continue
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=0.8, alpha=0.6)
            ax.plot(xy[0, 0], xy[0, 1], "o", color="black", ms=3)
        done = sum(bool(r["results"]["completed"]) for r in sel)
        ax.set_title(f"{world}: {label} ({done}/{len(sel)} completed)")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    fig.tight_layout()
    return fig


def plot_nav_stops(runs: list[dict[str, Any]], world: str) -> Figure:
    """Time and distance at each stop: mean and standard deviation over runs, per algorithm
    (the paper's Figs. 4-5 and 7-8). Stop k is averaged over the runs that reached it."""
    import numpy as np

    navs = _nav_order([r for r in runs if r["case"]["world"] == world])
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for nav in navs:
        label, color = NAV_STYLE.get(nav, (nav, "tab:purple"))
        events = [
            r["results"].get("stop_events") or []
            for r in runs
            if r["case"]["world"] == world and r["case"]["nav"] == nav
        ]
        n = max((len(e) for e in events), default=0)
        for ax, key in zip(axes, ("t", "distance_m"), strict=True):
            mean, sd, idx = [], [], []
            for k in range(n):
                vals = [e[k][key] for e in events if len(e) > k]
                if not vals:
                    continue
                idx.append(k + 1)
                mean.append(float(np.mean(vals)))
                sd.append(float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0)
            if idx:
                ax.errorbar(idx, mean, yerr=sd, fmt="o-", color=color, label=label, capsize=3)
    axes[0].set_ylabel("time [s]")
    axes[1].set_ylabel("distance travelled [m]")
    for ax in axes:
        ax.set_xlabel("stop")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(f"{world}: time and distance at each stop (mean ± std over runs)")
    fig.tight_layout()
    return fig


def plot_nav_coverage(runs: list[dict[str, Any]], world: str) -> Figure:
    """Coverage of the reachable free space against time, every run, per algorithm."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    seen = set()
    for r in runs:
        if r["case"]["world"] != world:
            continue
        nav = r["case"]["nav"]
        label, color = NAV_STYLE.get(nav, (nav, "tab:purple"))
        series = r["results"].get("coverage_series") or []
        if not series:
            continue
        t = [p[0] for p in series]
        c = [p[1] for p in series]
        ax.plot(t, c, color=color, lw=1.0, alpha=0.7, label=None if nav in seen else label)
        seen.add(nav)
    _finish_coverage_axes(fig, ax, "sim time [s]", f"{world}: coverage over time")
    return fig


def raster_extent(
    occupied: np.ndarray, origin_xy_m: tuple[float, float], resolution_m: float
) -> tuple[float, float, float, float]:
    """imshow's extent (left, right, bottom, top), m, of a raster (rows = y) at its origin."""
    h, w = occupied.shape
    return (
        origin_xy_m[0],
        origin_xy_m[0] + w * resolution_m,
        origin_xy_m[1],
        origin_xy_m[1] + h * resolution_m,
    )


TEAM_PATH_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:cyan",
                    "tab:olive", "tab:pink", "tab:red")  # fmt: skip
"""Vehicle i's colour in the team figures (as in the recording's order)."""


def plot_team_trajectories(
    runs: list[dict[str, Any]],
    world: str,
    vehicles: int,
    occupied: np.ndarray,
    origin_xy_m: tuple[float, float],
    resolution_m: float,
) -> Figure:
    """One panel per team run of ``vehicles`` on ``world``: the walls and each vehicle's true
    path in its own colour, its start marked."""
    sel = [
        r
        for r in runs
        if r["case"]["world"] == world and int(r["case"].get("vehicles", 1)) == vehicles
    ]
    sel.sort(key=lambda r: (r["case"]["nav"], r["case"]["start"], r["case"]["seed"]))
    cols = min(5, max(1, len(sel)))
    rows = max(1, -(-len(sel) // cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False)
    extent = raster_extent(occupied, origin_xy_m, resolution_m)
    for ax in axes.ravel()[len(sel) :]:
        ax.axis("off")
    for ax, r in zip(axes.ravel(), sel, strict=False):
        ax.imshow(occupied, origin="lower", extent=extent, cmap="Greys", interpolation="nearest")
        for i, path in enumerate(r.get("paths_xy") or [r["path_xy"]]):
            xy = np.asarray(path, dtype=float).reshape(-1, 2)
            if len(xy):
                color = TEAM_PATH_COLORS[i % len(TEAM_PATH_COLORS)]
                ax.plot(xy[:, 0], xy[:, 1], color=color, lw=0.9)
                ax.plot(xy[0, 0], xy[0, 1], "o", color=color, ms=4)
        res = r["results"]
        ax.set_title(
            f"{r['case']['nav']} from {res.get('starts')}: T_95 {res.get('t95_s')} s", fontsize=8
        )
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"{world}: teams of {vehicles}, each vehicle's true path in its colour")
    fig.tight_layout()
    return fig


def plot_team_t95(runs: list[dict[str, Any]], world: str) -> Figure:
    """T_95 (sim s) against the team size: every run as a dot, the mean as a line, per
    planner; runs that never reached 95 % are left out (their count is in the table)."""
    fig, ax = plt.subplots(figsize=(6, 4.2))
    by_nav: dict[str, dict[int, list[float]]] = {}
    for r in runs:
        case = r["case"]
        t95 = r["results"].get("t95_s")
        if case["world"] != world or t95 is None:
            continue
        by_nav.setdefault(case["nav"], {}).setdefault(int(case.get("vehicles", 1)), []).append(t95)
    for nav, sizes in sorted(by_nav.items()):
        label, color = NAV_STYLE.get(nav, (nav, "tab:purple"))
        ns = sorted(sizes)
        for n in ns:
            ax.scatter([n] * len(sizes[n]), sizes[n], color=color, s=12, alpha=0.5)
        ax.plot(ns, [float(np.mean(sizes[n])) for n in ns], color=color, marker="o", label=label)
    ax.set_xlabel("vehicles")
    ax.set_ylabel("T_95 [sim s]")
    ax.set_xticks(sorted({n for s in by_nav.values() for n in s}))
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    if by_nav:
        ax.legend()
    ax.set_title(f"{world}: time to 95 % coverage against team size")
    fig.tight_layout()
    return fig


def _finish_coverage_axes(fig: Figure, ax, xlabel: str, title: str) -> None:
    """The completion line, labels, limits, grid and legend of a coverage plot."""
    ax.axhline(0.95, color="black", lw=0.8, ls="--", label="completion (0.95)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("coverage of reachable free area")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title)
    fig.tight_layout()


def coverage_against_distance(run: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(distance flown m, coverage) at each sample of a nav run's coverage series.

    Distance is the planar length of the run's true path (``path_xy``, 4 Hz) up to the
    sample's time, interpolated between path samples."""
    series = np.asarray(run["results"].get("coverage_series") or [], dtype=float).reshape(-1, 2)
    xy = np.asarray(run.get("path_xy") or [], dtype=float).reshape(-1, 2)
    if len(series) == 0 or len(xy) < 2:
        return np.zeros(0), np.zeros(0)
    flown = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))
    path_t = np.arange(len(xy)) / PATH_RATE_HZ
    return np.interp(series[:, 0], path_t, flown), series[:, 1]


def _coverage_band(runs, grid_m: np.ndarray) -> tuple[np.ndarray, float]:
    """(runs, len(grid_m)) coverage each run had reached within each distance (the best
    measured at or before it; a finished run keeps its last figure), and the longest run's
    distance, m."""
    rows, longest = [], 0.0
    for run in runs:
        dist, cov = coverage_against_distance(run)
        if len(dist) == 0:
            continue
        best = np.maximum.accumulate(cov)
        i = np.searchsorted(dist, grid_m, side="right") - 1
        rows.append(np.where(i >= 0, best[np.clip(i, 0, None)], 0.0))
        longest = max(longest, float(dist[-1]))
    return np.array(rows).reshape(-1, len(grid_m)), longest


def plot_nav_coverage_distance(runs: list[dict[str, Any]], world: str) -> Figure:
    """Coverage against distance flown per algorithm: the mean over starts and the band
    between the lowest and highest run (a finished run holds its last coverage)."""
    mine = [r for r in runs if r["case"]["world"] == world]
    fig, ax = plt.subplots(figsize=(8, 4.2))
    longest = max((coverage_against_distance(r)[0][-1:].sum() for r in mine), default=0.0)
    grid_m = np.linspace(0.0, max(longest, 1.0), 200)
    for nav in _nav_order(mine):
        band, longest = _coverage_band([r for r in mine if r["case"]["nav"] == nav], grid_m)
        flying = grid_m <= longest
        if not len(band) or not flying.any():
            continue
        label, color = NAV_STYLE.get(nav, (nav, "tab:purple"))
        x, band = grid_m[flying], band[:, flying]
        ax.plot(x, band.mean(axis=0), color=color, lw=1.6, label=f"{label} (mean of {len(band)})")
        ax.fill_between(x, band.min(axis=0), band.max(axis=0), color=color, alpha=0.18, lw=0)
    title = f"{world}: coverage against distance (band: lowest to highest run)"
    _finish_coverage_axes(fig, ax, "distance flown [m]", title)
    return fig
