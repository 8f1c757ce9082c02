"""Every node's parameter table (specs of lapping_sim.ros.parameters), each node's check of
its whole configuration, and the reference's tables generated from them:
`python -m lapping_sim.ros.node_parameters` prints the tables (tests/params checks that
docs/reference.md holds exactly this text).

Adding a parameter is one entry here; the node reads it as node.p[name].

The simulator has two kinds:

* node parameters (SIMULATOR): timing, publishing, command limits, start-up;
* rig parameters, one per field of the core's RigParameters, with the core's unit,
  description and range. Their defaults come from the preset named by the read-only
  parameter ``preset``; ``-p name:=value`` or ``--params-file FILE`` win over it.

check_simulator() is its whole-configuration check, the same at start and at run time: the
core builds the rig (a degenerate one is refused: core.params.check_runnable), the
published sample rate must not exceed the integration rate, and one chunk must stay
within MAX_CHUNK_STEPS, so that no callback runs long.

The analyser's, recorder's and scenario player's parameters, and the controller's search
settings, are read at start (read-only): the objects built from them (the Analyser, the bag
writer, the schedule, the search) are built once.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any

from lapping_sim.analysis.errors import AnalysisError
from lapping_sim.analysis.settings import REFRESH_PERIOD, AnalysisSettings
from lapping_sim.bag.writer import COMPRESSIONS
from lapping_sim.control.scenario import DEFAULT_SCENARIO
from lapping_sim.control.search import SEARCH_RANGES, SETTING_HELP, SearchSettings
from lapping_sim.core.errors import ParameterError
from lapping_sim.core.params import (
    DEFAULT_PUBLISH_SAMPLE_RATE,
    RigParameters,
    derive,
    parameter_names,
)
from lapping_sim.core.presets import DEFAULT_PRESET, load_preset, preset_names
from lapping_sim.core.rig import step_grid
from lapping_sim.ros.parameters import Spec, markdown_table
from lapping_sim.ros.topics import RIG_DATA_TOPICS, RIG_TOPIC_TYPES

# -- simulator -----------------------------------------------------------------------------

DEFAULT_SAMPLE_RATE = DEFAULT_PUBLISH_SAMPLE_RATE
MAX_CHUNK_STEPS = 5_000_000   # integration steps in one chunk: about 0.1 s of one callback
MAX_STEP_CHUNKS = 10_000      # chunks one /lapping/step request may ask for (100 s at 10 ms)

PRESET = Spec('preset', DEFAULT_PRESET, 'shipped preset giving the defaults of the rig '
              'parameters; explicit overrides win', choices=preset_names(), read_only=True)
SIMULATOR = (
    PRESET,
    Spec('chunk_period', 0.01, 'wall-clock period of the integration timer', 's', 1e-3, 1.0,
         also=f'refused where one chunk would exceed {MAX_CHUNK_STEPS:,} integration steps'),
    Spec('real_time_factor', 1.0, 'simulated seconds per wall second; one chunk is '
         'real_time_factor x chunk_period of simulated time', '1', 1e-4, 1000.0,
         also=f'refused where one chunk would exceed {MAX_CHUNK_STEPS:,} integration steps'),
    Spec('publish_sample_rate', DEFAULT_SAMPLE_RATE, 'rate of the published samples in '
         'simulated time, rounded to a whole number of integration steps; statistics use '
         'every step. The default resolves the 21 kHz ultrasonic motion (about 5 samples per '
         'cycle); below 2 f_a it aliases. The exact integrator steps at least this often; RK4 '
         'keeps its own step', 'Hz', 1.0, 1e7,
         also='with integrator rk4, refused above its integration rate 1/step (3.0e6 Hz on '
              'paper-regimes)'),
    Spec('max_amplitude', 30.0, 'commands on lapping/ultrasonic_amplitude above it are clamped '
         'to it; the upper bound of ultrasonic_amplitude', 'N m', 0.0, 1e5, read_only=True),
    Spec('command_timeout', 0.0, 'dead-man switch on the steady clock: with no command for '
         'this long, T_a ramps to 0 (0 = off)', 's', 0.0, 3600.0),
    Spec('timeout_ramp_time', 1.0, 'wall time of the ramp to 0 after a command timeout '
         '(0 = at once)', 's', 0.0, 60.0),
    Spec('integrate_ahead', True, 'integrate the next chunk in a worker thread while this one '
         'is published; it is used only if nothing it depends on changed meanwhile (T_a, a '
         'parameter, a reset), else integrated again: the data are the same either way'),
    Spec('lockstep', False, 'advance only through the step service: identical data every run'),
    Spec('frame_id', 'mesh', 'header.frame_id of the data topics', read_only=True),
    Spec('diagnostics_period', 1.0, 'wall-clock period of /diagnostics', 's', 0.1, 60.0,
         read_only=True),
    Spec('wait_for_subscribers', 0, 'subscriptions each data topic must have before the rig '
         'starts: matched on the publisher side, then the first chunk acknowledged by every '
         'one of them, so that each receives sequence 1 (0 = start at once)', '1', 0, 100,
         read_only=True),
    Spec('wait_timeout', 60.0, 'wall time after which a rig waiting for subscribers starts '
         'anyway and says which topics lack them (0 = wait for ever)', 's', 0.0, 3600.0,
         read_only=True),
)
SIMULATOR_NAMES = tuple(s.name for s in SIMULATOR)
_RIG_FIELDS = {f.name: f.metadata for f in fields(RigParameters)}
WITH_THE_OTHERS = (f'with the others also refused where the rig would be degenerate '
                   f'(core.params.check_runnable) or one chunk would exceed {MAX_CHUNK_STEPS:,} '
                   'RK4 steps')


def rig_specs(preset: str) -> tuple[Spec, ...]:
    """The rig parameters with the preset's values as defaults and the core's ranges."""
    base, specs = load_preset(preset), []
    for name, meta in _RIG_FIELDS.items():
        high = 'max_amplitude' if name == 'ultrasonic_amplitude' else meta['high']
        specs.append(Spec(name, getattr(base, name), meta['description'], meta['unit'],
                          meta['low'], high, low_open=meta['low_open'], choices=meta['choices'],
                          also='' if meta['choices'] else WITH_THE_OTHERS))
    return tuple(specs)


def simulator_specs(overrides: dict[str, Any]) -> tuple[Spec, ...]:
    """All parameters, for the preset the start-up overrides name (checked first)."""
    preset = PRESET.check(overrides['preset'].value if 'preset' in overrides else DEFAULT_PRESET,
                          {})
    return SIMULATOR + rig_specs(preset)


def rig_of(values: dict[str, Any]) -> RigParameters:
    return RigParameters(**{name: values[name] for name in parameter_names()})


def check_simulator(values: dict[str, Any], changed: set[str]) -> None:
    """The simulator's whole configuration; a refusal names a parameter being changed where
    it can."""
    blame = next((n for n in (*parameter_names(), *SIMULATOR_NAMES) if n in changed), None)
    try:
        rig = rig_of(values)
        step = step_grid(rig, derive(rig), values['publish_sample_rate']).step_seconds
    except ParameterError as error:
        if blame is None or error.name in changed:
            raise
        raise ParameterError(blame, values[blame], f'the rig would not run: {error}') from None
    if values['publish_sample_rate'] * step > 1.0 + 1e-9:
        name = blame if blame in parameter_names() else 'publish_sample_rate'
        raise ParameterError(name, values[name], f'publish_sample_rate '
                             f'{values["publish_sample_rate"]:g} Hz would be above the '
                             f'integration rate {1 / step:.6g} Hz')
    steps = values['real_time_factor'] * values['chunk_period'] / step
    if steps > MAX_CHUNK_STEPS:
        name = blame or 'real_time_factor'
        raise ParameterError(name, values[name],
                             f'one chunk would hold {steps:.3g} integration steps, '
                             f'above {MAX_CHUNK_STEPS:,}: lower real_time_factor or chunk_period')


# -- analyser ------------------------------------------------------------------------------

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


# -- recorder and scenario player -----------------------------------------------------------

RECORDER = (
    Spec('topics', list(RIG_TOPIC_TYPES), 'topics to record (on the rig\'s own topics only '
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
    Spec('expected_topics', list(RIG_DATA_TOPICS), 'topics that must not go silent for longer '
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

# -- controller ----------------------------------------------------------------------------

CONTROLLER_NODE = (
    Spec('lockstep', True, 'drive the simulator through lapping/step (deterministic); false: '
         'command lapping/ultrasonic_amplitude and wait on the running rig', read_only=True),
    Spec('exit_when_settled', True, 'exit once settled: status 0 if the motion there is '
         'periodic with impacts, else 1'),
    Spec('simulator_node', '/simulator', 'node whose ultrasonic_amplitude parameter is set '
         '(lockstep)', read_only=True),
    Spec('refresh_period', 0.5, "the analyser's refresh_period, in simulated time", 's', 0.0,
         60.0, low_open=True, read_only=True),
    Spec('max_chunks_per_step', 50, 'largest batch of one lapping/step call', 'chunks', 1,
         MAX_STEP_CHUNKS),
    Spec('start_delay', 5.0, 'wall time everything must have been up before the first step: '
         'the graph shows the analyser before the simulator may have matched it, and Fast DDS '
         'repairs a lost discovery message only on its next heartbeat (3 s); a chunk the '
         'analyser misses stalls the loop', 's', 0.0, 600.0),
    Spec('progress_timeout', 30.0, 'wall time without progress (a step done, a verdict taken) '
         'after which the controller gives up, status 1 (0: never)', 's', 0.0, 3600.0),
)
SEARCH = tuple(
    Spec(name, getattr(SearchSettings, name), text.replace(' [N m]', ''),
         'N m' if '[N m]' in text else '', *SEARCH_RANGES[name], read_only=True)
    for name, text in SETTING_HELP.items())
CONTROLLER = CONTROLLER_NODE + SEARCH


def search_settings(values: dict[str, Any]) -> SearchSettings:
    return SearchSettings.from_parameters({s.name: values[s.name] for s in SEARCH})


def check_search(values: dict[str, Any], changed: set[str]) -> None:
    """The search's own cross-checks (start_amplitude <= max_amplitude)."""
    search_settings(values)


