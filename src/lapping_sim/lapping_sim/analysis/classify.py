"""The regime decision for one window of published rig data.

Rules, in order:
  non-finite or missing samples                  -> INSUFFICIENT_DATA
  less than settle time since an amplitude change -> TRANSIENT
  no separation over the window                  -> NO_SEPARATION (linear, periodic motion)
  fewer than min_strobes strobes                  -> INSUFFICIENT_DATA
  a period n <= max_period in the strobe series   -> PERIODIC_IMPACTS, period n
  (the two periodic verdicts estimate no Lyapunov exponent: NaN)
  fewer than zero_one_min_strobes strobes         -> INSUFFICIENT_DATA
  0-1 test K > chaotic_above (Lyapunov > 0 supports) -> CHAOTIC
  K < regular_below                               -> QUASI_PERIODIC (regular, no period <= max)
  in between                                      -> by the Lyapunov estimate, lower confidence
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lapping_sim.analysis._checks import positive
from lapping_sim.analysis.contact import (
    CONTACT_NAMES,
    CONTACT_NONE,
    ContactSummary,
    contact_from_counts,
    contact_from_samples,
)
from lapping_sim.analysis.errors import AnalysisError
from lapping_sim.analysis.lyapunov import LyapunovEstimate, flow_lyapunov, rosenstein
from lapping_sim.analysis.period import detect_period_detail
from lapping_sim.analysis.settings import DEFAULT_SETTINGS, AnalysisSettings
from lapping_sim.analysis.spectrum import force_character
from lapping_sim.analysis.zero_one import zero_one_test

# Codes of lapping_msgs/RegimeClassification.
REGIME_INSUFFICIENT_DATA = 0
REGIME_NO_SEPARATION = 1
REGIME_PERIODIC_IMPACTS = 2
REGIME_QUASI_PERIODIC = 3
REGIME_CHAOTIC = 4
REGIME_TRANSIENT = 5
SPARSE_SAMPLES_PER_IMPACT = 10.0   # below: impact counts from samples are likely too low
LYAPUNOV_MIN_SERIES = 64   # samples or strobes below which no Lyapunov estimate is tried
NOT_ESTIMATED = 'Lyapunov not estimated: the motion is periodic'

REGIME_NAMES = {REGIME_INSUFFICIENT_DATA: 'insufficient data',
                REGIME_NO_SEPARATION: 'no separation',
                REGIME_PERIODIC_IMPACTS: 'periodic impacts',
                REGIME_QUASI_PERIODIC: 'quasi-periodic',
                REGIME_CHAOTIC: 'chaotic',
                REGIME_TRANSIENT: 'transient'}


@dataclass(frozen=True)
class ChunkStats:
    """Statistics one published chunk carries, taken by the rig on every integration step."""

    duration: float                 # s, simulated time the chunk covers
    drive_side_impacts: int         # count
    back_side_impacts: int          # count
    peak_force: float = math.nan    # N, max |W|
    rms_force: float = math.nan     # N
    min_deflection: float = math.nan  # m
    max_deflection: float = math.nan  # m


@dataclass(frozen=True)
class Verdict:
    """One classification; field names follow lapping_msgs/RegimeClassification."""

    regime: int                     # REGIME_* code
    regime_name: str
    period: int                     # strobes, 0 if none
    contact_type: int               # CONTACT_* code
    contact_name: str
    drive_side_impacts_per_mesh_cycle: float   # 1/cycle
    back_side_impacts_per_mesh_cycle: float    # 1/cycle
    lyapunov_exponent: float        # 1/s, NaN if not estimated
    lyapunov_fit_quality: float     # 1, R^2 of the divergence fit
    zero_one_k: float               # 1, NaN when the 0-1 test was not used
    confidence: float               # 1, 0..1
    window_length: float            # s, simulated time covered by the window
    ultrasonic_amplitude: float     # N m
    peak_force: float               # N
    rms_force: float                # N
    crest_factor: float             # 1
    spectral_entropy: float         # 1, 0..1
    evidence: str
    end_time: float = math.nan      # s, simulated time at the end of the window (message stamp)
    strobes: int = 0                # strobes in the window


def classify(x: ArrayLike, force: ArrayLike, sample_period: float, strobe_x: ArrayLike,
             strobe_x_dot: ArrayLike, mesh_period: float, strobe_period: float,
             amplitude: float = math.nan, time_since_change: float = math.inf,
             chunk_stats: Sequence[ChunkStats] = (), end_time: float = math.nan,
             settings: AnalysisSettings = DEFAULT_SETTINGS) -> Verdict:
    """Classify one window.

    x: delta / b samples (empty if not published); force: N samples (may be empty);
    sample_period, mesh_period, strobe_period: s; strobe_x, strobe_x_dot: the
    Poincare series; time_since_change: s from the last amplitude change to the end
    of the window; chunk_stats: statistics of the chunks wholly inside the window
    (their impact counts and min/max deflection, taken on every step, are preferred
    over the samples). Data problems give an INSUFFICIENT_DATA verdict; only invalid
    scalar arguments raise AnalysisError.
    """
    dt = positive('sample_period', sample_period)
    t_mesh = positive('mesh_period', mesh_period)
    t_strobe = positive('strobe_period', strobe_period)
    if math.isnan(time_since_change):
        raise AnalysisError('time_since_change', time_since_change, 'must not be NaN')
    build = _Builder(amplitude, end_time)
    window = _window(build, {'x': x, 'force': force, 'strobe_x': strobe_x,
                             'strobe_x_dot': strobe_x_dot}, chunk_stats, dt, t_strobe)
    if isinstance(window, Verdict):
        return window
    xs, fs, px, pv = window
    settle = settings.settle_strobes * t_strobe
    build.force(fs, dt, chunk_stats, settings)
    if time_since_change < settle:
        return build.done(REGIME_TRANSIENT, 1.0,
                          f'{time_since_change:.4g} s since the amplitude change, settle time '
                          f'{settle:.4g} s ({settings.settle_strobes:g} strobe periods)')
    return _settled_verdict(build, xs, px, pv, dt, t_mesh, t_strobe, chunk_stats, settings)


def _window(build: _Builder, series: dict[str, ArrayLike], chunk_stats: Sequence[ChunkStats],
            dt: float, t_strobe: float) -> tuple[NDArray[np.float64], ...] | Verdict:
    """The window's x, force, strobe_x and strobe_x_dot as flat float64 arrays, or the
    insufficient-data verdict on why they cannot be classified."""
    arrays = {}
    for name, values in series.items():
        try:
            arrays[name] = np.asarray(values, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            return build.insufficient(f'{name} is not a numeric array')
    xs, fs, px, pv = arrays['x'], arrays['force'], arrays['strobe_x'], arrays['strobe_x_dot']
    build.strobes = px.size
    build.window = max(max(xs.size, fs.size) * dt, px.size * t_strobe)
    bad = [f'{name} has {np.count_nonzero(~np.isfinite(a))} non-finite of {a.size} samples'
           for name, a in arrays.items() if not np.all(np.isfinite(a))]
    stats_bad = [s for s in chunk_stats if not _stats_finite(s)]
    if bad or stats_bad:
        return build.insufficient('; '.join(bad + [f'{len(stats_bad)} chunk statistics are '
                                                   f'non-finite or negative'] * bool(stats_bad)))
    if px.size != pv.size:
        return build.insufficient(f'strobe_x has {px.size} samples but strobe_x_dot {pv.size}')
    if xs.size and fs.size and xs.size != fs.size:
        return build.insufficient(f'x has {xs.size} samples but force {fs.size}')
    return xs, fs, px, pv


def _settled_verdict(build: _Builder, xs: NDArray[np.float64], px: NDArray[np.float64],
                     pv: NDArray[np.float64], dt: float, t_mesh: float, t_strobe: float,
                     chunk_stats: Sequence[ChunkStats], settings: AnalysisSettings) -> Verdict:
    """The rules past the transient: the contact, then a period, then the chaos tests."""
    contact = _contact(xs, dt, t_mesh, chunk_stats, settings)
    if contact is None:
        return build.insufficient('no deflection samples and no impact counts: contact unknown')
    build.contact = contact
    build.note(f'contact {contact.name} (drive {contact.drive_side_rate:.3g}, back '
               f'{contact.back_side_rate:.3g} impacts/mesh cycle over {contact.mesh_cycles:.4g} '
               f'cycles, from {"per-step counts" if contact.source == "counts" else "samples"})')
    if contact.samples_per_impact < SPARSE_SAMPLES_PER_IMPACT:
        build.note(f'only {contact.samples_per_impact:.3g} samples per impact: sampled counts '
                   f'miss short separations, publish the per-step counts')

    period_result = None
    if px.size >= settings.period_min_repeats + 1:
        period_result = detect_period_detail(np.column_stack((px, pv)), settings.max_period,
                                             settings.period_relative_tolerance,
                                             settings.period_absolute_tolerance,
                                             settings.period_min_repeats)
        build.period = period_result.period

    # A periodic motion's largest exponent is not positive, and Rosenstein's fit on it
    # measures only noise: no exponent is estimated for the periodic verdicts.
    if contact.contact_type == CONTACT_NONE:
        sure = 0.99 if contact.source == 'counts' else 0.9
        build.note(NOT_ESTIMATED)
        return build.done(REGIME_NO_SEPARATION, sure, 'no separation: linear, periodic motion')
    if px.size < settings.min_strobes or period_result is None:
        return build.insufficient(f'{px.size} strobes, need {settings.min_strobes} for a verdict')
    if period_result.period:
        repeats = px.size // period_result.period
        build.note(f'period {period_result.period} strobes ({repeats} repeats, deviation '
                   f'{period_result.deviation:.2g} of tolerance)')
        build.note(NOT_ESTIMATED)
        return build.done(REGIME_PERIODIC_IMPACTS, min(0.99, max(0.5, 1.0 - 1.0 / repeats)),
                          'periodic with impacts')
    build.note(f'no period <= {settings.max_period} in {px.size} strobes (closest '
               f'{period_result.closest}, deviation {period_result.deviation:.3g} x tolerance)')
    return _aperiodic_verdict(build, xs, dt, px, t_strobe, settings)


def _aperiodic_verdict(build: _Builder, xs: NDArray[np.float64], dt: float,
                       px: NDArray[np.float64], t_strobe: float,
                       settings: AnalysisSettings) -> Verdict:
    """No period: the 0-1 test decides, the Lyapunov estimate supports it or breaks a tie."""
    build.lyapunov, source = _lyapunov(build, xs, dt, px, t_strobe, settings)
    if build.lyapunov is not None:
        est = build.lyapunov
        build.note(f'Lyapunov {est.exponent:.3g} 1/s (R^2 {est.fit_quality:.2f}, divergence '
                   f'growth {est.growth:.2f} nats, Rosenstein on {source})')
    if px.size < settings.zero_one_min_strobes:
        return build.insufficient(f'0-1 test needs {settings.zero_one_min_strobes} strobes')

    k = zero_one_test(px, c_count=settings.zero_one_c_count,
                      min_length=settings.zero_one_min_strobes, rng=settings.zero_one_seed).k
    build.k = k
    build.note(f'0-1 test K = {k:.3f} ({px.size} strobes)')
    diverging = build.lyapunov_diverging(settings)
    if k > settings.zero_one_chaotic_above:
        sure = {True: 0.95, None: 0.8, False: 0.65}[diverging]
        return build.done(REGIME_CHAOTIC, sure, 'chaotic' + _support(diverging, True))
    if k < settings.zero_one_regular_below:
        sure = {False: 0.9, None: 0.8, True: 0.6}[diverging]
        return build.done(REGIME_QUASI_PERIODIC, sure,
                          'regular without a period <= max_period' + _support(diverging, False))
    if diverging is None:
        middle = 0.5 * (settings.zero_one_regular_below + settings.zero_one_chaotic_above)
        return build.done(REGIME_CHAOTIC if k >= middle else REGIME_QUASI_PERIODIC, 0.4,
                          'K undecided and no Lyapunov estimate: the nearer threshold decides')
    return build.done(REGIME_CHAOTIC if diverging else REGIME_QUASI_PERIODIC, 0.55,
                      'K undecided: Lyapunov ' + ('positive decides' if diverging
                                                  else 'not positive decides'))


def _support(diverging: bool | None, chaotic: bool) -> str:
    if diverging is None:
        return ' (no Lyapunov estimate)'
    agrees = diverging == chaotic
    return ' (Lyapunov ' + ('agrees' if agrees else 'disagrees') + ')'


def _stats_finite(stats: ChunkStats) -> bool:
    numbers = (stats.duration, stats.drive_side_impacts, stats.back_side_impacts)
    return all(math.isfinite(v) and v >= 0 for v in numbers)


def _contact(xs: NDArray[np.float64], dt: float, t_mesh: float, chunk_stats: Sequence[ChunkStats],
             settings: AnalysisSettings) -> ContactSummary | None:
    duration = sum(s.duration for s in chunk_stats)
    if chunk_stats and duration > 0:
        lows = [s.min_deflection for s in chunk_stats]
        highs = [s.max_deflection for s in chunk_stats]
        extremes = all(math.isfinite(v) for v in lows + highs)
        b = settings.backlash
        return contact_from_counts(sum(int(s.drive_side_impacts) for s in chunk_stats),
                                   sum(int(s.back_side_impacts) for s in chunk_stats),
                                   duration, t_mesh, min(lows) / b if extremes else None,
                                   max(highs) / b if extremes else None)
    if xs.size >= 2:
        return contact_from_samples(xs, dt, t_mesh)
    return None


def _lyapunov(build: _Builder, xs: NDArray[np.float64], dt: float, px: NDArray[np.float64],
              t_strobe: float, settings: AnalysisSettings) -> tuple[LyapunovEstimate | None, str]:
    """The estimate and its source: from the deflection samples if they suffice, else from
    the strobe series. A source whose estimate fails (too short for its embedding, say) is
    noted in the evidence and the next one tried."""
    sources = (
        ('deflection samples', xs.size, lambda: flow_lyapunov(
            xs, dt, settings.lyapunov_dimension, max_points=settings.lyapunov_points)),
        ('strobes', px.size, lambda: rosenstein(
            px, t_strobe, settings.lyapunov_strobe_dimension, max_points=settings.lyapunov_points)),
    )
    for source, size, estimate in sources:
        if size < LYAPUNOV_MIN_SERIES:
            continue
        try:
            return estimate(), source
        except AnalysisError as error:
            build.note(f'no Lyapunov estimate from the {source}: {error}')
    return None, ''


class _Builder:
    """Collects the pieces of a Verdict while the rules run."""

    def __init__(self, amplitude: float, end_time: float) -> None:
        self.amplitude, self.end_time = float(amplitude), float(end_time)
        self.window, self.strobes, self.period, self.k = 0.0, 0, 0, math.nan
        self.contact: ContactSummary | None = None
        self.lyapunov: LyapunovEstimate | None = None
        self.peak = self.rms = self.crest = self.entropy = math.nan
        self.notes: list[str] = []

    def note(self, text: str) -> None:
        self.notes.append(text)

    def force(self, fs: NDArray[np.float64], dt: float, chunk_stats: Sequence[ChunkStats],
              settings: AnalysisSettings) -> None:
        """Peak and RMS from the per-step chunk statistics when all chunks carry them."""
        complete = bool(chunk_stats) and all(
            math.isfinite(s.peak_force) and math.isfinite(s.rms_force) for s in chunk_stats)
        span = sum(s.duration for s in chunk_stats)
        peak = rms = None
        if complete and span > 0:
            peak = max(s.peak_force for s in chunk_stats)
            rms = math.sqrt(sum(s.rms_force ** 2 * s.duration for s in chunk_stats) / span)
        if fs.size >= 8:
            sample_peak = float(np.max(np.abs(fs)))
            c = force_character(fs[-settings.spectrum_max_samples:], dt, settings.spectrum_segment,
                                peak=sample_peak if peak is None else max(peak, sample_peak),
                                rms=float(np.sqrt(np.mean(fs * fs))) if rms is None else rms)
            self.peak, self.rms, self.crest, self.entropy = (c.peak, c.rms, c.crest_factor,
                                                             c.spectral_entropy)
        elif peak is not None and rms is not None:
            self.peak, self.rms = peak, rms
            self.crest = peak / rms if rms > 0 else math.nan

    def lyapunov_diverging(self, settings: AnalysisSettings) -> bool | None:
        est = self.lyapunov
        if est is None or not math.isfinite(est.exponent):
            return None
        return bool(est.exponent > 0 and est.growth >= settings.lyapunov_min_growth
                    and est.fit_quality >= settings.lyapunov_min_fit_quality)

    def insufficient(self, reason: str) -> Verdict:
        self.note(reason)
        return self.done(REGIME_INSUFFICIENT_DATA, 0.0, 'insufficient data')

    def done(self, regime: int, confidence: float, conclusion: str) -> Verdict:
        contact = self.contact
        est = self.lyapunov
        evidence = '; '.join(self.notes + [f'=> {conclusion}'])
        return Verdict(
            regime=regime, regime_name=REGIME_NAMES[regime], period=self.period,
            contact_type=contact.contact_type if contact else CONTACT_NONE,
            contact_name=CONTACT_NAMES[contact.contact_type] if contact else 'unknown',
            drive_side_impacts_per_mesh_cycle=contact.drive_side_rate if contact else math.nan,
            back_side_impacts_per_mesh_cycle=contact.back_side_rate if contact else math.nan,
            lyapunov_exponent=est.exponent if est else math.nan,
            lyapunov_fit_quality=est.fit_quality if est else math.nan,
            zero_one_k=self.k, confidence=float(confidence), window_length=self.window,
            ultrasonic_amplitude=self.amplitude, peak_force=self.peak, rms_force=self.rms,
            crest_factor=self.crest, spectral_entropy=self.entropy, evidence=evidence,
            end_time=self.end_time, strobes=self.strobes)
