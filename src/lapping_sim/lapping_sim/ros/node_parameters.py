"""Parameter tables of the analyser, the recorder, the scenario player and the controller
(specs of lapping_sim.ros.parameters; the simulator's are in sim_params; the controller's
entries are data in lapping_sim.control.parameters). Adding a parameter is one entry here; the node reads it
as node.p[name]. All of these are read at start (read-only): the objects built from them
(the Analyser, the bag writer, the schedule) are built once.
"""

from __future__ import annotations

from typing import Any

from lapping_sim.analysis.errors import AnalysisError
from lapping_sim.analysis.settings import REFRESH_PERIOD, AnalysisSettings
from lapping_sim.bag.writer import COMPRESSIONS
from lapping_sim.control.parameters import NODE_PARAMETERS, SEARCH_PARAMETERS
from lapping_sim.control.scenario import DEFAULT_SCENARIO
from lapping_sim.control.search import SearchSettings
from lapping_sim.core.errors import ParameterError
from lapping_sim.core.presets import DEFAULT_PRESET, load_preset, preset_names
from lapping_sim.ros.parameters import Spec
from lapping_sim.ros.watch import DATA_TOPICS, EXPECTED_TYPES

_D = AnalysisSettings()
BIG = 2 ** 31 - 1


def _setting(name: str, description: str, unit: str = '', low: Any = 1, high: Any = BIG,
             **bounds: Any) -> Spec:
    return Spec(name, getattr(_D, name), description, unit, low, high, read_only=True, **bounds)


ANALYSIS = (
    _setting('window_strobes', 'strobes kept in the sliding window', 'strobes', 1, 10 ** 6),
    _setting('min_strobes', 'strobes before any settled verdict', 'strobes', 1, 10 ** 6),
    _setting('settle_strobes', 'strobe periods after an amplitude change treated as transient',
             'strobe periods', 0.0, 1e6),
    _setting('max_samples', 'samples kept per series (memory bound: 8 bytes each)', 'samples',
             1, 1 << 26),
    _setting('max_period', 'longest period looked for', 'strobes', 1, 1000),
    _setting('period_relative_tolerance', "repeat tolerance, of the attractor's range", '1',
             0.0, 1.0),
    _setting('period_absolute_tolerance', 'repeat tolerance in x and x\' (units of b)', '1',
             0.0, 1.0),
    _setting('period_min_repeats', 'repetitions seen before a period counts', '1', 1, 1000),
    _setting('zero_one_min_strobes', 'strobes the 0-1 test needs', 'strobes', 1, 10 ** 6),
    _setting('zero_one_c_count', 'random values of c in the 0-1 test', '1', 1, 10 ** 5),
    _setting('zero_one_regular_below', 'K below it: regular (<= zero_one_chaotic_above)', '1',
             0.0, 1.0, low_open=True, high_open=True),
    _setting('zero_one_chaotic_above', 'K above it: chaotic (>= zero_one_regular_below)', '1',
             0.0, 1.0, low_open=True, high_open=True),
    _setting('zero_one_seed', 'seed of the 0-1 test\'s c values (reproducible verdicts)', '1',
             0, BIG),
    _setting('lyapunov_dimension', 'embedding dimension of the deflection samples', '1', 1, 50),
    _setting('lyapunov_strobe_dimension', 'embedding dimension when only strobes are there',
             '1', 1, 50),
    _setting('lyapunov_points', 'embedded points used (the most recent)', 'points', 1, 10 ** 6),
    _setting('lyapunov_min_growth', 'divergence below it is not exponential', 'nats', 0.0, 1e3),
    _setting('lyapunov_min_fit_quality', "R^2 for the exponent's sign to count", '1', 0.0, 1.0),
    _setting('spectrum_segment', 'samples per Welch segment of the force spectrum', 'samples',
             1, 1 << 24),
    _setting('spectrum_max_samples', 'most recent samples used for the spectrum', 'samples',
             1, 1 << 26),
)