# -- live view -----------------------------------------------------------------------------

LIVE_VIEW = (
    Spec('host', '127.0.0.1', 'address the Foxglove WebSocket server binds to; the loopback by '
         'default, so binding beyond this machine (0.0.0.0) is an explicit choice',
         read_only=True),
    Spec('port', 8765, 'TCP port of the Foxglove WebSocket server (0: any free port, said in '
         'the log and on /diagnostics)', '1', 0, 65535, read_only=True),
    Spec('decimated_rate', 1000.0, 'intervals per simulated second of the decimated channels '
         '(<topic>/decimated): each interval of the force and deflection samples becomes its '
         'minimum and maximum, in the order they came, so peaks and impacts stay visible',
         'Hz', 0.0, 1e7, low_open=True, read_only=True),
    Spec('queue_depth', 200, 'messages waiting between the subscriptions and the server '
         'thread; when full the oldest goes, counted (queue_dropped): the executor never '
         'waits for a client', 'messages', 1, 100000, read_only=True),
    Spec('client_backlog', 256, 'outgoing messages buffered per WebSocket client (the '
         "foxglove-sdk's message_backlog_size); when full the client's oldest goes, so a "
         'slow or stalled client loses only its own messages', 'messages', 1, 100000,
         read_only=True),
    Spec('diagnostics_period', 1.0, 'steady-clock period of the /diagnostics report', 's',
         0.05, 60.0, read_only=True),
)

# -- the reference's tables ----------------------------------------------------------------

FOOTNOTE = ('\\* also refused where, together with the other parameters, the constraint its '
            'description states (`ros2 param describe`) is not met.')
# Defaults that are files of the package (the scenario) show relative to it, not to this checkout.
PACKAGE_DIR = str(Path(__file__).resolve().parents[1])


def node_specs() -> dict[str, tuple[Spec, ...]]:
    return {'simulator': SIMULATOR + rig_specs(DEFAULT_PRESET), 'analyser': analyser_specs({}),
            'recorder': RECORDER, 'scenario_player': SCENARIO_PLAYER, 'controller': CONTROLLER,
            'live_view': LIVE_VIEW}


def markdown() -> str:
    parts = [f'#### `{name}`\n\n{markdown_table(specs)}' for name, specs in node_specs().items()]
    return ('\n\n'.join(parts) + '\n\n' + FOOTNOTE).replace(PACKAGE_DIR, 'lapping_sim')


if __name__ == '__main__':
    print(markdown())
