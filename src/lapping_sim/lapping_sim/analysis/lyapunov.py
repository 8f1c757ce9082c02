"""Largest Lyapunov exponent from a scalar series, by the method of Rosenstein et al.

Rosenstein M. T., Collins J. J., De Luca C. J. (1993), A practical method for
calculating largest Lyapunov exponents from small data sets, Physica D 65,
117-134. Delay-embed the series, pair every point with its nearest neighbour
outside a Theiler window (temporal separation > the mean period), follow each
pair k steps and average ln d_j(k) over pairs: the curve y(k) rises with slope
lambda per step until the distances reach the attractor's size. lambda is the
least-squares slope of y over the fit range.

Defaults from the paper: the Theiler window is the mean period (reciprocal of
the spectrum's mean frequency); for a sampled flow the embedding lag is where
the autocorrelation drops below 1 - 1/e. For a map (the strobe series) lag 1.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from lapping_sim.analysis._checks import count, positive, series
from lapping_sim.analysis.errors import AnalysisError, InsufficientDataError

MAP_DIMENSION = 4               # embedding dimension for strobe (map) series
FLOW_DIMENSION = 5              # for sampled flows (x, x', two forcing phases: attractor dim < 2.5)
# embedded points used (the most recent); Rosenstein's tests use 1000-5000
MAX_POINTS = 4000
LAG_SAMPLES = 1 << 14     # recent samples whose autocorrelation sets the delay (many periods)
# fit while y(k) < y(0) + FIT_FRACTION (max y - y(0)): before saturation
FIT_FRACTION = 0.7
HORIZON_PERIODS = 10            # divergence followed for this many mean periods
MIN_HORIZON = 10                # steps
# nats; a rise below this over the fit range is not exponential divergence
MIN_GROWTH = 1.0
AUTOCORRELATION_DROP = 1.0 - 1.0 / math.e   # Rosenstein et al. (1993): lag where acf < 1 - 1/e


@dataclass(frozen=True)
class LyapunovEstimate:
    """Outcome of rosenstein / flow_lyapunov."""

    exponent_per_step: float    # 1/step of the divergence curve
    exponent_per_sample: float  # 1/sample of the input series (per iteration for a map)
    exponent: float             # 1/s, exponent_per_sample / sample_period
    fit_quality: float          # 1, R^2 of the linear fit (0 when y is flat)
    growth: float               # nats, rise of the fitted line across the fit range
    fit_range: tuple[int, int]  # steps, first and last k of the fit
    divergence: NDArray[np.float64]  # <ln d(k)>, k = 0..horizon steps
    step: int                   # input samples per step (the stride)
    dimension: int
    lag: int                    # steps (of the strided series)
    theiler: int                # steps
    points: int                 # reference points used

    @property
    def significant(self) -> bool:
        """True if the divergence grows by at least MIN_GROWTH nats, i.e. the sign means
        something."""
        return self.growth >= MIN_GROWTH


def delay_embedding(values: ArrayLike, dimension: int, lag: int) -> NDArray[np.float64]:
    """Rows (s[i], s[i+lag], ..., s[i+(dimension-1) lag])."""
    s = series('series', values)
    m = count('dimension', dimension, low=1)
    tau = count('lag', lag, low=1)
    rows = s.size - (m - 1) * tau
    if rows < 1:
        raise InsufficientDataError('series', s, f'too short for dimension {m} and lag {tau}')
    return np.lib.stride_tricks.sliding_window_view(s, (m - 1) * tau + 1)[:, ::tau].copy()


def autocorrelation(values: ArrayLike, max_lag: int | None = None) -> NDArray[np.float64]:
    """Normalised autocorrelation r(0..max_lag) (r(0) = 1), by FFT; zeros for a constant series."""
    s = series('series', values, min_length=2)
    s = s - s.mean()
    n = s.size
    top = n - 1 if max_lag is None else min(count('max_lag', max_lag, low=1), n - 1)
    spectrum = np.fft.rfft(s, 1 << (2 * n - 1).bit_length())
    acf = np.fft.irfft(spectrum * np.conj(spectrum))[:top + 1]
    return acf / acf[0] if acf[0] > 0.0 else np.zeros(top + 1)


def embedding_lag(values: ArrayLike, method: str = 'rosenstein') -> int:
    """Delay in samples: 'rosenstein' (acf drops below 1 - 1/e) or 'first_minimum' of the acf."""
    acf = autocorrelation(values)
    if method == 'rosenstein':
        below = np.flatnonzero(acf < AUTOCORRELATION_DROP)
        return int(below[0]) if below.size else 1
    if method == 'first_minimum':
        inner = acf[1:-1]
        minima = np.flatnonzero((inner < acf[:-2]) & (inner <= acf[2:]))
        return int(minima[0] + 1) if minima.size else 1
    raise AnalysisError('method', method, "must be 'rosenstein' or 'first_minimum'")


def mean_period(values: ArrayLike) -> float:
    """Reciprocal of the power spectrum's mean frequency, in samples (Rosenstein et al. 1993)."""
    s = series('series', values, min_length=2)
    power = np.abs(np.fft.rfft(s - s.mean())) ** 2
    frequency = np.fft.rfftfreq(s.size)
    total = power[1:].sum()
    if total <= 0.0:
        return 1.0
    return float(1.0 / max((frequency[1:] * power[1:]).sum() / total, 1.0 / s.size))


