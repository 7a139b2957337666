"""Collision counting from contact points (evaluation only).

A collision is the onset of contact with a world link: touching the same link on consecutive
steps is one collision. Floor contacts count only once the vehicle is airborne (standing on its
legs before take-off is not a collision).
"""

from __future__ import annotations

from collections.abc import Iterable


class CollisionCounter:
    def __init__(self, floor_links: Iterable[str]) -> None:
        self._floor = frozenset(floor_links)
        self._touching: frozenset[str] = frozenset()
        self.count = 0
        self.events: list[tuple[float, str]] = []

    def update(self, t: float, touched: frozenset[str], airborne: bool) -> int:
        """Register this step's contacts; returns the number of new collisions."""
        relevant = touched if airborne else touched - self._floor
        new = relevant - self._touching
        self._touching = relevant
        for name in sorted(new):
            self.events.append((t, name))
        self.count += len(new)
        return len(new)
