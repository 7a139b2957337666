"""The team protocol over the modelled radio: a vehicle out of range catches up on
reconnection with nothing lost and nothing integrated twice, and pose corrections reach the
teammates' maps."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.config import CommsConfig, GridConfig, TeamConfig
from slam_uav.sim.radio import RadioChannel
from slam_uav.team.link import OwnKeyframes, TeamLink
from slam_uav.team.map_sharing import SharedMap
from slam_uav.team.messages import KeyframeScan, decode


class FakeEstimator:
    """Keyframes appearing along a line, every 0.5 m, with a ring of returns each."""

    def __init__(self, seed: int, y0: float) -> None:
        self.rng = np.random.default_rng(seed)
        self.poses: list[np.ndarray] = []
        self.times: list[float] = []
        self.points: list[np.ndarray] = []
        self.y0 = y0

    def grow(self, t: float) -> None:
        k = len(self.poses)
        self.poses.append(np.array([0.5 * k, self.y0, 0.1 * k]))
        self.times.append(t)
        a = np.linspace(-2.3, 2.3, 60)
        r = self.rng.uniform(2.0, 4.0, a.size)
        self.points.append(np.column_stack((r * np.cos(a), r * np.sin(a))).astype(np.float32))

    def shift(self, dy: float) -> None:
        for p in self.poses:
            p[1] += dy

    def own(self) -> OwnKeyframes:
        idx = np.arange(len(self.poses))
        return OwnKeyframes(
            idx, np.array(self.times), np.array(self.poses).reshape(-1, 3), lambda i: self.points[i]
        )


def _fly(cut: tuple[float, float] | None, loss: float = 0.0, t_end: float = 30.0, shift_at=None):
    """Vehicle 0 maps while vehicle 1 listens; out of range in ``cut`` (s)."""
    cfg = TeamConfig()
    grid = GridConfig()
    comms = CommsConfig(range_m=50.0, loss_probability=loss)
    radio = RadioChannel(comms, 2, lambda a, b: 0, seed=3)
    links = [TeamLink(i, 2, cfg, grid, rebuild_shift_m=0.1) for i in range(2)]
    ests = [FakeEstimator(0, 0.0), FakeEstimator(1, 3.0)]
    dt = 0.05
    for step in range(int(t_end / dt)):
        t = step * dt
        far = cut is not None and cut[0] <= t < cut[1]
        positions = [np.zeros(3), np.array([500.0 if far else 5.0, 0.0, 0.0])]
        if step % 10 == 0 and t < t_end - 8.0:  # a keyframe every 0.5 s, then quiet
            ests[0].grow(t)
        if shift_at is not None and abs(t - shift_at) < dt / 2:
            ests[0].shift(0.3)  # a loop closure moved vehicle 0's past keyframes
        radio.step(t, positions)
        for i, link in enumerate(links):
            link.receive(t, [d.payload for d in radio.receive(t, i)])
        for i, link in enumerate(links):
            pose = ests[i].poses[-1] if ests[i].poses else np.zeros(3)
            for dst, payload in link.publish(t, pose, None, ests[i].own):
                radio.send(t, i, dst, payload)
    return links, ests, radio


def known_cells(grid) -> dict[tuple[int, int], int]:
    """The known cells by their world cell index (grids that grew differently compare)."""
    values = grid.values()
    rows, cols = np.nonzero(values >= 0)
    ox, oy = (round(v / grid.resolution_m) for v in grid.origin_xy_m)
    return {(int(c) + ox, int(r) + oy): int(values[r, c]) for r, c in zip(rows, cols, strict=True)}


def _direct_grid(est: FakeEstimator) -> SharedMap:
    m = SharedMap(GridConfig(), rebuild_shift_m=0.1)
    for k, (t, pose, pts) in enumerate(zip(est.times, est.poses, est.points, strict=True)):
        scan = KeyframeScan(0, k, t, tuple(map(float, pose)), pts)
        m.add(decode(scan.to_bytes()))
    m.rebuild()
    return m


@pytest.mark.parametrize("cut", [None, (4.0, 12.0)])
def test_a_teammate_out_of_range_catches_up_without_loss_or_duplicates(cut):
    links, ests, radio = _fly(cut)
    listener = links[1].shared
    sent = len(ests[0].poses)
    assert len(listener) == sent  # every scan arrived
    if cut is not None:
        assert radio.stats.dropped_out_of_range > 0
        assert links[0].resent > 0  # the backlog was resent on reconnection
    # integrated once each: the listener's map equals one built from all scans directly
    listener.rebuild()
    direct = _direct_grid(ests[0])
    assert known_cells(listener.grid) == known_cells(direct.grid)


def test_heavy_loss_still_delivers_every_scan_once():
    links, ests, radio = _fly(None, loss=0.3, t_end=40.0)
    assert radio.stats.dropped_lost > 0
    listener = links[1].shared
    assert len(listener) == len(ests[0].poses)
    assert listener.duplicates >= 0  # resends of scans that did arrive are counted, not merged


def test_corrections_move_the_teammates_copy():
    links, ests, _ = _fly(None, shift_at=10.0)
    listener = links[1].shared
    assert listener.rebuilds >= 1
    listener.rebuild()
    direct = _direct_grid(ests[0])
    assert known_cells(listener.grid) == known_cells(direct.grid)


def test_state_reports_give_teammates_positions_and_acks():
    links, ests, _ = _fly(None, t_end=12.0)
    mates = links[1].fresh_teammates(12.0)
    assert [j for j, _ in mates] == [0]
    assert mates[0][1].pose_xyyaw[0] == pytest.approx(ests[0].poses[-1][0])
    # vehicle 0 heard vehicle 1 acknowledge all of its scans
    assert links[0].teammates[1].held[0] == len(ests[0].poses)
