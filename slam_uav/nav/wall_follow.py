"""Wall following (the paper's Algorithm 1): keep a wall on one side at a set distance.

Algorithm 1 loops "if no wall is sensed ahead: adjust the turning velocity, the forward
velocity and the altitude; else turn 90 degrees". Our reading, for the default
``side = "right"`` (the wall on the vehicle's right, the right-hand rule):

* The side wall is the LIDAR returns at bearings 45-135 degrees to that side within
  ``lost_distance_m``; a line fitted through them (principal axis) gives the wall's angle to
  the heading and the vehicle's perpendicular distance to it.
* **Follow**: the yaw rate turns the heading parallel to the wall and steers the distance
  toward ``wall_distance_m`` (``angle_gain``, ``distance_gain``); the forward speed slows as
  the wall ahead comes near; the altitude is held. A small sideways speed
  (``lateral_gain``) also corrects the distance: a quadrotor can strafe, a ground robot
  cannot (set it to 0 for the pure algorithm).
* **Wall ahead** (returns in the vehicle's swept width nearer than ``front_distance_m``):
  stop and turn 90 degrees away from the wall side (Algorithm 1's "turn 90 degrees right" is
  written for a robot keeping the wall on its left; the right-hand version turns left).
* **Wall lost** (nothing on the side at the perpendicular bearing, e.g. a door or the
  wall's end): fly on ``corner_advance_m``, turn 90 degrees toward the wall side and fly
  forward until a side wall appears again: the vehicle goes round outer corners.
* **Door** (the wall is lost but the scan shows its continuation beyond a 0.9-2.5 m gap): a
  90-degree turn round the near jamb at ``wall_distance_m`` would meet the far jamb, so the
  vehicle flies through the gap's middle instead and then turns toward the wall side, which
  is where the rule's wrap round the wall's end leads.
* **Seek** (at the start): fly straight ahead until a wall is ahead, then turn as above.

* **Stuck** (the safety layer holds the vehicle: it moved less than ``STALL_MOVE_M`` in
  ``STALL_WINDOW_S`` while not turning, e.g. against an obstacle outside the swept width or
  a doorway too tight to pass): treated as a wall ahead, the vehicle turns away from the wall
  side.

Every 90-degree turn is a stop (the paper counts wall following's stops at corners). The
algorithm keeps no map; it ends itself (``done``, reason ``"circuit_closed"``) when it comes
back within ``circuit_return_m`` of where it first took up a wall, after at least
``circuit_min_path_m`` of path: from there it would only repeat itself.

* **Island** (our extension; ``island_escapes = 0`` gives the pure rule): the heading turned
  over a closed circuit tells what was circled. Keeping the wall on the right, the inside of
  a room or building is gone round counter-clockwise (+360 degrees), a free-standing
  obstacle (a person, a cube, a wall piece) clockwise (-360 degrees), because the obstacle is
  inside the loop. The rule circles an island forever (the paper: it fails with "multiple
  continuous walls"; in map2 it took up a cube or a standing person from 6 of 10 starts), so
  after an island circuit the follower turns 90 degrees away from it and seeks a new wall
  (at most ``island_escapes`` times); a circuit round the inside of the building (+360
  degrees) ends the run as before.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import WallConfig
from slam_uav.nav.base import (
    NavInput,
    NavVisuals,
    ScanView,
    heading_command,
    transform_xy,
    wrap_angle,
)
from slam_uav.types import VelocityCommand

DOOR_MIN_M, DOOR_MAX_M = 0.9, 2.5
"""Widths (m) of a gap in the side wall treated as a door to go through."""
DOOR_LINE_TOL_M = 0.3
DOOR_APPROACH_M = 0.7
DOOR_EXIT_M = 0.8
DOOR_SPEED_MPS = 0.3
SWEPT_HALF_WIDTH_M = 0.45
"""Half-width of the corridor ahead checked for a wall: the airframe (0.32 m) and a margin."""
TURN_DONE_RAD = math.radians(4.0)
ADVANCE_SPEED_MPS = 0.25
"""Speed past a wall's end: slow, so that the vehicle stops about where the turn should be
(from 0.4 m/s it overshot a 1.2 m door's centre by 0.25 m and met the far jamb)."""
STALL_WINDOW_S = 15.0
STALL_MOVE_M = 0.3
"""Moving less than this in STALL_WINDOW_S (not turning) counts as stuck."""
LOST_CONE_RAD = math.radians(12.0)
"""The side wall counts as lost when no return lies within this of the perpendicular."""


def side_wall(scan: ScanView, side: float, max_range_m: float) -> tuple[float, float] | None:
    """``(angle_rad, distance_m)`` of the wall on ``side`` (+1 left, -1 right), body frame.

    Angle of the wall's direction to the heading (0 = parallel), distance from the body centre
    to the fitted line; None when fewer than 5 returns lie there.
    """
    b = scan.bearings_rad
    r = scan.ranges_m
    sel = (
        np.isfinite(r)
        & (r < max_range_m)
        & (side * b >= math.radians(45))
        & (side * b <= math.radians(135))
    )
    if np.count_nonzero(sel) < 5:
        return None
    pts = np.column_stack((r[sel] * np.cos(b[sel]), r[sel] * np.sin(b[sel])))
    centre = pts.mean(axis=0)
    cov = np.cov((pts - centre).T)
    w, v = np.linalg.eigh(cov)
    direction = v[:, 1]
    if direction[0] < 0:
        direction = -direction
    angle = math.atan2(direction[1], direction[0])
    normal = np.array([-direction[1], direction[0]])
    distance = abs(float(normal @ centre))
    return angle, distance


def find_door(
    scan: ScanView, side: float, max_range_m: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """A doorway on ``side`` (+1 left, -1 right) next to the vehicle, body frame: its middle
    (m) and the unit normal pointing through it, or None.

    The wall's returns within ``max_range_m`` at bearings 30-150 degrees to that side split at
    the perpendicular into the wall behind (its last point: the near jamb) and the wall ahead
    (its first point: the far jamb); a gap of ``DOOR_MIN_M``-``DOOR_MAX_M`` between them, on the
    same line within ``DOOR_LINE_TOL_M``, is a door.
    """
    p = scan.points_xy
    if len(p) == 0:
        return None
    lateral = side * p[:, 1]
    near = (np.hypot(p[:, 0], p[:, 1]) < max_range_m) & (lateral > 0.2)
    behind = near & (p[:, 0] <= 0.0)
    ahead = near & (p[:, 0] > 0.0)
    if not behind.any() or not ahead.any():
        return None
    a = p[behind][np.argmax(p[behind, 0])]  # near jamb: the wall behind's last point
    b = p[ahead][np.argmin(p[ahead, 0])]  # far jamb: the wall ahead's first point
    width = float(np.hypot(*(b - a)))
    if not DOOR_MIN_M <= width <= DOOR_MAX_M or abs(side * (a[1] - b[1])) > DOOR_LINE_TOL_M:
        return None
    centre = 0.5 * (a + b)
    direction = (b - a) / width
    normal = np.array([-direction[1], direction[0]])
    if normal @ centre < 0:
        normal = -normal
    return centre, normal


def front_distance(scan: ScanView, half_width_m: float = SWEPT_HALF_WIDTH_M) -> float:
    """Nearest return ahead within the vehicle's swept width, along the heading, m."""
    p = scan.points_xy
    if len(p) == 0:
        return math.inf
    sel = (p[:, 0] > 0.0) & (np.abs(p[:, 1]) < half_width_m)
    return float(p[sel, 0].min()) if sel.any() else math.inf


class WallFollower:
    """Wall following (the paper's Algorithm 1), right-hand by default."""

    name = "wall"
    config_type = WallConfig

    def __init__(self, cfg: WallConfig, altitude_m: float) -> None:
        self.cfg = cfg
        self.altitude_m = altitude_m
        self.side = -1.0 if cfg.side == "right" else 1.0
        self.stops = 0
        self.done = False
        self.done_reason: str | None = None
        self.mode = "seek"
        self._yaw_goal = 0.0
        self._after_turn = "follow"
        self._advance_from: np.ndarray | None = None
        self._door: tuple[np.ndarray, np.ndarray] | None = None
        self._door_stage = 0
        self._first_contact: np.ndarray | None = None
        self._path_m = 0.0
        self._last_xy: np.ndarray | None = None
        self._left_start = False
        self._stall_ref: tuple[float, np.ndarray] | None = None
        self.unstuck = 0
        self._winding = 0.0  # heading turned since the first wall contact, rad (CCW > 0)
        self._last_yaw: float | None = None
        self.escapes = 0  # island circuits turned away from

    def step(self, inp: NavInput) -> VelocityCommand:
        cfg = self.cfg
        here = np.array([inp.pose.x, inp.pose.y])
        self._track_motion(inp, here)
        if self.done or inp.scan is None:
            return self._command(0.0, 0.0, 0.0, inp)
        if self._check_circuit(here):  # round an island: leave it
            return self._start_turn(inp, -self.side, "seek")
        scan = inp.scan
        ahead = front_distance(scan)
        if self.mode == "turn":
            return self._turning(inp)
        if self._stuck(inp.t, here):
            self._door = None
            self.unstuck += 1
            return self._start_turn(inp, -self.side, "follow")
        if self.mode == "door":  # the jambs are "ahead" in a doorway: the door plan rules
            return self._through_door(inp, here)
        if ahead < cfg.front_distance_m:  # a wall ahead: turn away from the wall side
            return self._start_turn(inp, -self.side, "follow")
        wall = side_wall(scan, self.side, cfg.lost_distance_m)
        perpendicular = scan.min_range_in(
            *sorted(
                (
                    self.side * (math.pi / 2 - LOST_CONE_RAD),
                    self.side * (math.pi / 2 + LOST_CONE_RAD),
                )
            )
        )
        forward = cfg.speed_mps * float(np.clip((ahead - cfg.front_distance_m) / 1.0, 0.25, 1.0))
        if self.mode == "seek":
            return self._command(forward, 0.0, 0.0, inp)
        if self.mode == "advance":  # past a wall's end: fly on, then turn round it
            assert self._advance_from is not None
            if float(np.hypot(*(here - self._advance_from))) >= cfg.corner_advance_m:
                return self._start_turn(inp, self.side, "reacquire")
            return self._command(min(forward, ADVANCE_SPEED_MPS), 0.0, 0.0, inp)
        if self.mode == "reacquire":  # round the corner: straight on until a side wall
            if wall is not None and perpendicular < cfg.lost_distance_m:
                self.mode = "follow"
            return self._command(forward, 0.0, 0.0, inp)
        return self._follow(inp, here, wall, perpendicular, forward)

    def _track_motion(self, inp: NavInput, here: np.ndarray) -> None:
        """Path flown and heading turned (for the circuit test), from the pose estimates."""
        if self._last_xy is not None:
            self._path_m += float(np.hypot(*(here - self._last_xy)))
        self._last_xy = here
        if self._last_yaw is not None:
            self._winding += wrap_angle(inp.pose.yaw - self._last_yaw)
        self._last_yaw = inp.pose.yaw

    def _turning(self, inp: NavInput) -> VelocityCommand:
        """Turn in place toward the goal heading; then the mode that follows the turn."""
        cfg = self.cfg
        err = wrap_angle(self._yaw_goal - inp.pose.yaw)
        if abs(err) < TURN_DONE_RAD:
            self.mode = self._after_turn
        rate = heading_command(inp.pose, self._yaw_goal, cfg.yaw_gain, cfg.max_yaw_rate_rps)
        return self._command(0.0, 0.0, rate, inp)

    def _follow(
        self,
        inp: NavInput,
        here: np.ndarray,
        wall: tuple[float, float] | None,
        perpendicular: float,
        forward: float,
    ) -> VelocityCommand:
        """Hold ``wall_distance_m`` from the side wall; where it ends, a door or a corner."""
        cfg = self.cfg
        if self._first_contact is None:
            self._first_contact = here.copy()
            self._path_m = 0.0
            self._winding = 0.0
        if wall is None or perpendicular > cfg.lost_distance_m:
            door = find_door(inp.scan, self.side, cfg.lost_distance_m)
            if door is not None:  # an opening with a far side: go through its middle
                return self._enter_door(inp, here, door)
            self.mode, self._advance_from = "advance", here.copy()
            return self._command(min(forward, ADVANCE_SPEED_MPS), 0.0, 0.0, inp)
        angle, distance = wall
        err = distance - cfg.wall_distance_m  # > 0: too far from the wall
        rate = cfg.angle_gain * angle + self.side * cfg.distance_gain * err
        rate = max(-cfg.max_yaw_rate_rps, min(cfg.max_yaw_rate_rps, rate))
        lateral = float(np.clip(self.side * cfg.lateral_gain * err, -0.3, 0.3))
        return self._command(forward, lateral, rate, inp)

    def _enter_door(
        self, inp: NavInput, here: np.ndarray, door: tuple[np.ndarray, np.ndarray]
    ) -> VelocityCommand:
        """Plan the way through a door (``door``: its centre and normal, body frame)."""
        c, s_ = math.cos(inp.pose.yaw), math.sin(inp.pose.yaw)
        rot = np.array([[c, -s_], [s_, c]])
        centre, normal = door
        self._door = (here + rot @ centre, rot @ normal)
        self._door_stage = 0
        self.stops += 1
        self.mode = "door"
        return self._command(0.0, 0.0, 0.0, inp)

    def _through_door(self, inp: NavInput, here: np.ndarray) -> VelocityCommand:
        """Door plan: to a point ``DOOR_APPROACH_M`` before the door's middle, face through
        it, then to ``DOOR_EXIT_M`` beyond it, and turn 90 degrees toward the wall side: the
        right-hand rule wraps round the wall's end, so the wall just passed through is
        followed on its far face (leaving a room, that is the corridor wall beside its door,
        not the wall across the corridor)."""
        assert self._door is not None
        centre, normal = self._door
        goals = (centre - DOOR_APPROACH_M * normal, centre + DOOR_EXIT_M * normal)
        goal = goals[min(self._door_stage, 1)]
        face = math.atan2(normal[1], normal[0])
        d = goal - here
        dist = float(np.hypot(*d))
        aligned = abs(wrap_angle(face - inp.pose.yaw)) < math.radians(8.0)
        if dist < 0.1 and (self._door_stage == 1 or aligned):
            self._door_stage += 1
            if self._door_stage >= 2:  # through: wrap round the jamb onto the wall's far face
                self._door = None
                return self._start_turn(inp, self.side, "reacquire")
            return VelocityCommand(0.0, 0.0, self.altitude_m, 0.0, "world")
        rate = heading_command(inp.pose, face, self.cfg.yaw_gain, self.cfg.max_yaw_rate_rps)
        speed = min(DOOR_SPEED_MPS, 1.0 * dist)
        if self._door_stage == 1 and not aligned:
            speed = 0.0
        v = d / max(dist, 1e-6) * speed
        return VelocityCommand(float(v[0]), float(v[1]), self.altitude_m, rate, "world")

    def _stuck(self, t: float, here: np.ndarray) -> bool:
        """True once the vehicle has moved less than ``STALL_MOVE_M`` in ``STALL_WINDOW_S``
        outside turns (the window restarts after every turn and every real move)."""
        ref = self._stall_ref
        if ref is None or float(np.hypot(*(here - ref[1]))) > STALL_MOVE_M:
            self._stall_ref = (t, here.copy())
            return False
        if t - ref[0] < STALL_WINDOW_S:
            return False
        self._stall_ref = None
        return True

    def _start_turn(self, inp: NavInput, direction: float, then: str) -> VelocityCommand:
        self._stall_ref = None
        self.stops += 1
        self.mode = "turn"
        self._after_turn = then
        self._yaw_goal = wrap_angle(inp.pose.yaw + direction * math.pi / 2)
        return self._command(0.0, 0.0, 0.0, inp)

    def _check_circuit(self, here: np.ndarray) -> bool:
        """End the run on a closed circuit; True when the circuit went round an island and
        the follower should leave it instead (see the module docstring)."""
        if self._first_contact is None:
            return False
        d = float(np.hypot(*(here - self._first_contact)))
        if d > 2.0 * self.cfg.circuit_return_m:
            self._left_start = True
        if not (
            self._left_start
            and self._path_m >= self.cfg.circuit_min_path_m
            and d < self.cfg.circuit_return_m
        ):
            return False
        # the wall side inside the loop: turned -360 deg keeping it on the right (side -1)
        island = self.side * self._winding > math.pi
        if island and self.escapes < self.cfg.island_escapes:
            self.escapes += 1
            self._first_contact, self._left_start, self._door = None, False, None
            return True
        self.done, self.done_reason = True, "circuit_closed"
        return False

    def _command(
        self, forward: float, lateral: float, rate: float, inp: NavInput
    ) -> VelocityCommand:
        c, s = math.cos(inp.pose.yaw), math.sin(inp.pose.yaw)
        vx, vy = c * forward - s * lateral, s * forward + c * lateral
        return VelocityCommand(vx, vy, self.altitude_m, rate, "world")

    def reframe(self, old_in_new: np.ndarray) -> None:
        t = np.asarray(old_in_new, dtype=float)
        if self._door is not None:
            c, s = math.cos(t[2]), math.sin(t[2])
            self._door = (
                transform_xy(t, self._door[0])[0],
                np.array([[c, -s], [s, c]]) @ self._door[1],
            )
        self._yaw_goal = wrap_angle(self._yaw_goal + float(t[2]))
        if self._last_yaw is not None:  # the frame's turn is not the vehicle's
            self._last_yaw = wrap_angle(self._last_yaw + float(t[2]))
        self._stall_ref = None
        for name in ("_advance_from", "_first_contact", "_last_xy"):
            p = getattr(self, name)
            if p is not None:
                setattr(self, name, transform_xy(t, p)[0])

    def visuals(self) -> NavVisuals:
        goal = None if self._first_contact is None else self._first_contact
        return NavVisuals(goal_xy=goal)

    def stats(self) -> dict[str, int]:
        return {"escapes": self.escapes, "unstuck": self.unstuck}
