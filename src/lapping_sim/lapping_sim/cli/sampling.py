"""Bounded samples of a recording of any length, for its figures: the newest values of a
stream (Tail) and a min/max envelope over all of it (Envelope). Each holds a fixed number of
values, set when it is made, however much data goes through it."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


class Tail:
    """The newest `capacity` values of a stream of arrays, in order, in one fixed buffer."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f'capacity = {capacity} must be at least 1')
        self._buffer = np.empty(int(capacity))
        self.written = 0     # values that went through, kept or not

    @property
    def capacity(self) -> int:
        return self._buffer.size

    def __len__(self) -> int:
        return min(self.written, self.capacity)

    def extend(self, values: ArrayLike) -> None:
        new = np.asarray(values, dtype=np.float64).reshape(-1)
        capacity, total = self.capacity, new.size
        new = new[-capacity:]
        start = (self.written + total - new.size) % capacity
        first = min(new.size, capacity - start)
        self._buffer[start:start + first] = new[:first]
        self._buffer[:new.size - first] = new[first:]
        self.written += total

    def values(self) -> NDArray[np.float64]:
        """The kept values, oldest first (a copy)."""
        if self.written <= self.capacity:
            return self._buffer[:self.written].copy()
        start = self.written % self.capacity
        return np.concatenate((self._buffer[start:], self._buffer[:start]))


class Envelope:
    """Min and max per interval of a stream of (time, values) blocks, in at most `capacity`
    intervals. Each block starts an interval while there is room; when there is none,
    neighbouring intervals merge in pairs and each then spans twice as many blocks, so a
    peak of any length stays visible at any recording length."""

    def __init__(self, capacity: int) -> None:
        if capacity < 2 or capacity % 2:
            raise ValueError(f'capacity = {capacity} must be even and at least 2')
        self._time = np.empty(capacity)     # s, of each interval's first block
        self._low = np.empty(capacity)
        self._high = np.empty(capacity)
        self.count = 0              # intervals in use
        self.blocks_per_interval = 1
        self._in_last = 0           # blocks in the newest interval
        self.blocks = 0             # blocks that went through

    @property
    def capacity(self) -> int:
        return self._time.size

    def add(self, time: float, values: ArrayLike) -> None:
        """One block at time (s); NaN values are left out (an all-NaN block has none)."""
        block = np.asarray(values, dtype=np.float64).reshape(-1)
        low = float(np.fmin.reduce(block)) if block.size else math.nan
        high = float(np.fmax.reduce(block)) if block.size else math.nan
        self.blocks += 1
        if self.count and self._in_last < self.blocks_per_interval:
            i = self.count - 1
            self._low[i] = np.fmin(self._low[i], low)
            self._high[i] = np.fmax(self._high[i], high)
            self._in_last += 1
            return
        if self.count == self.capacity:
            self._merge_pairs()
        i = self.count
        self._time[i], self._low[i], self._high[i] = time, low, high
        self.count += 1
        self._in_last = 1

    def _merge_pairs(self) -> None:
        """Every interval is full here (a block starts a new one only then)."""
        half = self.count // 2
        self._time[:half] = self._time[0:self.count:2]
        self._low[:half] = np.fmin(self._low[0:self.count:2], self._low[1:self.count:2])
        self._high[:half] = np.fmax(self._high[0:self.count:2], self._high[1:self.count:2])
        self.count = half
        self.blocks_per_interval *= 2

    def arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(start time, min, max) of each interval, oldest first (copies)."""
        n = self.count
        return self._time[:n].copy(), self._low[:n].copy(), self._high[:n].copy()
