"""Which plot a named scalar belongs to (pure, no rerun).

A mission logs flat names (``altitude_m``, ``rotor_speed_2_rads``, ``uwb_ranges_rejected_nlos``,
...). The recorder files each one under ``metrics/<group>/<name>`` and the default blueprint
shows one time-series view per group, so that series of one unit share an axis and a cumulative
counter in the tens of thousands never flattens an altitude in metres. Counters (cumulative
totals) are plotted as rates, ``metrics/<rate group>/<name>_per_s``, and their totals are kept
in a group of their own (``metrics/<total group>/<name>``) shown in a tab behind the rates.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MetricGroup:
    """One plot: ``key`` is the entity path segment under ``metrics/``, ``title`` the view name.

    A name belongs to the first group one of whose ``prefixes`` it starts with. ``counter``
    groups hold cumulative totals: the recorder logs their rate (``<name>_per_s``, over
    ``RATE_WINDOW_S``) here and the totals under ``total_key``. ``y_range`` fixes the axis.
    """

    key: str
    title: str
    prefixes: tuple[str, ...]
    counter: bool = False
    total_key: str | None = None
    y_range: tuple[float, float] | None = None
    legend: bool = True


RATE_WINDOW_S = 1.0
"""A counter's rate is its increase over the last second of samples, divided by their span."""

METRIC_GROUPS: tuple[MetricGroup, ...] = (
    MetricGroup("altitude", "Altitude (m)", ("altitude_",)),
    MetricGroup("speed", "Horizontal speed (m/s)", ("speed_",), legend=False),
    MetricGroup("coverage", "Coverage (fraction)", ("coverage",), y_range=(0.0, 1.0), legend=False),
    MetricGroup("uwb_innovation", "UWB innovation (m)", ("uwb_innovation_",)),
    MetricGroup("rotor_speed", "Rotor speeds (rad/s)", ("rotor_speed_",)),
    MetricGroup(
        "health",
        "Estimator health (0 ok, 1 degraded, 2 lost)",
        ("health_",),
        y_range=(0.0, 2.0),
        legend=False,
    ),
    MetricGroup(
        "uwb_rejected_rate",
        "UWB ranges rejected (1/s)",
        ("uwb_ranges_rejected_",),
        counter=True,
        total_key="uwb_rejected_total",
    ),
)
OTHER_GROUP = MetricGroup("other", "Other metrics", ())
"""Names no group claims; its view is added to the blueprint once such a name is logged."""


def metric_group(name: str) -> MetricGroup:
    """The group ``name`` is plotted in (:data:`OTHER_GROUP` if none claims it)."""
    for group in METRIC_GROUPS:
        if any(name.startswith(prefix) for prefix in group.prefixes):
            return group
    return OTHER_GROUP


def metric_path(name: str) -> str:
    """Entity path of the plotted series of ``name`` (a counter's is its rate)."""
    group = metric_group(name)
    leaf = f"{name}_per_s" if group.counter else name
    return f"metrics/{group.key}/{leaf}"


def total_path(name: str) -> str | None:
    """Entity path of a counter's cumulative total, ``None`` for a name that is no counter."""
    group = metric_group(name)
    return f"metrics/{group.total_key}/{name}" if group.counter and group.total_key else None
