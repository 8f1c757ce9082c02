"""The 0-1 test for chaos, correlation method.

Gottwald G. A., Melbourne I. (2009), On the implementation of the 0-1 test for
chaos, SIAM J. Appl. Dyn. Syst. 8, 129-145 (arXiv:0906.1418). For an observable
phi(j), j = 1..N, and c in (0, pi):

    p_c(n) = sum_{j<=n} phi(j) cos(j c),  q_c(n) = sum_{j<=n} phi(j) sin(j c)
    M_c(n) = mean_j [p_c(j+n) - p_c(j)]^2 + [q_c(j+n) - q_c(j)]^2,  n <= n_cut = N/10
    D_c(n) = M_c(n) - (E phi)^2 (1 - cos n c) / (1 - cos c)      (modified displacement)
    K_c    = corr(n, D_c(n)),   K = median of K_c over c drawn in (pi/5, 4 pi/5)

K -> 0 for regular (periodic, quasi-periodic) and K -> 1 for chaotic dynamics.
The data must be a map or a not oversampled flow: here the strobe series.
M_c is computed for all lags at once from FFT autocorrelations.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lapping_sim.analysis._checks import count, series
from lapping_sim.analysis.errors import AnalysisError

# points; Gottwald & Melbourne (2009) work with N >= 1000 (their figures use 2000+)
MIN_LENGTH = 1000
C_COUNT = 100                   # random c values, as in Gottwald & Melbourne (2009)
C_LOW = math.pi / 5             # c range avoiding the resonances at c = 0 and c = pi (ibid.)
C_HIGH = 4 * math.pi / 5
LAG_FRACTION = 0.1              # n_cut = N / 10 (ibid.)
REGULAR_BELOW = 0.2             # K < 0.2: regular
CHAOTIC_ABOVE = 0.7             # K > 0.7: chaotic
DEFAULT_SEED = 20090211         # fixed default so that a verdict is reproducible


@dataclass(frozen=True)
class ZeroOneResult:
    """Outcome of zero_one_test."""

    k: float                    # 1, median K_c; NaN when the series is shorter than min_length
    k_values: NDArray[np.float64]   # K_c per c
    c_values: NDArray[np.float64]   # rad
    points: int                 # N
    lags: int                   # n_cut

    @property
    def sufficient(self) -> bool:
        return not math.isnan(self.k)


def zero_one_test(phi: ArrayLike, c_count: int = C_COUNT, c_low: float = C_LOW,
                  c_high: float = C_HIGH, lag_fraction: float = LAG_FRACTION,
                  min_length: int = MIN_LENGTH,
                  rng: np.random.Generator | int | None = DEFAULT_SEED) -> ZeroOneResult:
    """The 0-1 test on a scalar series phi (e.g. strobe_x); K is NaN if len(phi) < min_length.

    rng: a Generator, or a seed for one (None: fresh entropy, not reproducible).
    Raises AnalysisError on an empty or non-finite series or bad parameters.
    """
    values = series('phi', phi, min_length=1)
    n_c = count('c_count', c_count, low=1)
    minimum = count('min_length', min_length, low=10)
    if not (0.0 < c_low < c_high < math.pi):
        raise AnalysisError('c range', (c_low, c_high), 'must satisfy 0 < c_low < c_high < pi')
    if not (0.0 < lag_fraction < 1.0):
        raise AnalysisError('lag_fraction', lag_fraction, 'must be in (0, 1)')
    generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    n = values.size
    lags = max(2, int(round(n * lag_fraction)))
    c = c_low + (c_high - c_low) * generator.random(n_c)
    if n < minimum:
        return ZeroOneResult(math.nan, np.full(n_c, math.nan), c, n, lags)
    if np.ptp(values) <= 1e-12 * max(1.0, float(np.max(np.abs(values)))):
        # A constant observable: p, q stay on a circle, D_c = 0 up to round-off.
        return ZeroOneResult(0.0, np.zeros(n_c), c, n, lags)
    k_values = _k_correlation(values, c, lags)
    return ZeroOneResult(float(np.median(k_values)), k_values, c, n, lags)


def zero_one_k(phi: ArrayLike, **options: object) -> float:
    """Just K of zero_one_test (same options)."""
    return zero_one_test(phi, **options).k  # type: ignore[arg-type]


def _k_correlation(phi: NDArray[np.float64], c: NDArray[np.float64],
                   lags: int) -> NDArray[np.float64]:
    n = phi.size
    j = np.arange(1, n + 1)
    z = np.cumsum(phi[None, :] * np.exp(1j * np.outer(c, j)), axis=1)    # p + i q, (n_c, N)
    size = 1 << (2 * n - 1).bit_length()
    spectrum = np.fft.fft(z, size, axis=1)
    cross = np.fft.ifft(spectrum * np.conj(spectrum), axis=1)[:, 1:lags + 1].real
    # S[m] = sum_{j<=m+1} |z_j|^2
    power = np.cumsum(np.abs(z) ** 2, axis=1)
    shift = np.arange(1, lags + 1)
    head = power[:, n - 1 - shift]                                       # sum_{j=1}^{N-n} |z_j|^2
    tail = power[:, n - 1:n] - power[:, shift - 1]                       # sum_{j=n+1}^{N} |z_j|^2
    mean_square = (head + tail - 2.0 * cross) / (n - shift)
    oscillation = phi.mean() ** 2 * (1.0 - np.cos(np.outer(c, shift))) / (1.0 - np.cos(c))[:, None]
    displacement = mean_square - oscillation
    xi = shift - shift.mean()
    centred = displacement - displacement.mean(axis=1, keepdims=True)
    spread = np.sqrt(np.sum(centred ** 2, axis=1) * np.sum(xi ** 2))
    with np.errstate(invalid='ignore', divide='ignore'):
        k = np.where(spread > 0.0, centred @ xi / spread, 0.0)
    return k
