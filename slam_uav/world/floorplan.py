"""Procedural multi-room floor plans, valid by construction, deterministic per seed.

A rectangular building of the requested footprint (outer wall centre lines, m²) is cut into
rooms by binary space partitioning: every cut is a wall across its region with one door, so
the rooms of each region stay connected and the whole plan forms one connected tree of rooms
(extra doors only add loops). A building at least :data:`CORRIDOR_MIN_SHORT_SIDE_M` across
usually gets a corridor along its long axis first; every room touching it may open onto it.
Cuts keep clear of the doors already in the walls they meet, so no wall ends in a doorway.
Large rooms may get an *island* (a short free-standing wall), and ``obstacles`` free-standing
obstacles (person, cube, barrier) go into the rooms with room all around them and away from
the doors.

Every plan is then checked on the raster of :mod:`slam_uav.world.world_completion` at the LIDAR
plane: the enclosed free space is one piece, the free space with the vehicle's clearance
(:data:`~slam_uav.world.world_completion.PASSAGE_CLEARANCE_M`) is one piece and reaches every
room, and the 10 start poses lie in it. A plan that fails is redrawn (another attempt of the
same seed); after :data:`MAX_ATTEMPTS` the generator raises :class:`UserError`.

Frame: world (REP-103), metres, the building's lower-left outer wall centre line corner at the
origin. Pure geometry: no pybullet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from slam_uav.errors import UserError
from slam_uav.world.world_completion import Navigable, complete_world
from slam_uav.world.world_spec import Box, Door, Obstacle, Solid, Wall, WorldSpec

WALL_THICKNESS_M = 0.15
DOOR_WIDTH_M = (1.2, 1.6)
"""Door widths are drawn uniformly from this range, m (>= 1.2: the planners inflate 0.4 m)."""
DOOR_END_MARGIN_M = 0.25
"""Clear wall kept between a door and the wall it meets at either end, m (beyond t/2)."""
CORRIDOR_WIDTH_M = (1.8, 2.4)
CORRIDOR_MIN_SHORT_SIDE_M = 9.0
MIN_ROOM_M = 3.0
"""No room is narrower than this (centre line to centre line), m."""
ROOM_AREA_M2 = (14.0, 32.0)
"""A region smaller than a target drawn from this range is not cut further, m²."""
ISLAND_ROOM_M = 4.8
"""Rooms at least this wide both ways may get an island wall, m."""
ISLAND_LENGTH_M = (1.5, 2.5)
OBSTACLE_CLEARANCE_M = 1.1
"""Obstacle and island footprints keep this far from walls and from each other, m."""
DOOR_KEEP_OUT_M = 1.4
"""Obstacles keep this far from every door's centre, m."""
AREA_RANGE_M2 = (20.0, 10000.0)
MAX_ATTEMPTS = 25


@dataclass
class _Plan:
    """Walls under construction: segments (start, end) with door centres/widths (absolute)."""

    walls: list[tuple[tuple[float, float], tuple[float, float], list[tuple[float, float]]]] = field(
        default_factory=list
    )
    rooms: list[tuple[float, float, float, float]] = field(default_factory=list)
    corridor: tuple[float, float, float, float] | None = None

    def add_wall(self, a: tuple[float, float], b: tuple[float, float]) -> int:
        self.walls.append((a, b, []))
        return len(self.walls) - 1

    def doors_on_line(self, vertical: bool, coord: float, lo: float, hi: float) -> list:
        """Door intervals (along the line) on walls lying on the line ``x = coord`` (vertical)
        or ``y = coord``, overlapping ``[lo, hi]``."""
        out = []
        for a, b, doors in self.walls:
            axis = 0 if vertical else 1
            if not (abs(a[axis] - coord) < 1e-9 and abs(b[axis] - coord) < 1e-9):
                continue
            for c, w in doors:
                if c + 0.5 * w > lo and c - 0.5 * w < hi:
                    out.append((c - 0.5 * w, c + 0.5 * w))
        return out

    def door_centres(self) -> np.ndarray:
        pts = []
        for a, b, doors in self.walls:
            vertical = abs(a[0] - b[0]) < 1e-9
            for c, _ in doors:
                pts.append((a[0], c) if vertical else (c, a[1]))
        return np.array(pts, dtype=float).reshape(-1, 2)


def _round(v: float) -> float:
    return round(float(v), 3)


