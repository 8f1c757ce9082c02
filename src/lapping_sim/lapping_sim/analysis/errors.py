"""Errors raised by the analysis functions; the streaming Analyser never raises them."""

from __future__ import annotations

from typing import Any

import numpy as np

from lapping_sim.errors import NamedValueError


def describe(value: Any) -> str:
    """A short description of a value for an error message (arrays by shape, not content)."""
    if isinstance(value, np.ndarray):
        if value.size == 0:
            return f'empty array (shape {value.shape})'
        bad = int(np.count_nonzero(~np.isfinite(value))) if value.dtype.kind in 'fc' else 0
        what = f'array of shape {value.shape}'
        return f'{what} with {bad} non-finite values' if bad else what
    return repr(value)


class AnalysisError(NamedValueError, ValueError):
    """An input to an analysis function is unusable.

    The message names the input, describes the offending value and says why.
    """

    def format_message(self) -> str:
        return f'{self.name} = {describe(self.value)}: {self.reason}'


class InsufficientDataError(AnalysisError):
    """Too few samples for a method (e.g. fewer points than the embedding needs)."""
