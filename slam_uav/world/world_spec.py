"""Declarative indoor worlds: the YAML spec, its loader and the solids it describes.

Frame: world frame (REP-103), x and y on the floor, z up, metres; the floor's top is z = 0 and
the ceiling's underside is ``wall_height_m``. Angles in the YAML are degrees counter-clockwise
from +x (``yaw_deg``); the geometry primitives carry radians.

A wall is the box that runs along its centre line from ``start`` to ``end``, extended by half its
thickness at both ends so walls meeting at a corner point close the corner. A door is a
full-height gap in its wall, ``center_m`` metres along the wall from ``start``.

This module is pure geometry (numpy, pydantic, yaml): no pybullet. The URDF is generated from
a spec by :mod:`slam_uav.world.world_urdf`: committed next to the spec for the shipped worlds,
written into a cache at load time for imported and generated ones
(:mod:`slam_uav.world.world_source`).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from slam_uav.errors import UserError
from slam_uav.limits import (
    MAX_COORDINATE_M,
    check_extent,
    extent_problem,
)

Coordinate = Annotated[float, Field(ge=-MAX_COORDINATE_M, le=MAX_COORDINATE_M)]
"""A world coordinate, m: finite and within :data:`slam_uav.limits.MAX_COORDINATE_M`."""
XY = tuple[Coordinate, Coordinate]
XYZ = tuple[Coordinate, Coordinate, Coordinate]

PERSON_RADIUS_M = 0.25
PERSON_HEIGHT_M = 1.8
CUBE_EDGE_M = 1.0
BARRIER_LENGTH_M = 2.0
BARRIER_THICKNESS_M = 0.1
BARRIER_HEIGHT_M = 1.2
LIDAR_PLANE_Z_M = 0.9
"""Height of the scan plane above the floor at cruise altitude; every obstacle must cut it."""
START_COUNT = 10
ANCHOR_WALL_OFFSET_M = 0.05
"""UWB anchors sit this far off their wall's surface, into the room."""
SLAB_THICKNESS_M = 0.1
"""Thickness of the floor and ceiling boxes."""
_NAME_PATTERN = r"^[a-z][a-z0-9_]*$"


# --------------------------------------------------------------------------- geometry


