"""ROS parameter plumbing of the simulator node: declaration, validation, --help text.

Two kinds of parameters:

* rig parameters, one per entry of the core's ``parameter_info()`` (physics and
  numerics), with descriptors built from it (description with units, ranges,
  choices). Their defaults come from the preset named by the read-only
  parameter ``preset``; overrides given with ``-p name:=value`` or
  ``--params-file FILE`` win over the preset.
* node parameters (NODE_PARAMETERS below): timing, publishing, command limits.

A run-time change is validated as a whole (``RigParameters.replace``); a bad
value is refused with the core's ParameterError text, which names the
parameter and the value. Integers given for floating-point parameters
(``-p real_time_factor:=10``) are accepted as floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter

from ..core.errors import ParameterError
from ..core.params import (DEFAULT_PUBLISH_SAMPLE_RATE, RigParameters, derive, parameter_info,
                          parameter_names)
from ..core.presets import DEFAULT_PRESET, load_preset, preset_names
from ..core.rig import step_grid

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
    ('lapping/step', 'lapping_msgs/Step', 'advance N chunks while paused or in lockstep'),
    ('lapping/reset', 'std_srvs/Trigger', 't = 0, static equilibrium, T_a = ultrasonic_amplitude'),
)


DEFAULT_SAMPLE_RATE = DEFAULT_PUBLISH_SAMPLE_RATE


@dataclass(frozen=True)
class NodeParameter:
    name: str
    default: Any
    unit: str
    description: str
    low: float | None = None
    high: float | None = None
    read_only: bool = False


NODE_PARAMETERS = (
    NodeParameter('chunk_period', 0.01, 's', 'wall-clock period of the integration timer',
                  1e-3, 1.0),
    NodeParameter('real_time_factor', 1.0, '1',
                  'simulated seconds per wall second; one chunk is real_time_factor x '
                  'chunk_period of simulated time', 1e-4, 1000.0),
    NodeParameter('publish_sample_rate', DEFAULT_SAMPLE_RATE, 'Hz',
                  'rate of the published samples in simulated time, rounded to a whole '
                  'number of integration steps; statistics use every step. The default resolves '
                  'the 21 kHz ultrasonic motion (about 5 samples per cycle); below 2 f_a it '
                  'aliases', 1.0, 1e9),
    NodeParameter('max_amplitude', 30.0, 'N m', 'commands above it are clamped to it',
                  0.0, 1e5),
    NodeParameter('command_timeout', 0.0, 's',
                  'dead-man switch on the steady clock: with no command for this long, '
                  'T_a ramps to 0 (0 = off)', 0.0, 3600.0),
    NodeParameter('timeout_ramp_time', 1.0, 's',
                  'wall time of the ramp to 0 after a command timeout (0 = at once)', 0.0, 60.0),
    NodeParameter('lockstep', False, '',
                  'advance only through the step service: identical data every run'),
    NodeParameter('frame_id', 'mesh', '', 'header.frame_id of the data topics', read_only=True),
    NodeParameter('diagnostics_period', 1.0, 's', 'wall-clock period of /diagnostics',
                  0.1, 60.0, read_only=True),
)
NODE_PARAMETER_NAMES = tuple(p.name for p in NODE_PARAMETERS)
_DOUBLES = {p.name for p in parameter_info() if p.type is float} | {
    p.name for p in NODE_PARAMETERS if isinstance(p.default, float)}


def _descriptor(description: str, unit: str, low: Any, high: Any, kind: type,
                read_only: bool = False, choices: tuple[str, ...] = ()) -> ParameterDescriptor:
    unit_text = f' [{unit}]' if unit not in ('', '1') else ''
    d = ParameterDescriptor(description=description + unit_text, read_only=read_only)
    if choices:
        d.additional_constraints = 'one of: ' + ', '.join(choices)
    if low is not None and high is not None:
        if kind is int:
            d.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
        elif kind is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                         to_value=float(high), step=0.0)]
    return d


def _floats_for_doubles(parameters: list[Parameter]) -> list[Parameter]:
    """Pre-set callback: an INTEGER for a DOUBLE parameter becomes that DOUBLE."""
    return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            if p.name in _DOUBLES and p.type_ == Parameter.Type.INTEGER else p
            for p in parameters]


def declare(node) -> tuple[dict[str, Any], RigParameters]:
    """Declare every parameter on node; return the node settings and the rig parameters.

    Raises ParameterError / PresetError when the start-up values are invalid.
    """
    # rclpy takes overrides from node._parameter_overrides at declaration and refuses
    # an INTEGER for a DOUBLE there: convert them first (no public hook for that).
    overrides = getattr(node, '_parameter_overrides', {})
    for name, parameter in list(overrides.items()):
        overrides[name] = _floats_for_doubles([parameter])[0]
    node.add_pre_set_parameters_callback(_floats_for_doubles)

    preset = node.declare_parameter('preset', DEFAULT_PRESET, _descriptor(
        'shipped preset giving the defaults of the rig parameters; explicit overrides win',
        '', None, None, str, read_only=True, choices=preset_names())).value
    base = load_preset(preset)
    settings = {}
    for p in NODE_PARAMETERS:
        settings[p.name] = node.declare_parameter(p.name, p.default, _descriptor(
            p.description, p.unit, p.low, p.high, type(p.default), p.read_only)).value
    values = {}
    for info in parameter_info():
        values[info.name] = node.declare_parameter(info.name, getattr(base, info.name), _descriptor(
            info.description, info.unit, info.low, info.high, info.type,
            choices=info.choices)).value
    return settings, base.replace(**values)


def check_setting(name: str, value: Any, step_seconds: float) -> None:
    """Checks of node parameters that a descriptor cannot express."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ParameterError(name, value, 'must be finite')
    if name == 'publish_sample_rate' and value * step_seconds > 1.0 + 1e-9:
        raise ParameterError(name, value, f'above the integration rate {1 / step_seconds:.6g} Hz')