def _add_door(plan: _Plan, idx: int, lo: float, hi: float, rng: np.random.Generator) -> bool:
    """A door in wall ``idx`` with its gap inside ``[lo, hi]`` (absolute coordinate along
    the wall), kept clear of the walls meeting it there. False when it does not fit."""
    width = _round(rng.uniform(*DOOR_WIDTH_M))
    margin = 0.5 * WALL_THICKNESS_M + DOOR_END_MARGIN_M + 0.5 * width
    if hi - lo < 2 * margin:
        return False
    centre = _round(rng.uniform(lo + margin, hi - margin))
    plan.walls[idx][2].append((centre, width))
    return True


def _cut_ok(plan: _Plan, vertical: bool, s: float, rect) -> bool:
    """A cut at ``s`` (x for a vertical cut) across ``rect`` meets no door of the walls it
    ends on."""
    x0, y0, x1, y1 = rect
    keep = 0.5 * WALL_THICKNESS_M + DOOR_END_MARGIN_M
    ends = (y0, y1) if vertical else (x0, x1)
    span = (x0, x1) if vertical else (y0, y1)
    for e in ends:
        for lo, hi in plan.doors_on_line(not vertical, e, *span):
            if lo - keep < s < hi + keep:
                return False
    return True


def _split(plan: _Plan, rect, rng: np.random.Generator) -> None:
    """Cut ``rect`` recursively into rooms (see the module docstring)."""
    x0, y0, x1, y1 = rect
    w, h = x1 - x0, y1 - y0
    target = rng.uniform(*ROOM_AREA_M2)
    vertical = w >= h
    long_side = w if vertical else h
    if w * h <= target or long_side < 2 * MIN_ROOM_M:
        plan.rooms.append(rect)
        return
    lo, hi = (x0, x1) if vertical else (y0, y1)
    for _ in range(20):
        s = _round(rng.uniform(lo + MIN_ROOM_M, hi - MIN_ROOM_M))
        if _cut_ok(plan, vertical, s, rect):
            break
    else:
        plan.rooms.append(rect)
        return
    if vertical:
        idx = plan.add_wall((s, y0), (s, y1))
        fits = _add_door(plan, idx, y0, y1, rng)
        halves = ((x0, y0, s, y1), (s, y0, x1, y1))
    else:
        idx = plan.add_wall((x0, s), (x1, s))
        fits = _add_door(plan, idx, x0, x1, rng)
        halves = ((x0, y0, x1, s), (x0, s, x1, y1))
    if not fits:  # cannot happen for MIN_ROOM_M >= door + margins; keep the region whole
        plan.walls.pop()
        plan.rooms.append(rect)
        return
    for half in halves:
        _split(plan, half, rng)


def _corridor(plan: _Plan, width: float, height: float, rng: np.random.Generator) -> None:
    """A corridor along the long axis, rooms cut on both sides, doors onto the corridor."""
    along_x = width >= height
    short = height if along_x else width
    cw = _round(rng.uniform(*CORRIDOR_WIDTH_M))
    c = _round(rng.uniform(MIN_ROOM_M + 0.5 * cw, short - MIN_ROOM_M - 0.5 * cw))
    a, b = _round(c - 0.5 * cw), _round(c + 0.5 * cw)
    length = width if along_x else height
    if along_x:
        lines = [plan.add_wall((0.0, a), (length, a)), plan.add_wall((0.0, b), (length, b))]
        sides = [(0.0, 0.0, length, a), (0.0, b, length, height)]
        plan.corridor = (0.0, a, length, b)
    else:
        lines = [plan.add_wall((a, 0.0), (a, length)), plan.add_wall((b, 0.0), (b, length))]
        sides = [(0.0, 0.0, a, length), (b, 0.0, width, length)]
        plan.corridor = (a, 0.0, b, length)
    for k, (line, side) in enumerate(zip(lines, sides, strict=True)):
        first = len(plan.rooms)
        _split(plan, side, rng)
        coord = (a, b)[k]
        # the side of a room lying on this corridor wall: its top/bottom (or right/left) edge
        edge = (3, 1)[k] if along_x else (2, 0)[k]
        touching = [r for r in plan.rooms[first:] if abs(r[edge] - coord) < 1e-9]
        # one door onto the corridor connects the side; more make loops
        opened = False
        for j, r in enumerate(touching):
            if opened and j != len(touching) - 1 and rng.uniform() > 0.7:
                continue
            lo, hi = (r[0], r[2]) if along_x else (r[1], r[3])
            opened |= _add_door(plan, line, lo, hi, rng)
        if not opened:
            raise _Retry("no door onto the corridor fits")