@dataclass(frozen=True, slots=True)
class Box:
    """A box standing upright: ``center`` (m, world), ``half_extents`` (m, box frame), yaw (rad).

    The box frame is the world frame rotated by ``yaw_rad`` about z; roll and pitch are zero.
    """

    name: str
    center: XYZ
    half_extents: XYZ
    yaw_rad: float = 0.0

    @property
    def z_min(self) -> float:
        return self.center[2] - self.half_extents[2]

    @property
    def z_max(self) -> float:
        return self.center[2] + self.half_extents[2]

    def spans_z(self, z_m: float) -> bool:
        """True when the horizontal plane at height ``z_m`` cuts the box."""
        return self.z_min <= z_m <= self.z_max

    def _local_xy(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        dx = np.asarray(x, dtype=float) - self.center[0]
        dy = np.asarray(y, dtype=float) - self.center[1]
        return c * dx + s * dy, -s * dx + c * dy

    def footprint_xy(self) -> np.ndarray:
        """The four footprint corners, ``(4, 2)`` world xy, counter-clockwise."""
        hx, hy = self.half_extents[0], self.half_extents[1]
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.array(self.center[:2])

    def aabb_xy(self) -> tuple[float, float, float, float]:
        """Axis-aligned footprint bounds ``(x_min, y_min, x_max, y_max)``, m."""
        pts = self.footprint_xy()
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def contains_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Boolean mask of the points (world xy, m) inside the footprint (boundary included)."""
        lx, ly = self._local_xy(x, y)
        return (np.abs(lx) <= self.half_extents[0]) & (np.abs(ly) <= self.half_extents[1])

    def distance_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Signed distance (m) from points (world xy) to the footprint; negative inside."""
        lx, ly = self._local_xy(x, y)
        qx = np.abs(lx) - self.half_extents[0]
        qy = np.abs(ly) - self.half_extents[1]
        outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
        return outside + np.minimum(np.maximum(qx, qy), 0.0)


@dataclass(frozen=True, slots=True)
class Cylinder:
    """An upright cylinder: ``center`` (m, world, mid-height), ``radius`` and ``height`` (m)."""

    name: str
    center: XYZ
    radius: float
    height: float

    @property
    def z_min(self) -> float:
        return self.center[2] - 0.5 * self.height

    @property
    def z_max(self) -> float:
        return self.center[2] + 0.5 * self.height

    def spans_z(self, z_m: float) -> bool:
        """True when the horizontal plane at height ``z_m`` cuts the cylinder."""
        return self.z_min <= z_m <= self.z_max

    def aabb_xy(self) -> tuple[float, float, float, float]:
        """Axis-aligned footprint bounds ``(x_min, y_min, x_max, y_max)``, m."""
        x, y, r = self.center[0], self.center[1], self.radius
        return x - r, y - r, x + r, y + r

    def contains_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Boolean mask of the points (world xy, m) inside the footprint disc."""
        return self.distance_xy(x, y) <= 0.0

    def distance_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Signed distance (m) from points (world xy) to the footprint disc; negative inside."""
        dx = np.asarray(x, dtype=float) - self.center[0]
        dy = np.asarray(y, dtype=float) - self.center[1]
        return np.hypot(dx, dy) - self.radius


Solid = Box | Cylinder


# --------------------------------------------------------------------------- spec models


class _Model(BaseModel):
    # no NaN or infinity in any number of a spec: geometry of them is meaningless
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Door(_Model):
    """A full-height gap in a wall."""

    center_m: float = Field(
        description="distance along the wall from its start to the door centre, m"
    )
    width_m: float = Field(ge=1.0, le=20.0, description="clear width of the gap, m")


class Wall(_Model):
    """A straight wall along its centre line ``start`` -> ``end`` (world xy, m)."""

    start: XY
    end: XY
    thickness_m: float = Field(0.15, gt=0.0, le=1.0)
    height_m: float | None = Field(None, gt=0.0, description="None: the world's wall height")
    doors: list[Door] = Field(default_factory=list)

    @property
    def length_m(self) -> float:
        return math.dist(self.start, self.end)

    @property
    def yaw_rad(self) -> float:
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    @model_validator(mode="after")
    def _doors_fit(self) -> Wall:
        length = self.length_m
        if length < 1e-6:
            raise ValueError(f"wall from {self.start} to {self.end} has zero length")
        spans = sorted(
            (d.center_m - 0.5 * d.width_m, d.center_m + 0.5 * d.width_m) for d in self.doors
        )
        for i, d in enumerate(self.doors):
            lo, hi = d.center_m - 0.5 * d.width_m, d.center_m + 0.5 * d.width_m
            if lo < -1e-9 or hi > length + 1e-9:
                raise ValueError(
                    f"door {i} (centre {d.center_m:g} m, width {d.width_m:g} m) does not fit "
                    f"in a wall {length:g} m long"
                )
        for (_, hi), (lo, _) in zip(spans, spans[1:], strict=False):
            if lo < hi:
                raise ValueError("doors of a wall overlap")
        return self

    def pieces(self, index: int, default_height_m: float) -> list[Box]:
        """The wall's boxes between its doors, named ``wall_{index}_{j}``, in order from start."""
        height = self.height_m if self.height_m is not None else default_height_m
        half_t = 0.5 * self.thickness_m
        cuts = [-half_t]
        for d in sorted(self.doors, key=lambda d: d.center_m):
            cuts += [d.center_m - 0.5 * d.width_m, d.center_m + 0.5 * d.width_m]
        cuts.append(self.length_m + half_t)
        ux = (self.end[0] - self.start[0]) / self.length_m
        uy = (self.end[1] - self.start[1]) / self.length_m
        boxes: list[Box] = []
        for a, b in zip(cuts[::2], cuts[1::2], strict=True):
            if b - a < 1e-6:
                continue
            mid = 0.5 * (a + b)
            boxes.append(
                Box(
                    name=f"wall_{index}_{len(boxes)}",
                    center=(self.start[0] + ux * mid, self.start[1] + uy * mid, 0.5 * height),
                    half_extents=(0.5 * (b - a), half_t, 0.5 * height),
                    yaw_rad=self.yaw_rad,
                )
            )
        return boxes


ObstacleKind = Literal["person", "cube", "barrier"]


class Obstacle(_Model):
    """A free-standing obstacle of fixed dimensions per kind, standing on the floor.

    ``person``: cylinder r = 0.25 m, 1.8 m tall; ``cube``: 1 m box; ``barrier``: 2.0 m long
    (along its yaw) x 0.1 m thick x 1.2 m tall. The solid (and URDF link) is named ``name``,
    which starts with the kind (``person_2``) so viewers can tell the kind from the name.
    """

    name: str = Field(pattern=_NAME_PATTERN)
    kind: ObstacleKind
    position: XY
    yaw_deg: float = 0.0

    @model_validator(mode="after")
    def _name_starts_with_kind(self) -> Obstacle:
        if not self.name.startswith(self.kind):
            raise ValueError(f"obstacle name '{self.name}' must start with its kind '{self.kind}'")
        return self

    def solid(self) -> Solid:
        x, y = self.position
        if self.kind == "person":
            return Cylinder(
                self.name, (x, y, 0.5 * PERSON_HEIGHT_M), PERSON_RADIUS_M, PERSON_HEIGHT_M
            )
        if self.kind == "cube":
            h = 0.5 * CUBE_EDGE_M
            return Box(self.name, (x, y, h), (h, h, h), math.radians(self.yaw_deg))
        half = (0.5 * BARRIER_LENGTH_M, 0.5 * BARRIER_THICKNESS_M, 0.5 * BARRIER_HEIGHT_M)
        return Box(self.name, (x, y, half[2]), half, math.radians(self.yaw_deg))


class Anchor(_Model):
    """A UWB anchor: surveyed 3D position (world, m), 0.05 m off a wall surface into the room."""

    id: int = Field(ge=0)
    position: XYZ


class StartPose(_Model):
    """A take-off pose on the floor: position (world xy, m) and heading (deg, CCW from +x)."""

    x: Coordinate
    y: Coordinate
    yaw_deg: float = 0.0

    @property
    def yaw_rad(self) -> float:
        return math.radians(self.yaw_deg)

    @property
    def xy(self) -> XY:
        return (self.x, self.y)


class WorldSpec(_Model):
    """One world: walls with doors, obstacles, UWB anchors, 10 start poses and a scripted tour.

    ``tour`` is a waypoint polyline (world xy, m) flown from start 0 at cruise altitude; it is
    empty for imported and generated worlds (no scripted path: ``--nav tour`` and the SLAM
    benchmark refuse them, see :meth:`check_tour`).
    ``floor_margin_m`` is how far the floor and ceiling slabs reach beyond the solids.
    """

    name: str = Field(pattern=_NAME_PATTERN)
    description: str = ""
    wall_height_m: float = Field(2.5, gt=1.0, le=10.0)
    floor_margin_m: float = Field(1.0, ge=0.0, le=10.0)
    walls: list[Wall] = Field(min_length=1)
    obstacles: list[Obstacle] = Field(default_factory=list)
    anchors: list[Anchor] = Field(default_factory=list)
    starts: list[StartPose]
    tour: list[XY] = Field(default_factory=list)

    _source_path: Path | None = PrivateAttr(default=None)
    _urdf_path: Path | None = PrivateAttr(default=None)

    @field_validator("starts")
    @classmethod
    def _ten_starts(cls, v: list[StartPose]) -> list[StartPose]:
        if len(v) != START_COUNT:
            raise ValueError(f"a world needs exactly {START_COUNT} start poses, got {len(v)}")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> WorldSpec:
        ids = [a.id for a in self.anchors]
        if len(set(ids)) != len(ids):
            raise ValueError(f"anchor ids must be unique, got {ids}")
        names = [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            raise ValueError("obstacle names must be unique")
        for a in self.anchors:
            if not 0.0 < a.position[2] < self.wall_height_m:
                raise ValueError(f"anchor {a.id} height {a.position[2]:g} m is outside the room")
        for i, w in enumerate(self.walls):
            if w.height_m is not None and w.height_m > self.wall_height_m:
                raise ValueError(f"wall {i} is taller than the ceiling ({self.wall_height_m:g} m)")
        problem = extent_problem(*self.bounds_xy())  # slam_uav/limits.py: before any raster
        if problem:
            raise ValueError(f"the world is too large: {problem} (limit, see slam_uav/limits.py)")
        return self

    def outside_footprint(self) -> str | None:
        """Which start or tour waypoint lies outside the solids' footprint (where the world's
        rasters end), or None."""
        x0, y0, x1, y1 = self.bounds_xy()
        points = [(f"start {i}", s.xy) for i, s in enumerate(self.starts)]
        points += [(f"tour waypoint {i}", p) for i, p in enumerate(self.tour)]
        for what, (x, y) in points:
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                return f"{what} ({x:g}, {y:g}) lies outside the walls' footprint"
        return None

    # -- geometry -----------------------------------------------------------------------

    def wall_boxes(self) -> list[Box]:
        """Every wall piece, in wall order then along each wall."""
        return [b for i, w in enumerate(self.walls) for b in w.pieces(i, self.wall_height_m)]

    def obstacle_solids(self) -> list[Solid]:
        """Every obstacle's solid, in spec order."""
        return [o.solid() for o in self.obstacles]

    def solids(self) -> list[Solid]:
        """Wall pieces then obstacles: all that belongs to the 2D map (not floor or ceiling)."""
        return [*self.wall_boxes(), *self.obstacle_solids()]

    def bounds_xy(self) -> tuple[float, float, float, float]:
        """Footprint bounds of all solids ``(x_min, y_min, x_max, y_max)``, m."""
        return solids_bounds_xy(self.solids())

    def _slab(self, name: str, z_center: float) -> Box:
        x0, y0, x1, y1 = self.bounds_xy()
        m = self.floor_margin_m
        return Box(
            name,
            (0.5 * (x0 + x1), 0.5 * (y0 + y1), z_center),
            (0.5 * (x1 - x0) + m, 0.5 * (y1 - y0) + m, 0.5 * SLAB_THICKNESS_M),
        )

    def floor_box(self) -> Box:
        """The floor slab (top face at z = 0), named ``floor``; not part of the 2D map."""
        return self._slab("floor", -0.5 * SLAB_THICKNESS_M)

    def ceiling_box(self) -> Box:
        """The ceiling slab (bottom face at ``wall_height_m``), named ``ceiling``."""
        return self._slab("ceiling", self.wall_height_m + 0.5 * SLAB_THICKNESS_M)

    @property
    def source_path(self) -> Path | None:
        """The YAML file this spec was loaded from, if any."""
        return self._source_path

    @property
    def urdf_file(self) -> Path:
        """The URDF to load: the one set by :meth:`use_urdf` (a generated one), else the
        committed one next to the YAML it came from, else the shipped one in :func:`worlds_dir`."""
        if self._urdf_path is not None:
            return self._urdf_path
        if self._source_path is not None:
            return self._source_path.with_suffix(".urdf")
        return urdf_path(self.name)

    def use_urdf(self, path: Path) -> None:
        """Load the world from ``path`` (a URDF generated from this spec) from now on."""
        self._urdf_path = Path(path)

    def check_tour(self) -> None:
        """Raise :class:`UserError` when the world has no scripted tour to fly."""
        if not self.tour:
            raise UserError(
                f"world '{self.name}' has no scripted tour (imported and generated worlds have "
                "none): use --nav target, wall or explore"
            )

    def check_start(self, index: int) -> None:
        """Raise :class:`UserError` unless ``index`` names one of the start poses."""
        if not 0 <= index < len(self.starts):
            raise UserError(
                f"start {index} out of range: world '{self.name}' has starts "
                f"0..{len(self.starts) - 1}"
            )

    def tour_length_m(self) -> float:
        """Length of the tour polyline from start 0 through every waypoint, m (0 without one)."""
        pts = np.array([self.starts[0].xy, *self.tour])
        return float(np.hypot(*np.diff(pts, axis=0).T).sum())


# --------------------------------------------------------------------------- loading


def worlds_dir() -> Path:
    """The folder of world specs and URDF (the installed package ``slam_uav.worlds``)."""
    return Path(str(files("slam_uav.worlds")))


def list_world_names() -> list[str]:
    """Names of the worlds shipped in :func:`worlds_dir`, sorted."""
    return sorted(p.stem for p in worlds_dir().glob("*.yaml"))


def urdf_path(spec_name: str) -> Path:
    """Where the committed URDF of a shipped world lives."""
    return worlds_dir() / f"{spec_name}.urdf"


def _looks_like_path(text: str) -> bool:
    return text.lower().endswith((".yaml", ".yml")) or os.sep in text or "/" in text


def load_world_spec(name_or_path: str | Path) -> WorldSpec:
    """Load a shipped world by name (``"map2"``) or a spec file by path (``.yaml``/``.yml``).

    Raises :class:`UserError` with one line naming the problem (unknown world, missing or
    unreadable file, invalid YAML, invalid spec).
    """
    if isinstance(name_or_path, Path) or _looks_like_path(str(name_or_path)):
        path = Path(name_or_path)
        if not path.is_file():
            raise UserError(f"world spec file {path} not found")
    else:
        known = list_world_names()
        if name_or_path not in known:
            raise UserError(f"unknown world '{name_or_path}' (known: {', '.join(known)})")
        path = worlds_dir() / f"{name_or_path}.yaml"
    return _load_file(path)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem_mark is not None:
        return f"{exc.problem} at line {exc.problem_mark.line + 1}"
    text = str(exc).splitlines()
    return text[0] if text else type(exc).__name__


def _load_file(path: Path) -> WorldSpec:
    try:
        text = path.read_text()
    except OSError as exc:
        raise UserError(f"cannot read world spec {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise UserError(f"world spec {path} is not a text YAML file") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise UserError(f"world spec {path} is not valid YAML: {_yaml_problem(exc)}") from None
    except RecursionError:  # the YAML composer recurses once per nesting level
        raise UserError(f"world spec {path} is not a spec: its YAML nests too deeply") from None
    if not isinstance(data, dict):
        raise UserError(f"world spec {path} must hold a mapping")
    try:
        spec = WorldSpec.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"]) or "spec"
        msg = str(err["msg"]).removeprefix("Value error, ").splitlines()[0]
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        raise UserError(f"world spec {path}: {loc}: {msg}") from None
    if spec.name != path.stem:
        raise UserError(f"world spec {path}: name '{spec.name}' must match the file name")
    if problem := spec.outside_footprint():  # the truth raster would not hold it
        raise UserError(f"world spec {path}: {problem}")
    spec._source_path = path.resolve()
    return spec


def rasterize_solids(
    spec: WorldSpec, z_m: float, resolution_m: float = 0.05, margin_m: float = 1.0
) -> tuple[np.ndarray, tuple[float, float]]:
    """Cells (``[row=y, col=x]``, ``resolution_m`` m) whose centre lies inside a solid that
    spans height ``z_m``, and the world xy (m) of cell (0, 0)'s lower-left corner.

    The raster covers the solids' footprint plus ``margin_m`` on every side; its origin is
    snapped to a multiple of the resolution, so the result does not depend on float noise.
    """
    return rasterize_solid_list(spec.solids(), z_m, resolution_m, margin_m)


def solids_bounds_xy(solids: list[Solid]) -> tuple[float, float, float, float]:
    """Footprint bounds ``(x_min, y_min, x_max, y_max)`` (m) of ``solids`` (non-empty)."""
    boxes = np.array([s.aabb_xy() for s in solids])
    lo, hi = boxes[:, :2].min(axis=0), boxes[:, 2:].max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def rasterize_solid_list(
    solids: list[Solid], z_m: float, resolution_m: float = 0.05, margin_m: float = 1.0
) -> tuple[np.ndarray, tuple[float, float]]:
    """:func:`rasterize_solids` of a bare list of solids (no spec needed: importers and the
    floor-plan generator use it before the spec, which needs its start poses, exists)."""
    res = float(resolution_m)
    x0, y0, x1, y1 = solids_bounds_xy(solids)
    check_extent((x0, y0, x1, y1), "the world")  # slam_uav/limits.py: before the allocation
    ox = math.floor(round((x0 - margin_m) / res, 6)) * res
    oy = math.floor(round((y0 - margin_m) / res, 6)) * res
    cols = math.ceil(round((x1 + margin_m - ox) / res, 6))
    rows = math.ceil(round((y1 + margin_m - oy) / res, 6))
    occupied = np.zeros((rows, cols), dtype=bool)
    for solid in solids:
        if not solid.spans_z(z_m):
            continue
        sx0, sy0, sx1, sy1 = solid.aabb_xy()
        c0, c1 = max(0, int((sx0 - ox) / res) - 1), min(cols, int((sx1 - ox) / res) + 2)
        r0, r1 = max(0, int((sy0 - oy) / res) - 1), min(rows, int((sy1 - oy) / res) + 2)
        xs = ox + (np.arange(c0, c1) + 0.5) * res
        ys = oy + (np.arange(r0, r1) + 0.5) * res
        occupied[r0:r1, c0:c1] |= solid.contains_xy(xs[None, :], ys[:, None])
    return occupied, (ox, oy)
