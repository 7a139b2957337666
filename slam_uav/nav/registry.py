"""Planners by name: the built-ins, the entry-point group ``slam_uav.planners``, import paths.

``--nav NAME`` names a built-in (``explore``, ``target``, ``wall``, ``explore_lite``, ``tsp``)
or a planner that an installed distribution registers in the entry-point group
``slam_uav.planners``
(``NAME = "package.module:ClassName"``; ``pip install`` a package with one and it is there);
``--nav package.module:ClassName`` loads a class from an import path (the current directory
is searched first, so ``--nav my_planner:MyPlanner`` finds ``./my_planner.py``).

A planner is a class with

* ``name`` (str): its config section is ``nav.<name>`` (an entry point's name must equal it);
* ``config_type``: a :class:`~slam_uav.config.Section` subclass, the section's schema: its
  defaults are the planner's, ``--set nav.<name>.key=value`` and ``--config`` files set it,
  and an unknown key or a bad value is a user error;
* ``__init__(self, cfg, altitude_m)``: its section (a ``config_type``) and the cruise
  altitude, m, to hold in every command;
* ``step(inp: NavInput) -> VelocityCommand`` (map frame; :class:`NavInput` is all it sees),
  ``reframe(old_in_new)`` (the map frame moved, see :mod:`slam_uav.nav.base`),
  ``visuals() -> NavVisuals`` (what the recording draws) and ``stats() -> dict`` (its
  counters, ``results.json``'s ``nav_stats`` beside the safety layer's);
* attributes ``stops`` (destinations reached), ``done`` and ``done_reason`` (set when it ends
  the run), which the mission reads after every step.

A planner that breaks this (a missing module or class, an import that fails inside it, a
missing method or attribute, a bad ``config_type``) is a :class:`UserError` naming what is
wrong.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import os
import sys
from dataclasses import dataclass
from typing import Any

from slam_uav.config import NavConfig, Section
from slam_uav.errors import UserError
from slam_uav.nav.base import Planner

ENTRY_POINT_GROUP = "slam_uav.planners"
BUILTINS = {
    "explore": "slam_uav.nav.explore:ExplorePlanner",
    "target": "slam_uav.nav.target:TargetPlanner",
    "wall": "slam_uav.nav.wall_follow:WallFollower",
    "explore_lite": "slam_uav.nav.explore_lite:ExploreLitePlanner",
    "tsp": "slam_uav.nav.tsp:TspPlanner",
}
RESERVED = ("tour", *NavConfig.model_fields)  # names a plugin cannot take
METHODS = ("step", "reframe", "visuals", "stats")
ATTRIBUTES = ("stops", "done", "done_reason")


@dataclass(frozen=True)
class PlannerEntry:
    """One registered planner: its ``--nav`` name, its ``module:Class`` and where it came
    from (``built-in`` or ``entry point of DIST VERSION``)."""

    name: str
    target: str
    source: str

    @property
    def builtin(self) -> bool:
        return self.source == "built-in"


def registered() -> dict[str, PlannerEntry]:
    """Every planner ``--nav NAME`` can name: the built-ins, then the entry points (by name;
    one that takes a reserved name is left out)."""
    out = {name: PlannerEntry(name, target, "built-in") for name, target in BUILTINS.items()}
    for ep in sorted(importlib.metadata.entry_points(group=ENTRY_POINT_GROUP), key=_ep_key):
        if ep.name in out or ep.name in RESERVED:
            continue
        dist = ep.dist
        source = "entry point" + (f" of {dist.name} {dist.version}" if dist is not None else "")
        out[ep.name] = PlannerEntry(ep.name, ep.value, source)
    return out


def _ep_key(ep: importlib.metadata.EntryPoint) -> str:
    return ep.name


def is_import_path(nav: str) -> bool:
    return ":" in nav


def resolve(nav: str) -> type:
    """The planner class ``nav`` names (a registered name or ``package.module:Class``),
    checked against the protocol of the module docstring."""
    if is_import_path(nav):
        # like `python -m`: the current directory first; it stays for the plugin's own
        # later imports
        cwd = os.getcwd()
        if cwd not in sys.path:
            sys.path.insert(0, cwd)
        return load(nav, f"planner '{nav}'")
    entries = registered()
    if nav not in entries:
        raise UserError(
            f"unknown nav '{nav}' (known: tour, {', '.join(entries)}; "
            "or package.module:ClassName; `slam-uav planners` lists them)"
        )
    entry = entries[nav]
    cls = load(entry.target, f"planner '{nav}' ({entry.source}: {entry.target})")
    if cls.name != nav:
        raise UserError(
            f"planner '{nav}' ({entry.source}) is a class named '{cls.name}': "
            "the entry point's name must be the planner's name"
        )
    return cls


def load(target: str, label: str) -> type:
    """Import ``module:Class`` and check the class (see the module docstring)."""
    module_name, _, attr = target.partition(":")
    if not module_name or not attr:
        raise UserError(f"{label}: expected package.module:ClassName")
    module = _import(module_name, label)
    cls: Any = module
    for part in attr.split("."):
        if not hasattr(cls, part):
            raise UserError(f"{label}: module '{module_name}' has no attribute '{attr}'")
        cls = getattr(cls, part)
    check_class(cls, label)
    return cls


def _import(module_name: str, label: str) -> Any:
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name is not None and (module_name + ".").startswith(exc.name + "."):
            raise UserError(f"{label}: no module named '{module_name}'") from None
        raise UserError(f"{label}: importing '{module_name}' failed: {_one_line(exc)}") from None
    except Exception as exc:  # anything the plugin's own import raises
        raise UserError(f"{label}: importing '{module_name}' failed: {_one_line(exc)}") from None


def check_class(cls: Any, label: str) -> None:
    """``cls`` is a planner class: ``name``, ``config_type`` and the methods, else a
    :class:`UserError` naming what is missing."""
    if not isinstance(cls, type):
        raise UserError(f"{label}: {cls!r} is not a class")
    missing = [m for m in METHODS if not callable(getattr(cls, m, None))]
    missing += [a for a in ("name", "config_type") if not hasattr(cls, a)]
    if missing:
        raise UserError(f"{label}: {cls.__name__} is not a planner: it has no {', '.join(missing)}")
    if not isinstance(cls.name, str) or not cls.name.isidentifier():
        raise UserError(f"{label}: {cls.__name__}.name must be an identifier, not {cls.name!r}")
    config_type = cls.config_type
    if not (isinstance(config_type, type) and issubclass(config_type, Section)):
        raise UserError(
            f"{label}: {cls.__name__}.config_type must be a subclass of slam_uav.config.Section"
        )


def check_sections(nav_cfg: NavConfig, planner: type | None) -> None:
    """Every plugin section of ``nav_cfg`` names a known planner (``planner``, the one about
    to fly, or a registered one), else a :class:`UserError`."""
    given = nav_cfg.plugin_sections()
    if not given:
        return
    known = set(registered())
    if planner is not None:
        known.add(planner.name)
    for name in given:
        if name not in known:
            raise UserError(
                f"config section 'nav.{name}' names no known planner "
                f"(known: {', '.join(sorted(known))})"
            )


def build(cls: type, nav_cfg: NavConfig, altitude_m: float, label: str) -> Planner:
    """Construct the planner ``cls`` with its validated section; check what it holds."""
    section = nav_cfg.section(cls.name, cls.config_type)
    builtin = cls.__module__.startswith("slam_uav.")
    if builtin:
        planner = cls(section, altitude_m)
    else:
        try:
            planner = cls(section, altitude_m)
        except Exception as exc:  # a plugin that cannot start is the user's to fix
            raise UserError(
                f"{label}: {cls.__name__}(cfg, altitude_m) failed: {_one_line(exc)}"
            ) from None
    missing = [a for a in ATTRIBUTES if not hasattr(planner, a)]
    if missing:
        raise UserError(f"{label}: {cls.__name__} is not a planner: it has no {', '.join(missing)}")
    check_stats(planner.stats(), label)
    return planner


def check_stats(stats: Any, label: str) -> dict[str, Any]:
    """``stats`` is what :meth:`Planner.stats` must return: a dict with str keys."""
    if not isinstance(stats, dict) or not all(isinstance(k, str) for k in stats):
        raise UserError(f"{label}: stats() must return a dict of named counters, not {stats!r}")
    return stats


def describe(entry: PlannerEntry) -> tuple[str, str]:
    """``(section, summary)`` of a registered planner for a listing; a planner that does not
    load says why instead."""
    try:
        cls = load(entry.target, f"planner '{entry.name}'")
    except UserError as exc:
        return "-", f"does not load: {exc}"
    doc = (cls.__doc__ or "").strip().splitlines()
    return f"nav.{cls.name}", doc[0] if doc else ""


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
