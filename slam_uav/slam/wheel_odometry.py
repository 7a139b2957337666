"""Wheel odometry of a log made fit to predict scan motion: isolated spikes removed.

Real logs hold odometry poses that jump away and back: on the Intel log 186 poses sit 0.1-0.9 m
off both neighbours while the neighbours agree within centimetres (a logging glitch, not
motion: a wheeled robot cannot move 0.9 m in 0.35 ms). Interpolated at a scan's stamp, one
such pose would hand the scan matcher a prediction a metre off. A pose is a spike when it is
further than :data:`SPIKE_M` (or :data:`SPIKE_RAD` in heading) from both neighbours while the
neighbours are within half that of each other; spikes are dropped.

Poses ``(x, y, yaw)`` (m, m, rad) of the base in the odometry frame; times s.
"""

from __future__ import annotations

import numpy as np

SPIKE_M = 0.1
"""A pose this far (m) from both neighbours, whose neighbours agree, is a spike."""
SPIKE_RAD = 0.1
"""...or this far in heading (rad)."""


def _gap(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d_xy = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1])
    d_yaw = np.abs((a[:, 2] - b[:, 2] + np.pi) % (2 * np.pi) - np.pi)
    return d_xy, d_yaw


def spike_mask(xy_yaw: np.ndarray) -> np.ndarray:
    """``(M,)`` True at the isolated spikes of an odometry track ``(M, 3)`` (ends never)."""
    p = np.asarray(xy_yaw, dtype=np.float64).reshape(-1, 3)
    mask = np.zeros(len(p), dtype=bool)
    if len(p) < 3:
        return mask
    prev_xy, prev_yaw = _gap(p[1:-1], p[:-2])
    next_xy, next_yaw = _gap(p[1:-1], p[2:])
    span_xy, span_yaw = _gap(p[2:], p[:-2])
    far = ((prev_xy > SPIKE_M) & (next_xy > SPIKE_M) & (span_xy < 0.5 * SPIKE_M)) | (
        (prev_yaw > SPIKE_RAD) & (next_yaw > SPIKE_RAD) & (span_yaw < 0.5 * SPIKE_RAD)
    )
    mask[1:-1] = far
    return mask


def despiked(t: np.ndarray, xy_yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The track without its isolated spikes: ``(t (K,), xy_yaw (K, 3))``."""
    keep = ~spike_mask(xy_yaw)
    return np.asarray(t)[keep], np.asarray(xy_yaw).reshape(-1, 3)[keep]