def analyser_specs(overrides: dict[str, Any]) -> tuple[Spec, ...]:
    """The analyser's table; mesh_frequency and backlash default to the preset's."""
    preset = Spec('preset', DEFAULT_PRESET, 'rig preset whose mesh_frequency and backlash are '
                  'the defaults', choices=preset_names(), read_only=True)
    rig = load_preset(preset.check(overrides['preset'].value if 'preset' in overrides
                                   else DEFAULT_PRESET, {}))
    return (
        preset,
        Spec('mesh_frequency', rig.mesh_frequency, 'f_e of the rig analysed: the TE period',
             'Hz', 0.0, 1e6, low_open=True, read_only=True),
        Spec('backlash', rig.backlash, 'b of the rig analysed: x = deflection / b', 'm', 0.0, 0.1,
             low_open=True, read_only=True),
        Spec('refresh_period', REFRESH_PERIOD, 'simulated time between verdicts', 's', 0.0, 60.0,
             low_open=True, read_only=True),
        *ANALYSIS,
        Spec('stale_timeout', 2.0, 'steady-clock silence of an input topic after which '
             '/diagnostics says WARN and an insufficient-data verdict replaces the latched one '
             '(0: never)', 's', 0.0, 3600.0, read_only=True),
        Spec('diagnostics_period', 1.0, 'steady-clock period of the /diagnostics report', 's',
             0.05, 60.0, read_only=True),
        Spec('classify_delay', 0.0, 'test-only: a sleep added to every classification in the '
             'worker thread, standing in for a slow machine; keep 0', 's', 0.0, 60.0,
             read_only=True),
    )


def check_analysis(values: dict[str, Any], changed: set[str]) -> None:
    """The settings' own cross-checks (thresholds in order, a window that holds the tests)."""
    try:
        analysis_settings(values)
    except AnalysisError as error:
        name = error.name if error.name in values else next(iter(changed), 'window_strobes')
        raise ParameterError(name, values.get(name), error.reason) from None


def analysis_settings(values: dict[str, Any]) -> AnalysisSettings:
    return AnalysisSettings().replace(backlash=values['backlash'], **{
        s.name: values[s.name] for s in ANALYSIS})


RECORDER = (
    Spec('topics', list(EXPECTED_TYPES), 'topics to record (on the rig\'s own topics only '
         'publishers of the rig\'s type are recorded)', read_only=True),
    Spec('output', '', 'bag directory, must not exist (empty: rosbag2_<date>-<time>)',
         read_only=True),
    Spec('max_bag_size', 0, 'split at this many bytes per file (0: never)', 'B', 0, 2 ** 62,
         read_only=True),
    Spec('max_bag_duration', 0.0, 'split at this many seconds per file (0: never)', 's', 0.0,
         1e9, read_only=True),
    Spec('compression', 'zstd', 'MCAP chunk compression', choices=tuple(COMPRESSIONS),
         read_only=True),
    Spec('flush_period', 1.0, 'wall time between chunk writes: a SIGKILL loses at most this '
         'much', 's', 0.0, 3600.0, low_open=True, read_only=True),
    Spec('stale_timeout', 2.0, 'steady-clock silence of an expected topic before its '
         '/diagnostics status says WARN (0: never)', 's', 0.0, 3600.0, read_only=True),
    Spec('expected_topics', list(DATA_TOPICS), 'topics that must not go silent for longer '
         'than stale_timeout', read_only=True),
)

SCENARIO_PLAYER = (
    Spec('schedule', str(DEFAULT_SCENARIO), 'amplitude schedule YAML: steps of {amplitude: '
         'N m, duration: s}', read_only=True),
    Spec('step_duration', 0.0, 'overrides every step\'s duration (0: keep the schedule\'s)',
         's', 0.0, 1e6, read_only=True),
    Spec('republish_period', 1.0, 'wall time between repeats of the command in force (keeps '
         'a command_timeout dead-man switch armed)', 's', 0.0, 3600.0, low_open=True,
         read_only=True),
    Spec('exit_when_done', True, 'exit (status 0) once the schedule has run out'),
)

CONTROLLER = tuple(Spec(**entry) for entry in NODE_PARAMETERS + SEARCH_PARAMETERS)


def check_search(values: dict[str, Any], changed: set[str]) -> None:
    """The search's own cross-checks (start_amplitude <= max_amplitude)."""
    SearchSettings.from_parameters({s['name']: values[s['name']] for s in SEARCH_PARAMETERS})
