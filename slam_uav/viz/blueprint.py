"""The default rerun layout: the 3D scene, a top-down map view and the metrics plots.

All views are ``Spatial3DView``s rooted at ``/world`` (so ``world``'s RIGHT_HAND_Z_UP view
coordinates apply); the map view is the same scene seen from straight above, restricted to the
map, the navigation overlays and the estimated vehicle. A ``GridMap`` (the occupancy grid) is a
3D archetype placed in the world frame, which is why the map view is 3D and not a 2D view.
"""

from __future__ import annotations

import numpy as np
import rerun.blueprint as rrb

MAP_VIEW_CONTENTS = [
    "+ /world/map/**",
    "+ /world/nav/**",
    "+ /world/est/**",
    "+ /world/truth/path",
    "+ /world/anchors",
]


def default_blueprint(bounds_xy: np.ndarray | None = None) -> rrb.Blueprint:
    """The default layout; ``bounds_xy`` ``[[xmin, ymin], [xmax, ymax]]`` (m, world frame).

    With bounds, the map view's camera looks straight down at their centre from a height that
    fits them (x to the right, y up, as on a printed map); without, the viewer picks a camera.
    """
    scene = rrb.Spatial3DView(origin="/world", name="Scene")
    top = rrb.Spatial3DView(
        origin="/world",
        contents=MAP_VIEW_CONTENTS,
        name="Map (top)",
        eye_controls=_top_down_eye(bounds_xy),
    )
    metrics = rrb.TimeSeriesView(origin="/metrics", name="Metrics")
    return rrb.Blueprint(
        rrb.Horizontal(scene, rrb.Vertical(top, metrics), column_shares=[3, 2]),
        collapse_panels=False,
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
