"""The simulator node's parameters (specs for lapping_sim.ros.parameters) and its --help text.

Two kinds:

* node parameters (NODE below): timing, publishing, command limits, start-up;
* rig parameters, one per field of the core's RigParameters, with the core's unit,
  description and range. Their defaults come from the preset named by the read-only
  parameter ``preset``; ``-p name:=value`` or ``--params-file FILE`` win over it.

check() is the node's whole-configuration check, the same at start and at run time: the
core builds the rig (a degenerate one is refused: core.params.check_runnable), the
published sample rate must not exceed the integration rate, and one chunk must stay
within MAX_CHUNK_STEPS, so that no callback runs long.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from lapping_sim.core.errors import ParameterError
from lapping_sim.core.params import (DEFAULT_PUBLISH_SAMPLE_RATE, RigParameters, derive,
                                     parameter_names)
from lapping_sim.core.presets import DEFAULT_PRESET, load_preset, preset_names
from lapping_sim.core.rig import step_grid
from lapping_sim.ros.parameters import Spec, help_lines

# The node's ROS interface (names relative to the node namespace unless absolute).
TOPICS = (
    ('lapping/force', 'lapping_msgs/LappingForce', 'out', 'W samples and per-chunk statistics'),
    ('lapping/deflection', 'lapping_msgs/MeshDeflection', 'out', 'delta and d(delta)/dt samples'),
    ('lapping/poincare', 'lapping_msgs/PoincareSection', 'out',
     'strobes of the chunk; only chunks that hold strobes'),
    ('/clock', 'rosgraph_msgs/Clock', 'out', 'simulated time, every chunk period, also paused'),
    ('/diagnostics', 'diagnostic_msgs/DiagnosticArray', 'out', 'health, every diagnostics_period'),
    ('lapping/ultrasonic_amplitude', 'std_msgs/Float64', 'in',
     'T_a command, N m, applied at the next chunk'),
)
SERVICES = (
    ('lapping/pause', 'std_srvs/Trigger', 'stop advancing simulated time (/clock goes on)'),
    ('lapping/resume', 'std_srvs/Trigger', 'advance again with the wall clock'),
    ('lapping/step', 'lapping_msgs/Step', 'advance N chunks (N <= MAX_STEP_CHUNKS) while paused '
                                          'or in lockstep'),
    ('lapping/reset', 'std_srvs/Trigger', 't = 0, static equilibrium, T_a = ultrasonic_amplitude'),
)

DEFAULT_SAMPLE_RATE = DEFAULT_PUBLISH_SAMPLE_RATE
MAX_CHUNK_STEPS = 5_000_000   # integration steps in one chunk: about 0.1 s of one callback
MAX_STEP_CHUNKS = 10_000      # chunks one /lapping/step request may ask for (100 s at 10 ms)
DATA_TOPICS = ('lapping/force', 'lapping/deflection', 'lapping/poincare')

PRESET = Spec('preset', DEFAULT_PRESET, 'shipped preset giving the defaults of the rig '
              'parameters; explicit overrides win', choices=preset_names(), read_only=True)
NODE = (
    PRESET,
    Spec('chunk_period', 0.01, 'wall-clock period of the integration timer', 's', 1e-3, 1.0,
         also=f'refused where one chunk would exceed {MAX_CHUNK_STEPS:,} integration steps'),
    Spec('real_time_factor', 1.0, 'simulated seconds per wall second; one chunk is '
         'real_time_factor x chunk_period of simulated time', '1', 1e-4, 1000.0,
         also=f'refused where one chunk would exceed {MAX_CHUNK_STEPS:,} integration steps'),
    Spec('publish_sample_rate', DEFAULT_SAMPLE_RATE, 'rate of the published samples in '
         'simulated time, rounded to a whole number of integration steps; statistics use '
         'every step. The default resolves the 21 kHz ultrasonic motion (about 5 samples per '
         'cycle); below 2 f_a it aliases. The exact integrator steps at least this often; RK4 keeps '
         'its own step', 'Hz', 1.0, 1e7,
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
NODE_NAMES = tuple(s.name for s in NODE)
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


def specs_for(overrides: dict[str, Any]) -> tuple[Spec, ...]:
    """All parameters, for the preset the start-up overrides name (checked first)."""
    preset = PRESET.check(overrides['preset'].value if 'preset' in overrides else DEFAULT_PRESET, {})
    return NODE + rig_specs(preset)


def rig_of(values: dict[str, Any]) -> RigParameters:
    return RigParameters(**{name: values[name] for name in parameter_names()})


def check(values: dict[str, Any], changed: set[str]) -> None:
    """The whole configuration; a refusal names a parameter being changed where it can."""
    blame = next((n for n in (*parameter_names(), *NODE_NAMES) if n in changed), None)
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
        raise ParameterError(name, values[name], f'one chunk would hold {steps:.3g} integration steps, '
                             f'above {MAX_CHUNK_STEPS:,}: lower real_time_factor or chunk_period')


def help_text() -> str:
    lines = ['Emulates the ultrasonic lapping rig of a spiral bevel gear pair in real time.',
             '', 'Topics:']
    lines += [f'  {n:30} {t:32} {d:3}  {text}' for n, t, d, text in TOPICS]
    lines += ['', 'Services:']
    lines += [f'  {n:30} {t:32} {text}' for n, t, text in SERVICES]
    lines += ['', f'MAX_STEP_CHUNKS = {MAX_STEP_CHUNKS}', '', 'Node parameters (name, default, '
              'description):', *help_lines(NODE), '', f'Rig parameters (default: preset '
              f'{DEFAULT_PRESET}; changes at run time rebuild the rig at the current state):',
              *help_lines(rig_specs(DEFAULT_PRESET))]
    return '\n'.join(lines)
