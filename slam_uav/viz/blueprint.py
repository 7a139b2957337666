"""The default rerun layout: the 3D scene, a top-down map view and one plot per metric group.

Both spatial views are ``Spatial3DView``s rooted at ``/world`` (so ``world``'s RIGHT_HAND_Z_UP
view coordinates apply); the map view is the same scene seen from straight above, restricted to
the map, the navigation overlays and the estimated vehicle. A ``GridMap`` (the occupancy grid)
is a 3D archetype placed in the world frame, which is why the map view is 3D and not a 2D view.

Below them a grid of ``TimeSeriesView``s, one per :data:`slam_uav.viz.metrics.METRIC_GROUPS`
entry, each rooted at ``/metrics/<group>`` (so a series of another unit never shares its axis);
a counter group shows rates, with the cumulative totals in a tab behind them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun.blueprint as rrb

from slam_uav.viz.metrics import METRIC_GROUPS, MetricGroup

MAP_VIEW_CONTENTS = [
    "+ /world/map/**",
    "+ /world/nav/**",
    "+ /world/est/**",
    "+ /world/truth/path",
    "+ /world/anchors",
]
METRIC_COLUMNS = 3
WHOLE_RUN_AXIS = rrb.TimeAxis(
    # Not LinkToGlobal: the global range is a window around the time cursor (rerun 0.41 drew
    # 70-125 s of a 100 s run) and it overrides the view's own range.
    link=rrb.components.LinkAxis.Independent,
    view_range=rrb.TimeRange(
        start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite()
    ),
)
"""Every plot's time axis spans the whole run, not a window around the time cursor."""


def default_blueprint(
    bounds_xy: np.ndarray | None = None, extra_groups: Sequence[MetricGroup] = ()
) -> rrb.Blueprint:
    """The default layout; ``bounds_xy`` ``[[xmin, ymin], [xmax, ymax]]`` (m, world frame).

    With bounds (the building's footprint), the scene camera looks at their centre obliquely
    from the south and the map view's camera straight down (x to the right, y up, as on a
    printed map), both at a distance that fits them; without, the viewer picks the cameras.
    ``extra_groups`` adds plots after the standard ones (e.g. for names no group claims).
    """
    scene = rrb.Spatial3DView(origin="/world", name="Scene", eye_controls=_scene_eye(bounds_xy))
    top = rrb.Spatial3DView(
        origin="/world",
        contents=MAP_VIEW_CONTENTS,
        name="Map (top)",
        eye_controls=_top_down_eye(bounds_xy),
    )
    plots = [_group_view(group) for group in (*METRIC_GROUPS, *extra_groups)]
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(scene, top, column_shares=[3, 2]),
            rrb.Grid(*plots, grid_columns=METRIC_COLUMNS, name="Metrics"),
            row_shares=[3, 2],
        ),
        collapse_panels=False,
    )


def metric_views(blueprint: rrb.Blueprint) -> list[rrb.TimeSeriesView]:
    """Every ``TimeSeriesView`` in ``blueprint``, depth first (also inside tabs)."""
    found: list[rrb.TimeSeriesView] = []

    def walk(item: object) -> None:
        if isinstance(item, rrb.TimeSeriesView):
            found.append(item)
        for child in getattr(item, "contents", None) or []:
            walk(child)

    walk(blueprint.root_container)
    return found


def _group_view(group: MetricGroup) -> rrb.View | rrb.Container:
    view = _time_series(f"/metrics/{group.key}", group.title, group)
    if not (group.counter and group.total_key):
        return view
    title = group.title.split(" (")[0] + " (total)"
    totals = _time_series(f"/metrics/{group.total_key}", title, group)
    return rrb.Tabs(view, totals, active_tab=0, name=group.title)


def _time_series(origin: str, name: str, group: MetricGroup) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(
        origin=origin,
        name=name,
        axis_x=WHOLE_RUN_AXIS,
        axis_y=rrb.ScalarAxis(range=group.y_range) if group.y_range else None,
        plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftTop, visible=group.legend),
    )


def _scene_eye(bounds_xy: np.ndarray | None) -> rrb.EyeControls3D | None:
    """Orbital eye south of and above the centre of ``bounds_xy``, framing the footprint."""
    if bounds_xy is None:
        return None
    lo, hi = np.asarray(bounds_xy, dtype=float).reshape(2, 2)
    centre = (lo + hi) / 2.0
    extent = max(float(np.max(hi - lo)), 2.0)
    return rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital,
        position=[centre[0], centre[1] - 0.6 * extent, 0.62 * extent],
        look_target=[centre[0], centre[1] - 0.05 * extent, 0.0],
        eye_up=[0.0, 0.0, 1.0],
    )


def _top_down_eye(bounds_xy: np.ndarray | None) -> rrb.EyeControls3D | None:
    """Orbital eye above the centre of ``bounds_xy`` looking down -z, image up = world +y."""
    if bounds_xy is None:
        return None
    lo, hi = np.asarray(bounds_xy, dtype=float).reshape(2, 2)
    centre = (lo + hi) / 2.0
    # A 60-ish degree vertical field of view sees about the height above the target.
    height = max(float(np.max(hi - lo)) * 1.1, 2.0)
    return rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital,
        position=[centre[0], centre[1], height],
        look_target=[centre[0], centre[1], 0.0],
        eye_up=[0.0, 1.0, 0.0],
    )
