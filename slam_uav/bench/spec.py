"""RunSpec: what one benchmark run is, for every kind of run a sweep makes.

A spec names the kind of run (``"nav"``: a planner flies a mission from a start pose;
``"slam"``: the scripted tour flown with one bench-slam estimator variant), the world, the
algorithm (the planner, or the variant), the start index, the seed and the config overrides
applied on top of the defaults. It is hashable and picklable (a worker process receives it),
and its :meth:`RunSpec.as_dict` is part of the result store's key: its fields and their JSON
form must not change, or every stored run would be redone.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

RUN_KINDS = ("nav", "slam")
"""The kinds of run a sweep makes."""


@dataclass(frozen=True)
class RunSpec:
    """One run: ``kind`` "nav" (``algorithm`` a planner) or "slam" (``algorithm`` a
    bench-slam variant, flown on the tour from start 0), and the config overrides applied on
    top of the defaults."""

    kind: str
    world: str
    algorithm: str
    start: int
    seed: int
    overrides: tuple[str, ...] = field(default_factory=tuple)
    #: quadrotors flying together (a team: ``start`` and the starts farthest from it)
    vehicles: int = 1
    #: injected faults, ``--fault`` strings (:func:`~slam_uav.config.parse_fault`)
    faults: tuple[str, ...] = field(default_factory=tuple)

    @staticmethod
    def nav(
        world: str, nav: str, start: int, seed: int, overrides=(), vehicles: int = 1, faults=()
    ) -> RunSpec:
        """A mission of planner ``nav`` from start ``start`` (a team of ``vehicles`` from
        :func:`~slam_uav.mission.team_mission.spread_starts` of it), with ``faults``."""
        return RunSpec("nav", world, nav, start, seed, tuple(overrides), vehicles, tuple(faults))

    @staticmethod
    def slam(world: str, variant: str, seed: int, overrides=()) -> RunSpec:
        """The tour with bench-slam estimator ``variant`` (start 0, as the tour flies)."""
        return RunSpec("slam", world, variant, 0, seed, tuple(overrides))

    def config_overrides(self) -> list[str]:
        """Every override of this run, in the order they apply: the spec's own, the seed and,
        for a SLAM run, its variant's settings."""
        from slam_uav.eval.slam_bench import VARIANTS

        extra = VARIANTS[self.algorithm] if self.kind == "slam" else []
        return [*self.overrides, f"seed={self.seed}", *extra]

    def config(self):
        """The run's :class:`~slam_uav.config.Config`: defaults, overrides, faults."""
        from slam_uav.config import load_config

        return load_config(None, self.config_overrides(), self.faults)

    def case(self) -> dict[str, Any]:
        """The run as its results name it (``"case"`` in runs.json and the rows' first
        columns): world, nav, start, seed for a mission; world, seed, variant for SLAM."""
        if self.kind == "nav":
            case = {"world": self.world, "nav": self.algorithm, "start": self.start}
            case["seed"] = self.seed
            return case | ({"vehicles": self.vehicles} if self.vehicles > 1 else {})
        if self.kind == "slam":
            return {"world": self.world, "seed": self.seed, "variant": self.algorithm}
        raise ValueError(f"unknown run kind {self.kind!r} (known: {', '.join(RUN_KINDS)})")

    def as_dict(self) -> dict[str, Any]:
        """The JSON form (part of the store key: do not change it)."""
        d = asdict(self)
        d["overrides"] = list(self.overrides)
        if self.vehicles == 1:  # the key of every single-vehicle run stays what it was
            del d["vehicles"]
        if self.faults:
            d["faults"] = list(self.faults)
        else:  # and that of every run without faults
            del d["faults"]
        return d

    @staticmethod
    def from_dict(d: dict[str, Any]) -> RunSpec:
        """The spec of :meth:`as_dict`'s output."""
        return RunSpec(
            d["kind"], d["world"], d["algorithm"], int(d["start"]), int(d["seed"]),
            tuple(d.get("overrides", ())), int(d.get("vehicles", 1)), tuple(d.get("faults", ())),
        )  # fmt: skip
