"""Input validation shared by the analysis functions (raises AnalysisError)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lapping_sim.analysis.errors import AnalysisError, InsufficientDataError

FloatArray = NDArray[np.float64]


def series(name: str, values: ArrayLike, min_length: int = 1, ndim: int = 1) -> FloatArray:
    """values as a finite float64 array of ndim (1, or 2 with one column per coordinate)."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise AnalysisError(name, values, f'not numeric ({error})') from None
    if ndim == 2 and array.ndim == 1:
        array = array[:, None]
    if array.ndim != ndim:
        raise AnalysisError(name, array, f'must be {ndim}-dimensional')
    if array.shape[0] < min_length:
        raise InsufficientDataError(name, array, f'needs at least {min_length} samples, '
                                                 f'got {array.shape[0]}')
    if not np.all(np.isfinite(array)):
        raise AnalysisError(name, array, 'contains NaN or infinite samples')
    return array


def positive(name: str, value: Any) -> float:
    """value as a finite float > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise AnalysisError(name, value, 'must be a number')
    number = float(value)
    if not (math.isfinite(number) and number > 0.0):
        raise AnalysisError(name, value, 'must be finite and > 0')
    return number


def count(name: str, value: Any, low: int = 0) -> int:
    """value as an int >= low."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise AnalysisError(name, value, 'must be an integer')
    if value < low:
        raise AnalysisError(name, value, f'must be >= {low}')
    return int(value)
