"""Character of the lapping force: peak, RMS, crest factor and spectral entropy.

Spectral entropy (Powell G. E., Percival I. C. (1979), J. Phys. A 12, 2053;
Inouye T. et al. (1991), Electroencephalogr. Clin. Neurophysiol. 79, 204):
the Shannon entropy of the normalised power spectrum over its frequency bins,
divided by ln(number of bins), so 0..1. A sine concentrates its power in a few
bins (low), a train of periodic pulses in a comb of harmonics (medium),
broadband motion spreads it over all bins (near 1). The PSD is Welch's
(Welch P. D. (1967), IEEE Trans. Audio Electroacoust. 15, 70): Hann window,
50 % overlap, mean removed per segment.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import welch

from lapping_sim.analysis._checks import count, positive, series

# samples per Welch segment (the entropy is normalised by its bin count)
SEGMENT = 1024


@dataclass(frozen=True)
class ForceCharacter:
    """Force statistics over one window."""

    peak: float                 # N, max |W|
    rms: float                  # N, root mean square of W
    crest_factor: float         # 1, peak / rms (NaN if rms = 0)
    spectral_entropy: float     # 1, 0..1 (NaN for a constant force)


def spectral_entropy(values: ArrayLike, sample_period: float = 1.0,
                     segment: int = SEGMENT) -> float:
    """Normalised spectral entropy 0..1 of a signal (Welch PSD); NaN if it has no AC power."""
    s = series('signal', values, min_length=8)
    positive('sample_period', sample_period)
    length = min(count('segment', segment, low=8), s.size)
    _, psd = welch(s, fs=1.0 / sample_period, window='hann', nperseg=length,
                   noverlap=length // 2, detrend='constant')
    total = float(psd.sum())
    if not total > 0.0 or psd.size < 2:
        return math.nan
    p = psd[psd > 0.0] / total
    return float(-(p * np.log(p)).sum() / math.log(psd.size))


def force_character(force: ArrayLike, sample_period: float, segment: int = SEGMENT,
                    peak: float | None = None, rms: float | None = None) -> ForceCharacter:
    """Peak, RMS, crest factor and spectral entropy of force samples (N).

    peak, rms: values taken on every integration step (the rig's chunk statistics),
    preferred over the samples' own when given.
    """
    f = series('force', force, min_length=8)
    top = float(np.max(np.abs(f))) if peak is None else float(peak)
    mean_square = float(np.sqrt(np.mean(f * f))) if rms is None else float(rms)
    crest = top / mean_square if mean_square > 0.0 else math.nan
    return ForceCharacter(top, mean_square, crest, spectral_entropy(f, sample_period, segment))