class _Retry(Exception):
    """This attempt's plan is not valid; draw another."""


def _place_free_standing(
    plan: _Plan, walls: list[Wall], n_obstacles: int, rng: np.random.Generator
) -> tuple[list[Wall], list[Obstacle]]:
    """Island walls in large rooms and ``n_obstacles`` obstacles with clearance all round."""
    placed_solids = [b for i, w in enumerate(walls) for b in w.pieces(i, 2.5)]
    doors = plan.door_centres()
    islands: list[Wall] = []
    for x0, y0, x1, y1 in plan.rooms:
        if min(x1 - x0, y1 - y0) < ISLAND_ROOM_M or rng.uniform() < 0.5:
            continue
        length = _round(rng.uniform(*ISLAND_LENGTH_M))
        cx = _round(0.5 * (x0 + x1) + rng.uniform(-0.5, 0.5))
        cy = _round(0.5 * (y0 + y1) + rng.uniform(-0.5, 0.5))
        if rng.uniform() < 0.5:
            wall = Wall(start=(cx - 0.5 * length, cy), end=(cx + 0.5 * length, cy))
        else:
            wall = Wall(start=(cx, cy - 0.5 * length), end=(cx, cy + 0.5 * length))
        box = wall.pieces(len(walls) + len(islands), 2.5)[0]
        probe = _probe_points(box)
        if _clear_of(probe, placed_solids):
            islands.append(wall)
            placed_solids.append(box)
    obstacles: list[Obstacle] = []
    rooms = np.array(plan.rooms)
    areas = (rooms[:, 2] - rooms[:, 0]) * (rooms[:, 3] - rooms[:, 1])
    kinds = ("person", "cube", "barrier")
    for i in range(n_obstacles):
        kind = kinds[int(rng.integers(len(kinds)))]
        for _ in range(300):
            x0, y0, x1, y1 = rooms[int(rng.choice(len(rooms), p=areas / areas.sum()))]
            x = _round(rng.uniform(x0, x1))
            y = _round(rng.uniform(y0, y1))
            yaw = float(rng.choice([0.0, 90.0, float(round(rng.uniform(0, 180)))]))
            ob = Obstacle(name=f"{kind}_{i}", kind=kind, position=(x, y), yaw_deg=yaw)
            solid = ob.solid()
            probe = _probe_points(solid)
            if not _clear_of(probe, placed_solids):
                continue
            if len(doors) and _min_gap(doors, probe) < DOOR_KEEP_OUT_M:
                continue
            obstacles.append(ob)
            placed_solids.append(solid)
            break
        else:
            raise _Retry(f"no room left for obstacle {i}")
    return islands, obstacles


def _clear_of(probe: np.ndarray, solids: list) -> bool:
    """True when every solid is at least :data:`OBSTACLE_CLEARANCE_M` from the outline
    ``probe`` ((N, 2) world xy, m)."""
    return all(float(s.distance_xy(*probe.T).min()) >= OBSTACLE_CLEARANCE_M for s in solids)


def _min_gap(points: np.ndarray, probe: np.ndarray) -> float:
    """Smallest distance (m) between two point sets ((N, 2), (M, 2), world xy)."""
    return float(np.hypot(*(points[:, None, :] - probe[None, :, :]).transpose(2, 0, 1)).min())


