"""Train a small exploration policy on ``slam_uav/Explore-v0`` with Stable-Baselines3's PPO.

A starting point to copy, not a tuned agent: a few thousand velocity-action steps on the
small world (each step = 4 navigation periods = 0.2 s of simulated flight on the live SLAM
estimate), then the trained policy and a random one are flown on the same evaluation
episodes and their returns printed.

Needs the optional ``rl`` extra (PyTorch is large; not part of the test suite)::

    python3 -m pip install -e '.[rl]'
    python3 examples/train_ppo.py --steps 4096 --out /tmp/ppo_explore.zip
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np
from stable_baselines3 import PPO

import slam_uav.gym  # noqa: F401  (registers slam_uav/Explore-v0)
from slam_uav.gym.baselines import RandomPolicy, run_episode

ENV_KWARGS = {"world": "small", "action_type": "velocity", "frame_skip": 4, "max_time_s": 60}


def evaluate(env, act, seeds) -> list[float]:
    """Returns of ``act`` (obs -> action) on ``reset(seed=s)`` for each seed."""
    return [run_episode(env, act, s)["return"] for s in seeds]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4096, help="training env steps")
    ap.add_argument("--out", default="ppo_explore.zip", help="where the policy is saved")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    env = gymnasium.make("slam_uav/Explore-v0", **ENV_KWARGS)
    model = PPO("MultiInputPolicy", env, n_steps=512, batch_size=128, seed=args.seed, verbose=1)
    model.learn(total_timesteps=args.steps, progress_bar=False)
    model.save(args.out)

    seeds = [1000 + k for k in range(3)]
    trained = evaluate(env, lambda obs: model.predict(obs, deterministic=True)[0], seeds)
    random = evaluate(env, RandomPolicy(env.action_space, args.seed), seeds)
    env.close()
    print(f"saved {args.out}")
    print(
        f"return over {len(seeds)} episodes: trained {np.mean(trained):.1f} "
        f"({', '.join(f'{r:.1f}' for r in trained)}), random {np.mean(random):.1f} "
        f"({', '.join(f'{r:.1f}' for r in random)})"
    )


if __name__ == "__main__":
    main()
