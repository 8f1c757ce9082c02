"""AmplitudeSearch: the largest ultrasonic amplitude T_a whose motion is still periodic with
impacts.

The operating point sought is the one the paper's section 3 recommends: the
largest T_a that keeps the motion periodic with impacts, just below the onset
of chaos. The search is a state machine fed one regime verdict at a time
(codes of lapping_msgs/RegimeClassification); it never talks to a rig itself.

  scan     upward from start_amplitude in coarse_step, up to max_amplitude,
           while the verdicts are NO_SEPARATION or PERIODIC_IMPACTS;
  descend  only if the very first verdicts are already beyond the onset: downward
           in coarse_step until one is not (or T_a = 0 is reached);
  bisect   between the highest non-chaotic amplitude below the first chaotic one
           and that chaotic one, until the bracket is at most tolerance wide;
  confirm  result = the largest PERIODIC_IMPACTS amplitude below the bracket's top
           (minus margin, if margin > 0); with no chaos up to max_amplitude, the
           largest PERIODIC_IMPACTS amplitude seen. If that is not where the rig
           already is (the last probe was beyond the onset, or margin > 0), it is
           probed once more: near the onset a chaotic attractor may coexist with the
           periodic one (the sweep's two directions differ there), and coming back
           down from chaos the rig may stay on it: then the probe walks down by
           tolerance, at most coarse_step below, until the motion is periodic again;
  done     settled_regime is the regime at the result as the rig ended up;
           verified is True if that is PERIODIC_IMPACTS. result is None if no
           amplitude gave periodic impacts.

"Beyond the onset" is CHAOTIC or QUASI_PERIODIC, or a probe that stayed
INSUFFICIENT_DATA / TRANSIENT for max_unsettled verdicts (motion that cannot be
shown periodic is not taken as periodic). INSUFFICIENT_DATA and TRANSIENT
otherwise only mean "more data at this amplitude".

Amplitudes are N m. Scan amplitudes are start + k coarse_step (not accumulated)
and every probe is rounded to 1e-12 N m, so the same settings always give the
same probe sequence, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
import math
from typing import Any

from lapping_sim.analysis.classify import (
    REGIME_CHAOTIC,
    REGIME_INSUFFICIENT_DATA,
    REGIME_NAMES,
    REGIME_NO_SEPARATION,
    REGIME_PERIODIC_IMPACTS,
    REGIME_QUASI_PERIODIC,
    REGIME_TRANSIENT,
)
from lapping_sim.core.errors import ParameterError

# Descriptions (with units) of the SearchSettings fields, for node parameters and --help.
SETTING_HELP = {
    'start_amplitude': 'first T_a probed [N m]',
    'coarse_step': 'step of the upward scan [N m]',
    'max_amplitude': 'upper bound of the scan; must not exceed the simulator\'s [N m]',
    'tolerance': 'bisection stops when the bracket of the onset is this narrow [N m]',
    'margin': 'subtracted from the largest periodic-impact amplitude found [N m]; near the '
              'onset a chaotic attractor may coexist with the periodic orbit (paper-regimes, '
              '11.5 N m: reached by a jump from 10 N m, the motion stays chaotic)',
    'max_unsettled': 'verdicts at one T_a without a settled one before it counts as not '
                     'periodic',
}

# The SearchSettings fields' ranges as the controller node enforces them:
# (low, high, low bound exclusive).
SEARCH_RANGES = {'start_amplitude': (0.0, 1e5, False), 'coarse_step': (0.0, 1e5, True),
                 'max_amplitude': (0.0, 1e5, False), 'tolerance': (0.0, 1e5, True),
                 'margin': (0.0, 1e5, False), 'max_unsettled': (1, 1000, False)}

UNSETTLED = frozenset({REGIME_INSUFFICIENT_DATA, REGIME_TRANSIENT})
BEYOND_ONSET = frozenset({REGIME_CHAOTIC, REGIME_QUASI_PERIODIC})
BELOW_ONSET = frozenset({REGIME_NO_SEPARATION, REGIME_PERIODIC_IMPACTS})


@dataclass(frozen=True)
class SearchSettings:
    """Defaults are engineering choices, not values from the literature (see each comment)."""

    start_amplitude: float = 0.0  # N m: start with the ultrasound off, as a rig is switched on
    coarse_step: float = 1.0      # N m: a few per cent of the command range; one probe per step
    max_amplitude: float = 30.0   # N m: the simulator's default max_amplitude (command clamp)
    tolerance: float = 0.1        # N m: bracket width at which bisection stops (4 halvings of 1)
    margin: float = 0.0           # N m: subtracted from the result; 0 keeps the amplitude seen
                                  # periodic (on the search's path: see SETTING_HELP['margin'])
    max_unsettled: int = 8        # verdicts at one probe without a settled one (4 s at 0.5 s
                                  # refreshes, over twice what a chaotic verdict needs)

    def __post_init__(self) -> None:
        for name in ('start_amplitude', 'coarse_step', 'max_amplitude', 'tolerance', 'margin'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value >= 0):
                raise ParameterError(name, value, 'must be a finite number >= 0 N m')
        for name in ('coarse_step', 'tolerance'):
            if getattr(self, name) <= 0:
                raise ParameterError(name, getattr(self, name), 'must be > 0 N m')
        if self.start_amplitude > self.max_amplitude:
            raise ParameterError('start_amplitude', self.start_amplitude,
                                 f'above max_amplitude = {self.max_amplitude!r} N m')
        if isinstance(self.max_unsettled, bool) or not isinstance(self.max_unsettled, int) \
                or self.max_unsettled < 1:
            raise ParameterError('max_unsettled', self.max_unsettled, 'must be an integer >= 1')

    def replace(self, **changes: Any) -> SearchSettings:
        return replace(self, **changes)

    @classmethod
    def from_parameters(cls, values: dict[str, Any]) -> SearchSettings:
        """From ROS parameter values: an integer given for an N m setting (-p tolerance:=1) is
        taken as that float."""
        floats = {f.name for f in fields(cls) if isinstance(f.default, float)}
        settings: dict[str, Any] = {k: float(v) if k in floats and type(v) is int else v
                                    for k, v in values.items()}
        return cls(**settings)


@dataclass(frozen=True)
class Probe:
    """One amplitude tried: the verdict that decided it and how many verdicts it took."""

    amplitude: float   # N m
    regime: int        # the deciding regime code (an UNSETTLED one if max_unsettled ran out)
    verdicts: int      # verdicts observed at this amplitude, the deciding one included
    phase: str         # 'scan', 'descend', 'bisect' or 'confirm'

    @property
    def regime_name(self) -> str:
        name = REGIME_NAMES.get(self.regime, f'regime {self.regime}')
        return name if self.regime not in UNSETTLED else f'undecided ({name})'

    @property
    def beyond_onset(self) -> bool:
        return self.regime not in BELOW_ONSET

    def __str__(self) -> str:
        return (f'T_a = {self.amplitude:g} N m: {self.regime_name} ({self.phase}, '
                f'{self.verdicts} verdict{"s" * (self.verdicts != 1)})')


def _tidy(amplitude: float) -> float:
    return round(amplitude, 12) + 0.0   # + 0.0: no -0.0


@dataclass
class AmplitudeSearch:
    """The state machine: probe `current`, `observe` its verdicts, until `done`."""

    settings: SearchSettings = field(default_factory=SearchSettings)

    def __post_init__(self) -> None:
        self.history: list[Probe] = []
        self.phase = 'scan'
        self.current: float | None = _tidy(self.settings.start_amplitude)
        self.lower: float | None = None     # highest amplitude below the onset under `upper`
        self.upper: float = math.inf        # lowest amplitude found beyond the onset
        self.result: float | None = None    # N m, from confirm on (None: no periodic impacts)
        self.settled_regime: int | None = None  # regime code at result, once done
        self.reason = ''                    # why the search ended
        self._scan_index = 0
        self._unsettled = 0

    @property
    def done(self) -> bool:
        return self.phase == 'done'

    @property
    def verified(self) -> bool:
        """Done, and the rig moves periodically with impacts at the result."""
        return self.done and self.settled_regime == REGIME_PERIODIC_IMPACTS

    @property
    def best(self) -> Probe | None:
        """The largest PERIODIC_IMPACTS probe below `upper`, if any."""
        periodic = [p for p in self.history
                    if p.regime == REGIME_PERIODIC_IMPACTS and p.amplitude < self.upper]
        return max(periodic, key=lambda p: p.amplitude, default=None)

    def observe(self, regime: int) -> None:
        """Take one verdict (a REGIME_* code) on the motion at `current`."""
        if self.done:
            raise RuntimeError('the search is done; it takes no more verdicts')
        if regime not in REGIME_NAMES:
            raise ValueError(f'unknown regime code {regime!r}')
        self._unsettled += 1
        if regime in UNSETTLED and self._unsettled < self.settings.max_unsettled:
            return
        assert self.current is not None   # not done: an amplitude is being probed
        probe = Probe(self.current, regime, self._unsettled, self.phase)
        self.history.append(probe)
        self._unsettled = 0
        getattr(self, '_after_' + self.phase)(probe)

    def _after_scan(self, probe: Probe) -> None:
        s = self.settings
        if probe.beyond_onset:
            below = [p.amplitude for p in self.history if not p.beyond_onset]
            self.upper = probe.amplitude
            if below:
                self._bisect_from(max(below))
            else:
                self.phase = 'descend'
                self._descend_from(probe.amplitude)
            return
        self._scan_index += 1
        following = _tidy(s.start_amplitude + self._scan_index * s.coarse_step)
        if following <= s.max_amplitude:
            self.current = following
        elif probe.amplitude < s.max_amplitude:
            self.current = _tidy(s.max_amplitude)
        else:
            self._finish(f'no chaos up to max_amplitude = {s.max_amplitude:g} N m')

    def _after_descend(self, probe: Probe) -> None:
        if probe.beyond_onset:
            self.upper = probe.amplitude
            self._descend_from(probe.amplitude)
        else:
            self._bisect_from(probe.amplitude)

    def _descend_from(self, amplitude: float) -> None:
        if amplitude <= 0.0:
            self._finish('beyond the onset of chaos already at T_a = 0')
        else:
            self.current = _tidy(max(0.0, amplitude - self.settings.coarse_step))

    def _after_bisect(self, probe: Probe) -> None:
        if probe.beyond_onset:
            self.upper = probe.amplitude
        else:
            self.lower = probe.amplitude
        assert self.lower is not None   # bisecting: the confirmed periodic amplitude below
        self._bisect_from(self.lower)

    def _bisect_from(self, lower: float) -> None:
        self.lower, self.phase = lower, 'bisect'
        if self.upper - self.lower <= self.settings.tolerance * (1 + 1e-9):
            self._finish(f'onset of chaos between {self.lower:g} and {self.upper:g} N m')
        else:
            self.current = _tidy(0.5 * (self.lower + self.upper))

    def _finish(self, reason: str) -> None:
        self.reason, best, last = reason, self.best, self.history[-1]
        if best is None:
            self.reason += '; no amplitude gave periodic impacts'
            self.phase, self.current = 'done', None
            return
        self.result = _tidy(max(0.0, best.amplitude - self.settings.margin))
        if last.amplitude == self.result and last.regime == REGIME_PERIODIC_IMPACTS:
            self.phase, self.current, self.settled_regime = 'done', None, last.regime
        else:
            self.phase, self.current = 'confirm', self.result

    def _after_confirm(self, probe: Probe) -> None:
        s = self.settings
        if probe.regime == REGIME_PERIODIC_IMPACTS:
            self.phase, self.current, self.settled_regime = 'done', None, probe.regime
            self.result = probe.amplitude
            return
        confirms = [p for p in self.history if p.phase == 'confirm']
        if len(confirms) == 1:
            self.reason += (f'; but {probe.regime_name} when the rig came back to '
                            f'{probe.amplitude:g} N m')
        # still on a coexisting chaotic attractor: walk down by tolerance, at most a
        # coarse step below the first confirm, until the rig is periodic again
        following = _tidy(confirms[0].amplitude - len(confirms) * s.tolerance)
        if following >= 0.0 and confirms[0].amplitude - following <= s.coarse_step * (1 + 1e-9):
            self.current = following
            return
        self.phase, self.current, self.settled_regime = 'done', None, probe.regime
        self.result = probe.amplitude
        self.reason += f'; still {probe.regime_name} at {probe.amplitude:g} N m'

