"""Returns of the baseline policies of ``slam_uav/Explore-v0`` on generated worlds, and the
environment's steps per second.

Policies (:mod:`slam_uav.gym.baselines`): ``target`` and ``tsp`` through the goal action
(frame skip 10 = 0.5 s per env step), ``random-goal`` (a random candidate each step) and
``random-velocity`` (uniform body-frame velocity actions, frame skip 1 = 0.05 s per step).
Each policy flies the same episodes: ``reset(seed=k)`` for k in 0..N-1 draws a fresh generated
floor plan (``generated_area_m2`` m², the env's defaults otherwise), a start and the noise.
Printed: a Markdown table (return mean ± sd, coverage, T_90, episode length in sim s,
completed = terminated at coverage ≥ 95 %, collisions), env steps per wall second and the
simulated seconds per wall second of each policy, and the commit.

Usage: ``python benchmarks/gym_baselines.py [--episodes 10] [--max-time 150] [--jobs 2]``.
Timings are wall-clock: say whether the machine was idle.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import numpy as np
from rich.progress import track

from slam_uav.gym.baselines import NearestGoalPolicy, RandomPolicy, TourGoalPolicy, run_episode
from slam_uav.gym.explore_env import ExploreEnv
from slam_uav.mission import git_commit

POLICIES = {
    "target": ("goal", 10),
    "tsp": ("goal", 10),
    "random-goal": ("goal", 10),
    "random-velocity": ("velocity", 1),
}


def _policy(name: str, env: ExploreEnv, seed: int):
    if name == "target":
        return NearestGoalPolicy()
    if name == "tsp":
        return TourGoalPolicy()
    return RandomPolicy(env.action_space, seed)


def one_episode(job: tuple[str, int, float, float]) -> dict:
    """Policy ``name`` on episode ``seed``; its figures and wall time."""
    name, seed, max_time, area = job
    action_type, frame_skip = POLICIES[name]
    env = ExploreEnv(
        world="generated",
        action_type=action_type,
        frame_skip=frame_skip,
        max_time_s=max_time,
        generated_area_m2=area,
    )
    try:
        t0 = time.perf_counter()
        out = run_episode(env, _policy(name, env, seed), seed)
        out["wall_s"] = time.perf_counter() - t0
    finally:
        env.close()
    return {"policy": name, "seed": seed, **out}


def _mean_sd(values: list[float], digits: int = 1) -> str:
    a = np.asarray([v for v in values if v is not None], dtype=float)
    if not len(a):
        return "—"
    return f"{a.mean():.{digits}f} ± {a.std(ddof=1) if len(a) > 1 else 0.0:.{digits}f}"


def table(rows: list[dict]) -> str:
    head = (
        "| policy | episodes | return | completed | coverage | T_90 s (median) | sim s | "
        "collisions | env steps/s | sim s / wall s |\n|---|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for name in POLICIES:
        mine = [r for r in rows if r["policy"] == name]
        if not mine:
            continue
        t90 = [r["t90_s"] for r in mine if r["t90_s"] is not None]
        steps = sum(r["steps"] for r in mine) / sum(r["wall_s"] for r in mine)
        rtf = sum(r["sim_time_s"] for r in mine) / sum(r["wall_s"] for r in mine)
        done = sum(r["reason"] == "coverage" for r in mine)
        lines.append(
            f"| {name} | {len(mine)} | {_mean_sd([r['return'] for r in mine])} | "
            f"{done}/{len(mine)} | {_mean_sd([r['coverage'] for r in mine], 3)} | "
            f"{np.median(t90):.1f} ({len(t90)} reached) | "
            f"{_mean_sd([r['sim_time_s'] for r in mine])} | "
            f"{sum(r['collisions'] for r in mine)} | {steps:.1f} | {rtf:.2f} |"
            if t90
            else f"| {name} | {len(mine)} | {_mean_sd([r['return'] for r in mine])} | "
            f"{done}/{len(mine)} | {_mean_sd([r['coverage'] for r in mine], 3)} | — | "
            f"{_mean_sd([r['sim_time_s'] for r in mine])} | "
            f"{sum(r['collisions'] for r in mine)} | {steps:.1f} | {rtf:.2f} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--max-time", type=float, default=150.0, help="sim s per episode")
    ap.add_argument("--area", type=float, default=60.0, help="generated world area, m²")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--policies", default=",".join(POLICIES))
    args = ap.parse_args()
    names = [p for p in args.policies.split(",") if p]
    jobs = [(n, s, args.max_time, args.area) for n in names for s in range(args.episodes)]
    with mp.get_context("spawn").Pool(args.jobs) as pool:
        rows = list(track(pool.imap(one_episode, jobs), total=len(jobs), description="episodes"))
    print(
        f"commit {git_commit()}; {args.episodes} generated worlds of {args.area:g} m², "
        f"max {args.max_time:g} s, {args.jobs} jobs"
    )
    print(table(rows))
    for r in rows:
        cov = "—" if r["coverage"] is None else f"{r['coverage']:.3f}"
        print(
            f"  {r['policy']} seed {r['seed']}: return {r['return']:.1f}, {r['reason']}, "
            f"coverage {cov}, {r['sim_time_s']:.1f} s sim, {r['wall_s']:.1f} s wall"
        )


if __name__ == "__main__":
    main()
