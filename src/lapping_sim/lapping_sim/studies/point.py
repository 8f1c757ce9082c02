"""One study point, as cheap as its evidence allows, and a row of them continuing the state.

A point first settles, then integrates quick windows of QUICK_STROBES strobes
with the tangent dynamics on and no samples kept. The counts, the Poincare
period and the tangent Lyapunov exponent of a quick window decide most points:

  counts          no separation (the counts and deflection extremes taken on every
                  step) and a negative tangent exponent: linear, periodic motion;
  period+tangent  impacts, a period <= max_period in the strobes and a negative
                  tangent exponent: periodic impacts;
  tangent         no period and a tangent exponent whose growth over the window is
                  at least CHAOS_GROWTH nats: chaotic.

A point still undecided after QUICK_WINDOWS windows (near a bifurcation, a slow
transient, a torus) gets the full analysis: the analyser's algorithm on samples
at the rig node's publish rate over `window` seconds, exactly as the sweep did it
before. The table says which evidence decided and how much time was simulated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
import math
from typing import Any

import numpy as np

from lapping_sim.analysis.classify import (
    REGIME_CHAOTIC,
    REGIME_NAMES,
    REGIME_NO_SEPARATION,
    REGIME_PERIODIC_IMPACTS,
)
from lapping_sim.analysis.contact import CONTACT_NAMES, CONTACT_NONE, contact_from_counts
from lapping_sim.analysis.period import detect_period_detail
from lapping_sim.analysis.settings import AnalysisSettings
from lapping_sim.analysis.stream import Analyser, chunks_from_rig
from lapping_sim.core.params import DEFAULT_PUBLISH_SAMPLE_RATE, RigParameters
from lapping_sim.core.rig import LappingRig

QUICK_STROBES = 128      # strobes per quick window: 8 repeats of the longest period sought (16)
QUICK_WINDOWS = 4        # quick windows tried before the full analysis (0.78 s on paper-regimes)
CHAOS_GROWTH = 25.0      # nats of tangent growth in one quick window: exponential divergence
                         # (a torus's finite-time growth stays within a few nats)
CHUNK_SECONDS = 0.01     # s, chunks of the full analysis: what the rig node publishes
DIAGRAM_STROBES = 200    # last strobes kept per point for the bifurcation diagram

# Columns of a point, in table order (the table adds x_index, y_index, x, y and direction).
POINT_COLUMNS = ('regime', 'regime_code', 'period', 'contact', 'drive_impacts_per_mesh_cycle',
                 'back_impacts_per_mesh_cycle', 'tangent_lyapunov', 'data_lyapunov',
                 'zero_one_k', 'peak_force', 'rms_force', 'min_x', 'max_x', 'evidence',
                 'simulated_seconds')


@dataclass(frozen=True)
class Point:
    """The verdict on one point. Forces in N, exponents in 1/s, x = delta / b."""

    regime_code: int
    period: int                   # strobes, 0 if none found
    contact: str
    drive_impacts_per_mesh_cycle: float
    back_impacts_per_mesh_cycle: float
    tangent_lyapunov: float
    data_lyapunov: float          # NaN unless the full analysis ran
    zero_one_k: float             # NaN unless the 0-1 test ran
    peak_force: float
    rms_force: float
    min_x: float
    max_x: float
    evidence: str                 # counts, period+tangent, tangent, or analyser: <conclusion>
    simulated_seconds: float      # settle and every window integrated for this point
    strobe_x: np.ndarray = field(repr=False, compare=False, default_factory=lambda: np.zeros(0))

    @property
    def regime(self) -> str:
        return REGIME_NAMES[self.regime_code]

    def columns(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in POINT_COLUMNS}


@dataclass
class _Window:
    """Per-step statistics summed over the chunks of one window."""

    steps: int = 0
    growth: float = 0.0
    drive: int = 0
    back: int = 0
    peak: float = 0.0
    squares: float = 0.0
    low: float = math.inf
    high: float = -math.inf
    strobes: list = field(default_factory=list)

    def add(self, chunk: Any) -> None:
        self.steps += chunk.steps
        self.growth += chunk.lyapunov_exponent * chunk.steps
        self.drive += chunk.drive_side_impacts
        self.back += chunk.back_side_impacts
        self.peak = max(self.peak, chunk.peak_force)
        self.squares += chunk.rms_force ** 2 * chunk.steps
        self.low = min(self.low, chunk.min_deflection)
        self.high = max(self.high, chunk.max_deflection)
        self.strobes.append((chunk.strobe_x, chunk.strobe_x_dot))

    def tangent(self) -> float:
        return self.growth / self.steps if self.steps else math.nan

    def rms(self) -> float:
        return math.sqrt(self.squares / self.steps) if self.steps else math.nan

    def strobe_series(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.concatenate([s[0] for s in self.strobes]),
                np.concatenate([s[1] for s in self.strobes]))


def settings_for(params: RigParameters, rig: LappingRig, window: float) -> AnalysisSettings:
    """The analyser's settings for this rig and a window of `window` seconds."""
    return AnalysisSettings(backlash=params.backlash, window_strobes=max(
        1100, math.ceil(window / rig.derived.strobe_period)))