def rosenstein(values: ArrayLike, sample_period: float = 1.0, dimension: int = MAP_DIMENSION,
               lag: int = 1, theiler: int | None = None, horizon: int | None = None,
               fit_range: tuple[int, int] | None = None, max_points: int = MAX_POINTS,
               step: int = 1, fit_fraction: float = FIT_FRACTION) -> LyapunovEstimate:
    """Largest Lyapunov exponent of a series (a map's iterates or a flow's samples).

    values: the series, one sample every sample_period seconds. step: use every step-th
    sample (lag, theiler, horizon and fit_range count these strided steps).
    theiler: default the mean period; horizon: default HORIZON_PERIODS mean periods;
    fit_range: (first, last) step, default from 0 until y(k) first reaches
    y(0) + fit_fraction (max y - y(0)).
    """
    dt = positive('sample_period', sample_period)
    stride = count('step', step, low=1)
    s = series('series', values, min_length=2)[::stride]
    m, tau = count('dimension', dimension, low=1), count('lag', lag, low=1)
    # the recent part: many periods, a cheap FFT
    period = mean_period(s[-min(s.size, LAG_SAMPLES):])
    w = count('theiler', theiler, low=0) if theiler is not None else max(1, math.ceil(period))
    k_max = (count('horizon', horizon, low=2) if horizon is not None
             else max(MIN_HORIZON, math.ceil(HORIZON_PERIODS * period)))
    if not 0.0 < fit_fraction <= 1.0:
        raise AnalysisError('fit_fraction', fit_fraction, 'must be in (0, 1]')
    cap = count('max_points', max_points, low=10)
    rows = s.size - (m - 1) * tau
    needed = k_max + 2 * w + 10
    if rows < needed:
        raise InsufficientDataError('series', s, f'{rows} embedded points, need >= {needed} for '
                                    f'horizon {k_max} and Theiler window {w}')
    embedded = delay_embedding(s[-(min(rows, cap + k_max) + (m - 1) * tau):], m, tau)
    n_ref = embedded.shape[0] - k_max
    reference = embedded[:n_ref]
    neighbours = min(n_ref, 2 * w + 2)
    _, index = cKDTree(reference).query(reference, k=neighbours)
    index = index.reshape(n_ref, neighbours)
    allowed = np.abs(index - np.arange(n_ref)[:, None]) > w
    if not np.all(allowed.any(axis=1)):
        raise InsufficientDataError('series', s, f'no neighbour outside the Theiler window {w}')
    nearest = index[np.arange(n_ref), allowed.argmax(axis=1)]
    floor = 1e-12 * max(float(np.ptp(s)), 1e-300)
    ks = np.arange(k_max + 1)
    curve = np.empty(k_max + 1)
    own = np.arange(n_ref)
    for k in ks:   # one vector operation per step keeps memory at n_ref * dimension
        distance = np.linalg.norm(embedded[own + k] - embedded[nearest + k], axis=1)
        curve[k] = np.log(np.maximum(distance, floor)).mean()
    first, last = _fit_range(curve, fit_range, fit_fraction)
    slope, quality = _line_fit(ks[first:last + 1], curve[first:last + 1])
    per_sample = slope / stride
    return LyapunovEstimate(slope, per_sample, per_sample / dt, quality, slope * (last - first),
                            (first, last), curve, stride, m, tau, w, n_ref)


def flow_lyapunov(values: ArrayLike, sample_period: float, dimension: int = FLOW_DIMENSION,
                  lag_method: str = 'rosenstein', max_points: int = MAX_POINTS,
                  fit_fraction: float = FIT_FRACTION) -> LyapunovEstimate:
    """rosenstein for densely sampled flow data (e.g. deflection samples).

    The embedding delay J comes from the autocorrelation (lag_method, see embedding_lag);
    the series is strided by J so that max_points cover as much of the attractor as
    possible, and embedded with lag 1 in the strided samples.
    """
    s = series('series', values, min_length=16)
    tail = s[-min(s.size, LAG_SAMPLES):]
    delay = embedding_lag(tail, lag_method)
    return rosenstein(s, sample_period, dimension, lag=1, max_points=max_points, step=delay,
                      fit_fraction=fit_fraction)


def _fit_range(curve: NDArray[np.float64], fit_range: tuple[int, int] | None,
               fraction: float) -> tuple[int, int]:
    top = curve.size - 1
    if fit_range is not None:
        first, last = fit_range
        if not (isinstance(first, (int, np.integer)) and isinstance(last, (int, np.integer))
                and 0 <= first < last <= top):
            raise AnalysisError('fit_range', fit_range,
                                f'must be integers 0 <= first < last <= {top}')
        return int(first), int(last)
    target = curve[0] + fraction * (curve.max() - curve[0])
    reached = np.flatnonzero(curve >= target)
    last = int(reached[0]) if reached.size else top
    return 0, min(top, max(last, 2))


def _line_fit(k: NDArray[np.int_], y: NDArray[np.float64]) -> tuple[float, float]:
    """Least-squares slope and R^2 (0 for a flat curve)."""
    kc = k - k.mean()
    yc = y - y.mean()
    slope = float(kc @ yc / (kc @ kc))
    total = float(yc @ yc)
    if total <= 1e-24 * max(1.0, float(y @ y)):
        return 0.0, 0.0
    residual = yc - slope * kc
    return slope, max(0.0, 1.0 - float(residual @ residual) / total)