def _probe_points(solid: Solid) -> np.ndarray:
    """Points on the solid's footprint outline, every 0.1 m or closer (world xy, m); the
    distance to a convex outline is the distance to the nearest of them within 5 cm."""
    if isinstance(solid, Box):
        c = solid.footprint_xy()
        n = max(2, math.ceil(2.0 * max(solid.half_extents[:2]) / 0.1) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        return np.vstack([c[k] + t * (c[(k + 1) % 4] - c[k]) for k in range(4)])
    ang = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
    x, y = solid.center[0], solid.center[1]
    return np.column_stack((x + solid.radius * np.cos(ang), y + solid.radius * np.sin(ang)))


def _check(nav: Navigable, plan: _Plan) -> None:
    """Raise :class:`_Retry` unless the plan is one connected, fully reachable free space."""
    _, pieces = ndimage.label(nav.interior)
    if pieces != 1:
        raise _Retry(f"the enclosed free space is in {pieces} pieces")
    if nav.components != 1:
        raise _Retry(f"the free space with clearance is in {nav.components} pieces")
    ox, oy = nav.origin_xy_m
    res = nav.resolution_m
    for x0, y0, x1, y1 in [*plan.rooms, *([plan.corridor] if plan.corridor else [])]:
        c0, c1 = int((x0 - ox) / res), int((x1 - ox) / res)
        r0, r1 = int((y0 - oy) / res), int((y1 - oy) / res)
        if not nav.region[r0:r1, c0:c1].any():
            raise _Retry(f"room ({x0:g}, {y0:g})-({x1:g}, {y1:g}) is out of reach")


def generate_floor_plan(
    seed: int,
    area_m2: float,
    obstacles: int,
    name: str | None = None,
    aspect: float | None = None,
) -> WorldSpec:
    """A procedural world of about ``area_m2`` m² (outer wall centre lines) with
    ``obstacles`` free-standing obstacles; the same arguments give the same world.
    ``aspect`` (long side / short side, >= 1) is drawn from [1, 1.8] when None."""
    if aspect is not None and not 1.0 <= aspect <= 10.0:
        raise UserError(f"aspect must be 1..10, got {aspect:g}")
    if not AREA_RANGE_M2[0] <= area_m2 <= AREA_RANGE_M2[1]:
        raise UserError(
            f"--area must be {AREA_RANGE_M2[0]:g}..{AREA_RANGE_M2[1]:g} m², got {area_m2:g}"
        )
    if not 0 <= obstacles <= int(area_m2 / 10):
        raise UserError(f"--obstacles must be 0..{int(area_m2 / 10)} for {area_m2:g} m²")
    name = name or f"gen_s{seed}"
    problem = ""
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng([int(seed), attempt])
        try:
            return _attempt(rng, area_m2, obstacles, name, seed, aspect)
        except _Retry as exc:
            problem = str(exc)
    raise UserError(
        f"no valid floor plan for seed {seed}, {area_m2:g} m², {obstacles} obstacles after "
        f"{MAX_ATTEMPTS} attempts (last: {problem}); try fewer obstacles or a larger area"
    )


def _attempt(
    rng: np.random.Generator,
    area_m2: float,
    n_obstacles: int,
    name: str,
    seed: int,
    aspect: float | None,
) -> WorldSpec:
    drawn = rng.uniform(1.0, 1.8)  # drawn always: the same stream with or without aspect
    aspect = drawn if aspect is None else aspect
    width = _round(math.sqrt(area_m2 * aspect))
    height = _round(area_m2 / width)
    if min(width, height) < MIN_ROOM_M:
        raise UserError(f"--area {area_m2:g} m² is too small for a room")
    plan = _Plan()
    for a, b in (((0, 0), (width, 0)), ((width, 0), (width, height)),
                 ((width, height), (0, height)), ((0, height), (0, 0))):  # fmt: skip
        plan.add_wall((float(a[0]), float(a[1])), (float(b[0]), float(b[1])))
    if min(width, height) >= CORRIDOR_MIN_SHORT_SIDE_M and rng.uniform() < 0.8:
        _corridor(plan, width, height, rng)
    else:
        _split(plan, (0.0, 0.0, width, height), rng)
    walls = []
    for (sx, sy), (ex, ey), doors in plan.walls:
        along = (ey - sy) if abs(ex - sx) < 1e-9 else (ex - sx)
        origin = sy if abs(ex - sx) < 1e-9 else sx
        sign = 1.0 if along > 0 else -1.0
        walls.append(
            Wall(
                start=(sx, sy),
                end=(ex, ey),
                thickness_m=WALL_THICKNESS_M,
                doors=[
                    Door(center_m=_round(sign * (c - origin)), width_m=w) for c, w in sorted(doors)
                ],
            )
        )
    islands, obstacles = _place_free_standing(plan, walls, n_obstacles, rng)
    desc = (
        f"generated floor plan: seed {seed}, {width:g} m x {height:g} m, {len(plan.rooms)} rooms"
        + (", a corridor" if plan.corridor else "")
        + f", {len(islands)} islands, {len(obstacles)} obstacles"
    )
    spec, nav = complete_world(name, [*walls, *islands], obstacles, description=desc)
    _check(nav, plan)
    return spec
