"""Frontier choice in a team: Burgard's utility discount near the goals teammates claimed.

Burgard et al. ("Coordinated multi-robot exploration", IEEE T-RO 2005) give every frontier
target a utility that drops near targets other robots have already chosen, and each robot
takes the target of the best utility minus travel cost. Here a candidate's utility is 1
times, per claimed goal, ``min(1, d / claim_radius_m)`` (nothing left on top of a claim,
linear in the distance, as the paper's visibility-based discount falls off with range), and
it is worth ``utility_m`` metres of travel. Frames: the shared world frame, m.
"""

from __future__ import annotations

import numpy as np

from slam_uav.nav.base import TeamView


def discounted_utility(
    goals_xy: np.ndarray, taken_xy: np.ndarray, range_m: float, utility: np.ndarray | None = None
) -> np.ndarray:
    """Utility of each goal (G, 2) once goals ``taken_xy`` (T, 2) are claimed: ``utility`` (1
    each by default) times the product over taken goals of ``min(1, d / range_m)``."""
    goals = np.asarray(goals_xy, dtype=float).reshape(-1, 2)
    taken = np.asarray(taken_xy, dtype=float).reshape(-1, 2)
    base = np.ones(len(goals)) if utility is None else np.asarray(utility, dtype=float).copy()
    if len(taken) == 0 or len(goals) == 0:
        return base
    d = np.hypot(*(goals[:, None, :] - taken[None, :, :]).transpose(2, 0, 1))
    return base * np.clip(d / range_m, 0.0, 1.0).prod(axis=1)


def team_order(
    candidates_xy: np.ndarray,
    here_xy: np.ndarray,
    team: TeamView | None,
    claim_radius_m: float,
    utility_m: float,
) -> np.ndarray:
    """Indices of ``candidates_xy`` (C, 2), best first: straight-line distance from
    ``here_xy`` minus ``utility_m`` times the discounted utility (the distance alone with
    no team, no claims or ``utility_m`` 0, so a single vehicle keeps the paper's rule)."""
    score = np.hypot(*(np.asarray(candidates_xy) - here_xy).T)
    claims = np.zeros((0, 2)) if team is None else team.claimed_goals()
    if len(claims) and utility_m > 0:
        score = score - utility_m * discounted_utility(candidates_xy, claims, claim_radius_m)
    return np.argsort(score, kind="stable")
