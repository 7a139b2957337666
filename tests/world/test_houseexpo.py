"""HouseExpo JSON plans as worlds: hand-made contours, the shared real plan, broken files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from slam_uav.errors import UserError
from slam_uav.io.houseexpo import signed_area_m2
from slam_uav.world.houseexpo import import_houseexpo
from slam_uav.world.world_completion import START_CLEARANCE_M, navigable_space

ROOT = Path(__file__).resolve().parents[2]
SHARED_PLAN = (
    ROOT.parent / "shared" / "datasets" / "houseexpo" / "1f99717550c31ae321ca2313edceedcc.json"
)

# two 4 m x 4 m rooms side by side; the wall between them is a 0.12 m slit from the top
# (y 2.5 .. 4) and one from the bottom (y 0 .. 1.2), leaving a 1.3 m doorway
TWO_ROOMS = [
    [0, 0], [4.0, 0], [4.0, 1.2], [4.12, 1.2], [4.12, 0], [8.12, 0], [8.12, 4], [4.12, 4],
    [4.12, 2.5], [4.0, 2.5], [4.0, 4], [0, 4],
]  # fmt: skip


def _write(tmp_path: Path, data, name: str = "plan.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def _inside_wall(spec, xy: np.ndarray) -> np.ndarray:
    return np.any([b.contains_xy(xy[:, 0], xy[:, 1]) for b in spec.wall_boxes()], axis=0)


def test_two_rooms_keep_their_size_and_the_slit_is_a_wall(tmp_path):
    spec = import_houseexpo(_write(tmp_path, {"verts": TWO_ROOMS, "id": "Two-Rooms"}))
    assert spec.name == "houseexpo_two_rooms"
    assert len(spec.walls) == len(TWO_ROOMS) and len(spec.starts) == 10
    # inner faces on the contour: 1 cm inside is free, 1 cm outside is wall
    assert not _inside_wall(spec, np.array([[0.01, 2.0], [2.0, 3.99], [4.13, 3.0]])).any()
    assert _inside_wall(spec, np.array([[-0.01, 2.0], [2.0, 4.01], [4.06, 3.0]])).all()
    nav = navigable_space(spec.solids())
    assert nav.components == 1
    polygon = abs(signed_area_m2(np.array(TWO_ROOMS, dtype=float)))
    assert nav.interior_area_m2 == pytest.approx(polygon, rel=0.03)
    # both rooms hold starts, all reachable from each other with clearance
    rows, cols = nav.cells(np.array([s.xy for s in spec.starts]))
    assert nav.region[rows, cols].all()
    assert (nav.clearance_m[rows, cols] >= START_CLEARANCE_M - 1e-9).all()
    xs = np.array([s.x for s in spec.starts])
    assert (xs < 4.0).any() and (xs > 4.12).any()
    assert len(spec.anchors) >= 4 and spec.tour == []


def test_an_explicit_closing_vertex_and_clockwise_order_give_the_same_walls(tmp_path):
    ccw = import_houseexpo(_write(tmp_path, {"verts": TWO_ROOMS, "id": "a"}, "a.json"))
    closed_cw = [*TWO_ROOMS[::-1], TWO_ROOMS[-1]]
    cw = import_houseexpo(_write(tmp_path, {"verts": closed_cw, "id": "a"}, "b.json"))
    assert len(cw.walls) == len(ccw.walls)
    assert cw.bounds_xy() == pytest.approx(ccw.bounds_xy())


def test_the_shared_houseexpo_plan():
    if not SHARED_PLAN.is_file():
        pytest.skip(f"HouseExpo plan not found at {SHARED_PLAN} (see ../shared/datasets/README.md)")
    spec = import_houseexpo(SHARED_PLAN)
    verts = np.array(json.loads(SHARED_PLAN.read_text())["verts"], dtype=float)
    assert len(spec.walls) == len(verts) == 31
    x0, y0, x1, y1 = spec.bounds_xy()  # 6.4 m x 4.8 m plan, walls 0.1 m outside it
    assert (x0, y0) == pytest.approx((0.0, 0.0), abs=0.02)
    assert (x1, y1) == pytest.approx((6.5, 4.9), abs=0.02)
    nav = navigable_space(spec.solids())
    assert nav.components == 1
    assert nav.interior_area_m2 == pytest.approx(abs(signed_area_m2(verts)), rel=0.03)
    rows, cols = nav.cells(np.array([s.xy for s in spec.starts]))
    assert nav.region[rows, cols].all()
    xs = np.array([s.x for s in spec.starts])
    assert (xs < 2.88).any() and (xs > 3.0).any()  # kitchen and living room
    assert len(spec.anchors) >= 4


BAD = [
    ('{"verts": [[0, 0], [1, 0]', "not valid JSON"),
    ("[1, 2, 3]", "JSON object"),
    ({"id": "x"}, "'verts' must be a list"),
    ({"verts": [[0, 0], [4, 0], [4]]}, "verts[2] is not an [x, y] pair"),
    ({"verts": [[0, 0], [4, 0]]}, "does not close: it has 2 distinct vertices"),
    ({"verts": [[0, 0], [4, 0], [4, 0], [0, 0]]}, "does not close: it has 2 distinct"),
    ({"verts": [[0, 0], [6, 0], [0, 3], [3, 5]]}, "does not close: edges 1 and 3 cross"),
    ({"verts": [[0, 0], [4, 0], [8, 0]]}, "does not close: it encloses 0"),
    ('{"verts": [[0, 0], [4, NaN], [4, 4]]}', "non-finite"),
]


@pytest.mark.parametrize(("content", "needle"), BAD)
def test_bad_plans_are_one_line_user_errors(tmp_path, content, needle):
    with pytest.raises(UserError) as excinfo:
        import_houseexpo(_write(tmp_path, content))
    message = str(excinfo.value)
    assert needle in message and "\n" not in message