def split_changes(parameters: list[Parameter], rig: RigParameters, step_seconds: float,
                  current: dict[str, Any]) -> tuple[dict[str, Any], RigParameters]:
    """Validate a run-time change: (node setting changes, new rig parameters) or ParameterError.

    current: the node settings in force. ultrasonic_amplitude set at run time is a command,
    so it must not exceed max_amplitude.
    """
    settings, rig_changes = {}, {}
    for p in parameters:
        if p.name in NODE_PARAMETER_NAMES:
            settings[p.name] = p.value
        elif p.name in parameter_names():
            rig_changes[p.name] = p.value
    new_rig = rig.replace(**rig_changes) if rig_changes else rig
    step = step_grid(new_rig, derive(new_rig)).step_seconds if rig_changes else step_seconds
    for name, value in settings.items():
        check_setting(name, value, step)
    limit = settings.get('max_amplitude', current['max_amplitude'])
    if 'ultrasonic_amplitude' in rig_changes and new_rig.ultrasonic_amplitude > limit:
        raise ParameterError('ultrasonic_amplitude', new_rig.ultrasonic_amplitude,
                             f'above max_amplitude = {limit:g} N m')
    return settings, new_rig


def help_text() -> str:
    lines = ['Emulates the ultrasonic lapping rig of a spiral bevel gear pair in real time.',
             '', 'Topics:']
    lines += [f'  {n:30} {t:32} {d:3}  {text}' for n, t, d, text in TOPICS]
    lines += ['', 'Services:']
    lines += [f'  {n:30} {t:32} {text}' for n, t, text in SERVICES]
    lines += ['', 'Node parameters (name, default, description):',
              f'  {"preset":22} {DEFAULT_PRESET!s:14} shipped preset giving the rig parameter '
              f'defaults: {", ".join(preset_names())}']
    for p in NODE_PARAMETERS:
        unit = f' [{p.unit}]' if p.unit not in ('', '1') else ''
        lines.append(f'  {p.name:22} {p.default!s:14} {p.description}{unit}')
    lines += ['', f'Rig parameters (default: preset {DEFAULT_PRESET}; changes at run time '
              'rebuild the rig at the current state):']
    base = load_preset(DEFAULT_PRESET)
    for info in parameter_info():
        unit = f' [{info.unit}]' if info.unit not in ('', '1') else ''
        lines.append(f'  {info.name:22} {getattr(base, info.name)!s:14} {info.description}{unit}')
    return '\n'.join(lines)