def evaluate(rig: LappingRig, settle: float, window: float,
             quick_windows: int = QUICK_WINDOWS) -> Point:
    """Classify the motion of `rig` from where it is (its state carried over), settling first.

    quick_windows=0 goes straight to the full analysis: the sweep's point before the
    quick evidence existed (the benchmark's reference)."""
    params = rig.params
    settings = settings_for(params, rig, window)
    settle_steps = rig.steps_for(settle)
    rig.advance(settle_steps)
    simulated = settle_steps
    steps = rig.steps_for(QUICK_STROBES * rig.derived.strobe_period)
    for _ in range(quick_windows):
        quick = _Window()
        quick.add(rig.advance(steps, decimation=steps, lyapunov=True))
        simulated += quick.steps
        point = _decide(rig, quick, settings, simulated * rig.grid.step_seconds)
        if point is not None:
            return point
    return _full_analysis(rig, settings, window, simulated)


def _decide(rig: LappingRig, w: _Window, settings: AnalysisSettings,
            simulated: float) -> Point | None:
    """The quick verdict, or None when the quick evidence does not decide."""
    tangent = w.tangent()
    px, pv = w.strobe_series()
    if not (math.isfinite(tangent) and math.isfinite(w.low) and math.isfinite(w.high)
            and np.all(np.isfinite(px)) and np.all(np.isfinite(pv))):
        return None   # the kernel stopped (non-finite state): the analyser reports it
    seconds = w.steps * rig.grid.step_seconds
    b = rig.params.backlash
    mesh_period = 1 / rig.params.mesh_frequency
    contact = contact_from_counts(w.drive, w.back, seconds, mesh_period, w.low / b, w.high / b)
    found = detect_period_detail(np.column_stack((px, pv)), settings.max_period,
                                 settings.period_relative_tolerance,
                                 settings.period_absolute_tolerance, settings.period_min_repeats)
    if tangent < 0 and contact.contact_type == CONTACT_NONE:
        regime, evidence = REGIME_NO_SEPARATION, 'counts'
    elif tangent < 0 and found.period:
        regime, evidence = REGIME_PERIODIC_IMPACTS, 'period+tangent'
    elif not found.period and tangent * seconds >= CHAOS_GROWTH:
        regime, evidence = REGIME_CHAOTIC, 'tangent'
    else:
        return None
    return Point(regime, found.period, contact.name, contact.drive_side_rate,
                 contact.back_side_rate, tangent, math.nan, math.nan, w.peak, w.rms(),
                 w.low / b, w.high / b, evidence, simulated, px[-DIAGRAM_STROBES:].copy())


def _full_analysis(rig: LappingRig, settings: AnalysisSettings, window: float,
                   simulated_steps: int) -> Point:
    """The analyser's verdict on `window` seconds of samples at the rig node's publish rate."""
    params = rig.params
    decimation = rig.decimation_for(DEFAULT_PUBLISH_SAMPLE_RATE)
    chunk_steps = rig.steps_for(CHUNK_SECONDS)
    analyser = Analyser(1 / params.mesh_frequency, settings)
    w = _Window()
    for sequence in range(max(1, round(window / CHUNK_SECONDS))):
        chunk = rig.advance(chunk_steps, decimation=decimation, lyapunov=True)
        analyser.add(*chunks_from_rig(chunk, sequence + 1, decimation * rig.grid.step_seconds,
                                      rig.derived.strobe_period))
        w.add(chunk)
    verdict = analyser.classify()
    conclusion = verdict.evidence.rpartition('=> ')[2]
    b = params.backlash
    return Point(verdict.regime, verdict.period, CONTACT_NAMES.get(verdict.contact_type, 'unknown'),
                 verdict.drive_side_impacts_per_mesh_cycle,
                 verdict.back_side_impacts_per_mesh_cycle,
                 w.tangent(), verdict.lyapunov_exponent, verdict.zero_one_k, verdict.peak_force,
                 verdict.rms_force, w.low / b, w.high / b, f'analyser: {conclusion}',
                 (simulated_steps + w.steps) * rig.grid.step_seconds,
                 w.strobe_series()[0][-DIAGRAM_STROBES:].copy())


def continue_row(base: RigParameters, x_name: str, x_values: list[Any], settle: float,
                 window: float, on_point: Callable[[int], None] | None = None) -> list[Point]:
    """Points at x_values in the given order, each starting from the state the last one left.

    base holds every other parameter (the row's y included). The amplitude changes
    on the running rig, as on the real one; any other parameter rebuilds the rig at
    the same physical state (LappingRig.rebuilt).
    """
    rig: LappingRig | None = None
    points = []
    for i, value in enumerate(x_values):
        params = base.replace(**{x_name: value})
        if rig is None or not all(math.isfinite(v) for v in rig.state()):
            rig = LappingRig(params)   # the start, or after a point whose integration failed
        elif x_name == 'ultrasonic_amplitude':
            rig.amplitude = params.ultrasonic_amplitude
        else:
            rig = rig.rebuilt(params)
        points.append(evaluate(rig, settle, window))
        if on_point is not None:
            on_point(i + 1)
    return points
