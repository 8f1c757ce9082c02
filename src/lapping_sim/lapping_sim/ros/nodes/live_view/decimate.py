"""Min/max decimation of a uniformly sampled series, for a display that cannot take every
sample: each interval of `per` samples becomes two values, its minimum and its maximum in
the order they came, so a peak or an impact stays visible however far the series is thinned
(the peak-detect mode of an oscilloscope). A last, shorter interval is kept as it is."""

import numpy as np


def samples_per_interval(rate, sample_period):
    """Samples in one interval of 1/rate s (at least one)."""
    return max(1, round(1.0 / (rate * sample_period)))


def _ordered(blocks):
    """(m, 2): per row of blocks its minimum and maximum, the earlier first."""
    low, high = blocks.argmin(axis=1), blocks.argmax(axis=1)
    rows = np.arange(len(blocks))
    first = np.where(low <= high, low, high)
    second = np.where(low <= high, high, low)
    return np.stack([blocks[rows, first], blocks[rows, second]], axis=1)


def min_max(values, per):
    """The decimated series of values (1-D), two values per interval of per samples."""
    values = np.asarray(values, dtype=np.float64)
    whole = len(values) // per * per
    parts = [_ordered(values[:whole].reshape(-1, per))] if whole else []
    if whole < len(values):
        parts.append(_ordered(values[whole:].reshape(1, -1)))
    return np.concatenate(parts).ravel() if parts else values[:0].copy()
