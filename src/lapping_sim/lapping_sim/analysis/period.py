"""Period of the motion from its stroboscopic Poincare series.

A periodic orbit of period n strobes repeats every n points of the section:
p[i + n] = p[i] for every i. The test asks that of every point of the
(post-transient) window, to a tolerance relative to the attractor's size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from lapping_sim.analysis._checks import count, series
from lapping_sim.analysis.errors import AnalysisError

MAX_PERIOD = 16                 # strobes; beyond it a periodic orbit is reported as no period
RELATIVE_TOLERANCE = 1e-3       # 1, of each coordinate's peak-to-peak range over the window
# same unit as the series (x = delta/b: 1e-6 b = 0.05 nm on the paper's rig)
ABSOLUTE_TOLERANCE = 1e-6
MIN_REPEATS = 3                 # a period n must be seen repeating at least this many times


@dataclass(frozen=True)
class PeriodResult:
    """Outcome of detect_period_detail."""

    period: int                 # strobes, 0 if none up to max_period
    deviation: float            # 1, max |p[i+n]-p[i]| / tolerance for the reported (or closest) n
    closest: int                # the n with the smallest deviation (= period when one is found)
    points: int                 # length of the series tested
    tolerance: tuple[float, ...]  # per coordinate, in the series' unit


def detect_period_detail(points: ArrayLike, max_period: int = MAX_PERIOD,
                         relative_tolerance: float = RELATIVE_TOLERANCE,
                         absolute_tolerance: float = ABSOLUTE_TOLERANCE,
                         min_repeats: int = MIN_REPEATS) -> PeriodResult:
    """Smallest n <= max_period with |p[i+n] - p[i]| <= tolerance for every i, per coordinate.

    points: (N,) or (N, d), e.g. column_stack((strobe_x, strobe_x_dot)).
    tolerance = relative_tolerance * peak-to-peak range + absolute_tolerance.
    A candidate n is tested only if N >= (min_repeats + 1) n.
    """
    repeats = count('min_repeats', min_repeats, low=1)
    p = series('points', points, min_length=repeats + 1, ndim=2)
    limit = count('max_period', max_period, low=1)
    if not (relative_tolerance >= 0.0 and absolute_tolerance >= 0.0
            and relative_tolerance + absolute_tolerance > 0.0):
        raise AnalysisError('tolerance', (relative_tolerance, absolute_tolerance),
                            'relative and absolute tolerances must be >= 0, not both 0')
    tolerance = relative_tolerance * np.ptp(p, axis=0) + absolute_tolerance
    n_points = p.shape[0]
    best_n, best_deviation = 0, np.inf
    for n in range(1, min(limit, n_points // (repeats + 1)) + 1):
        deviation = float(np.max(np.abs(p[n:] - p[:-n]) / tolerance))
        if deviation < best_deviation:
            best_n, best_deviation = n, deviation
        if deviation <= 1.0:
            return PeriodResult(n, deviation, n, n_points, tuple(tolerance.tolist()))
    return PeriodResult(0, best_deviation, best_n, n_points, tuple(tolerance.tolist()))


def detect_period(points: ArrayLike, max_period: int = MAX_PERIOD,
                  relative_tolerance: float = RELATIVE_TOLERANCE,
                  absolute_tolerance: float = ABSOLUTE_TOLERANCE,
                  min_repeats: int = MIN_REPEATS) -> int:
    """Period in strobes (see detect_period_detail), 0 if none up to max_period."""
    return detect_period_detail(points, max_period, relative_tolerance, absolute_tolerance,
                                min_repeats).period
