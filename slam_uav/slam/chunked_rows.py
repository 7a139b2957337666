"""Append-only rows of floats in fixed blocks that never move: memory that grows with the data.

The mission's 40 Hz logs (the odometry track, the evaluation's true trajectory) used to live in
numpy arrays that doubled when full. Each doubling copied the data into a new array twice the
size and freed the old one, and the C allocator kept the freed space: the logs of an hour held
28 MB of resident memory for 13 MB of samples, half of it arriving in one step at 131,072
samples (3277 s: the hour-long mission's last tenth, where its resident memory rose by
35.5 MB at once; benchmarks/RESULTS.md). Here a full block stays where it is and the next
one is allocated beside it; whole-column reads build a new array (rare: the run's end, a
recording's path).

Units and frames are the owner's; the rows are float64.
"""

from __future__ import annotations

import bisect

import numpy as np

BLOCK_ROWS = 8192
"""Rows per block: 8192 x 4 columns x 8 B = 256 kB, a few blocks per hour at 40 Hz."""


class ChunkedRows:
    """Rows of ``width`` float64 values, appended one at a time."""

    def __init__(self, width: int, block_rows: int = BLOCK_ROWS) -> None:
        self.width, self.block_rows = int(width), int(block_rows)
        self._blocks: list[np.ndarray] = []
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def append(self, values) -> None:
        """One row: ``width`` numbers."""
        k = self._n % self.block_rows
        if k == 0:
            self._blocks.append(np.empty((self.block_rows, self.width)))
        self._blocks[-1][k] = values
        self._n += 1

    def row(self, i: int) -> np.ndarray:
        """Row ``i`` (negative from the end), a copy."""
        if not -self._n <= i < self._n:
            raise IndexError(f"row {i} of {self._n}")
        i %= self._n
        return self._blocks[i // self.block_rows][i % self.block_rows].copy()

    def columns(self, start: int, stop: int) -> np.ndarray:
        """Columns ``start:stop`` of every row, (N, stop - start), a new array."""
        if self._n == 0:
            return np.zeros((0, stop - start))
        last = self._n - (len(self._blocks) - 1) * self.block_rows
        parts = [b[:, start:stop] for b in self._blocks[:-1]]
        parts.append(self._blocks[-1][:last, start:stop])
        return np.concatenate(parts)

    def searchsorted(self, column: int, value: float) -> int:
        """Where ``value`` goes in ``column`` (ascending over all rows), numpy's side "left"."""
        if self._n == 0:
            return 0
        firsts = [float(b[0, column]) for b in self._blocks]
        k = max(bisect.bisect_left(firsts, value) - 1, 0)
        filled = min(self.block_rows, self._n - k * self.block_rows)
        block = self._blocks[k][:filled, column]
        return k * self.block_rows + int(np.searchsorted(block, value, side="left"))
