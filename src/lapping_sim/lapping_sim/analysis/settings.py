"""AnalysisSettings: every window length and threshold of the classifier, in one place."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
import math
from typing import Any

from lapping_sim.analysis import lyapunov, period, spectrum, zero_one
from lapping_sim.analysis.errors import AnalysisError

# s of simulated time between verdicts of the analyser node and of lapping-analyse
REFRESH_PERIOD = 0.5


@dataclass(frozen=True)
class AnalysisSettings:
    """Defaults from the literature cited in each module; units in the comments."""

    # Windows.
    window_strobes: int = 1100          # strobes kept in the sliding window (1.68 s at 656.25 Hz)
    # strobes before any settled verdict: (min_repeats + 1) max_period
    min_strobes: int = 64
    # strobe periods after an amplitude change treated as transient
    settle_strobes: float = 50.0
                                        # (>> 1/(zeta w_n) = 0.09 strobes on paper-regimes; chaotic
                                        # transients last longer than the linear e-folding)
    max_samples: int = 1 << 20          # samples kept (memory bound; 8 MB per series)
    # Interpreting the deflection.
    backlash: float = 0.05e-3           # m, half backlash b (the paper's table): x = delta / b
    # Period detection on the strobe series (x, x').
    max_period: int = period.MAX_PERIOD                     # strobes
    period_relative_tolerance: float = period.RELATIVE_TOLERANCE  # 1, of the attractor's range
    period_absolute_tolerance: float = period.ABSOLUTE_TOLERANCE  # 1 (units of x and x')
    # repetitions seen before a period counts
    period_min_repeats: int = period.MIN_REPEATS
    # 0-1 test (Gottwald & Melbourne 2009) on strobe x.
    zero_one_min_strobes: int = zero_one.MIN_LENGTH         # strobes
    zero_one_c_count: int = zero_one.C_COUNT                # random c values
    zero_one_regular_below: float = zero_one.REGULAR_BELOW  # K below: regular
    zero_one_chaotic_above: float = zero_one.CHAOTIC_ABOVE  # K above: chaotic
    zero_one_seed: int = zero_one.DEFAULT_SEED              # rng seed, for reproducible verdicts
    # Largest Lyapunov exponent (Rosenstein et al. 1993) on the deflection samples.
    lyapunov_dimension: int = lyapunov.FLOW_DIMENSION       # embedding dimension (flow samples)
    lyapunov_strobe_dimension: int = lyapunov.MAP_DIMENSION  # when only strobes are available
    lyapunov_points: int = lyapunov.MAX_POINTS              # embedded points (most recent)
    lyapunov_min_growth: float = lyapunov.MIN_GROWTH        # nats; below: no exponential divergence
    lyapunov_min_fit_quality: float = 0.7                   # R^2 for the exponent's sign to count
    # Force spectrum.
    spectrum_segment: int = spectrum.SEGMENT                # samples per Welch segment
    spectrum_max_samples: int = 1 << 15                     # most recent samples used for the PSD

    def __post_init__(self) -> None:
        for name in ('window_strobes', 'min_strobes', 'max_samples', 'max_period',
                     'period_min_repeats', 'zero_one_min_strobes', 'zero_one_c_count',
                     'lyapunov_dimension', 'lyapunov_strobe_dimension', 'lyapunov_points',
                     'spectrum_segment', 'spectrum_max_samples'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise AnalysisError(name, value, 'must be an integer >= 1')
        for name in ('settle_strobes', 'backlash', 'period_relative_tolerance',
                     'period_absolute_tolerance', 'zero_one_regular_below',
                     'zero_one_chaotic_above', 'lyapunov_min_growth', 'lyapunov_min_fit_quality'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value >= 0):
                raise AnalysisError(name, value, 'must be a finite number >= 0')
        if self.backlash <= 0:
            raise AnalysisError('backlash', self.backlash, 'must be > 0 m')
        if not 0 < self.zero_one_regular_below <= self.zero_one_chaotic_above < 1:
            raise AnalysisError('zero_one thresholds',
                                (self.zero_one_regular_below, self.zero_one_chaotic_above),
                                'need 0 < regular_below <= chaotic_above < 1')
        if self.window_strobes < max(self.min_strobes, self.zero_one_min_strobes):
            raise AnalysisError('window_strobes', self.window_strobes,
                                f'must hold min_strobes ({self.min_strobes}) and '
                                f'zero_one_min_strobes ({self.zero_one_min_strobes})')

    def replace(self, **changes: Any) -> AnalysisSettings:
        """A validated copy with some settings changed."""
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise AnalysisError(unknown[0], changes[unknown[0]], 'no such analysis setting')
        return replace(self, **changes)


DEFAULT_SETTINGS = AnalysisSettings()
