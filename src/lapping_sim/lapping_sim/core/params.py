"""The one place where rig parameters live: names, units, ranges, the paper's defaults.

Defaults are the paper's parameter table (see ``presets/paper-table.yaml`` for
what the table lacks). Symbols follow the paper's equations, in which member 1
carries the drive torque T_m and the ultrasonic torque T_a sin(w_a t), and
member 2 the brake torque T_l. Beware the table's own labels: it calls J1 the
"gear" and z1 the "gear teeth" although the equations make member 1 the pinion.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from fractions import Fraction
import math
from types import SimpleNamespace
from typing import Any

from lapping_sim.core.errors import ParameterError

TE_KINDS = ('none', 'sine', 'parabolic')
INTEGRATORS = ('exact', 'rk4')
# The default 'mesh' keeps the paper-regimes verdicts: at 10 N m the motion repeats
# every mesh cycle (period 1 there, which is the common period of f_e = f_a/32),
# while at the ultrasonic period it is period 32, beyond the analysis's longest
# detectable period (16 strobes); and a mesh section exists for any f_e.
POINCARE_SECTIONS = ('mesh', 'ultrasonic', 'common')

# Samples per simulated second a rig node publishes by default: about five per
# cycle of the 21 kHz ultrasonic motion (below 2 f_a it would alias).
DEFAULT_PUBLISH_SAMPLE_RATE = 100_000.0   # Hz

# The 'common' Poincare section exists when f_a/f_e is a fraction with at most
# this denominator (mesh cycles per strobe period).
MAX_MESH_CYCLES_PER_STROBE = 1000


def _spec(default: Any, unit: str, description: str, *, low: float | None = None,
          high: float | None = None, low_open: bool = False,
          choices: tuple[str, ...] = ()) -> Any:
    return field(default=default, metadata={
        'unit': unit, 'description': description, 'low': low, 'high': high,
        'low_open': low_open, 'choices': choices})


@dataclass(frozen=True)
class RigParameters:
    """Dimensional rig parameters (SI units), validated on construction."""

    teeth_1: int = _spec(32, '1', 'z1: teeth of member 1 (the table\'s "gear" line)',
                         low=1, high=500)
    teeth_2: int = _spec(25, '1', 'z2: teeth of member 2 (the table\'s "pinion" line)',
                         low=1, high=500)
    damping_ratio: float = _spec(0.04, '1', 'zeta: mesh damping ratio', low=0.0, high=1.0)
    mesh_stiffness: float = _spec(31.2e6, 'N/m', 'k_m: average mesh stiffness',
                                  low=0.0, low_open=True, high=1e12)
    r1: float = _spec(0.0384, 'm', 'r_1nt: distance from centre 1 to the line of action',
                      low=0.0, low_open=True, high=10.0)
    r2: float = _spec(0.0300, 'm', 'r_2nt: distance from centre 2 to the line of action',
                      low=0.0, low_open=True, high=10.0)
    backlash: float = _spec(0.05e-3, 'm', 'b: half of the backlash (gap is -b..b)',
                            low=0.0, low_open=True, high=0.1)
    j1: float = _spec(0.0050, 'kg m^2', 'J1: polar inertia of member 1 with its shaft',
                      low=0.0, low_open=True, high=1e4)
    j2: float = _spec(0.0036, 'kg m^2', 'J2: polar inertia of member 2 with its shaft',
                      low=0.0, low_open=True, high=1e4)
    mean_torque: float = _spec(4.0, 'N m',
                               'T_m: mean drive torque on member 1 (brake T_l = T_m r2/r1)',
                               low=0.0, high=1e5)
    ultrasonic_frequency: float = _spec(21e3, 'Hz', 'f_a: frequency of the ultrasonic torque',
                                        low=0.0, low_open=True, high=1e6)
    ultrasonic_amplitude: float = _spec(0.0, 'N m', 'T_a: amplitude of the ultrasonic torque',
                                        low=0.0, high=1e5)
    te_kind: str = _spec('sine', '', 'shape of the static transmission error e(t) per mesh cycle',
                         choices=TE_KINDS)
    te_amplitude: float = _spec(2.5e-6, 'm', 'amplitude of e(t) (peak, e spans -a..a)',
                                low=0.0, high=1e-2)
    mesh_frequency: float = _spec(200.0, 'Hz', 'f_e: tooth mesh frequency (the TE period)',
                                  low=0.0, low_open=True, high=1e6)
    steps_per_period: int = _spec(100, '1', 'RK4 steps per shortest excitation or natural period',
                                  low=8, high=100000)
    integrator: str = _spec('exact', '', 'exact: closed form between impacts, to round-off; '
                            'rk4: fixed-step RK4, the independent cross-check', choices=INTEGRATORS)
    poincare_section: str = _spec('mesh', '', 'strobe period of the Poincare map: one mesh cycle, '
                                  'one ultrasonic cycle, or their common period (if one exists)',
                                  choices=POINCARE_SECTIONS)

    def __post_init__(self) -> None:
        for f in fields(self):
            _check(f.name, getattr(self, f.name), f.type, f.metadata)
        if self.poincare_section == 'common':
            commensurate_ratio(self.ultrasonic_frequency, self.mesh_frequency)

    def replace(self, **changes: Any) -> RigParameters:
        """Return a validated copy with some parameters changed."""
        unknown = sorted(set(changes) - set(parameter_names()))
        if unknown:
            raise ParameterError(unknown[0], changes[unknown[0]], 'no such parameter')
        return replace(self, **{k: coerce(k, v) for k, v in changes.items()})

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class ParameterInfo:
    """What a user interface needs to expose one parameter (a ROS descriptor, a CLI)."""

    name: str
    default: Any
    type: type
    unit: str
    description: str
    low: float | None
    high: float | None
    choices: tuple[str, ...]


def parameter_info() -> tuple[ParameterInfo, ...]:
    defaults = RigParameters()
    return tuple(ParameterInfo(f.name, getattr(defaults, f.name), _python_type(f.type),
                               f.metadata['unit'], f.metadata['description'], f.metadata['low'],
                               f.metadata['high'], f.metadata['choices'])
                 for f in fields(RigParameters))


def parameter_names() -> tuple[str, ...]:
    return tuple(f.name for f in fields(RigParameters))


def coerce(name: str, value: Any) -> Any:
    """Convert a value (e.g. a string from ``--set key=value``) to the parameter's type."""
    kind = {p.name: p.type for p in parameter_info()}.get(name)
    if kind is None:
        raise ParameterError(name, value, 'no such parameter')
    if isinstance(value, str) and kind is not str:
        try:
            return kind(float(value)) if kind is int and '.' not in value else kind(value)
        except ValueError:
            raise ParameterError(name, value, f'not a {kind.__name__}') from None
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def _python_type(annotation: Any) -> type:
    return {'int': int, 'float': float, 'str': str}[annotation if isinstance(annotation, str)
                                                    else annotation.__name__]


def _check(name: str, value: Any, annotation: Any, meta: Mapping[str, Any]) -> None:
    kind = _python_type(annotation)
    if kind is str:
        if value not in meta['choices']:
            raise ParameterError(name, value, f'must be one of {", ".join(meta["choices"])}')
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (
            kind is int and not isinstance(value, int)):
        raise ParameterError(name, value, f'must be a {kind.__name__}')
    if not math.isfinite(value):
        raise ParameterError(name, value, 'must be finite')
    low, high, unit = meta['low'], meta['high'], meta['unit']
    unit = '' if unit in ('', '1') else f' {unit}'
    if low is not None and (value <= low if meta['low_open'] else value < low):
        raise ParameterError(name, value,
                             f'must be {">" if meta["low_open"] else ">="} {low:g}{unit}')
    if high is not None and value > high:
        raise ParameterError(name, value, f'must be <= {high:g}{unit}')


def commensurate_ratio(ultrasonic_frequency: float, mesh_frequency: float) -> Fraction:
    """f_a / f_e as n/m: the common period of both excitations is m mesh cycles."""
    ratio = ultrasonic_frequency / mesh_frequency
    fraction = Fraction(ratio).limit_denominator(MAX_MESH_CYCLES_PER_STROBE)
    if fraction == 0 or abs(float(fraction) - ratio) > 1e-9 * ratio:
        raise ParameterError('poincare_section', 'common',
                             f'f_a/f_e = {ratio:.12g} has no common period within '
                             f'{MAX_MESH_CYCLES_PER_STROBE} mesh cycles '
                             '(choose mesh or ultrasonic)')
    return fraction


@dataclass(frozen=True)
class Derived:
    """Quantities derived exactly as the paper defines them."""

    equivalent_mass: float        # m_eq, kg
    natural_angular_frequency: float  # w_n = sqrt(k_m / m_eq), rad/s
    mesh_damping: float           # c_m = 2 zeta sqrt(m_eq k_m), N s/m
    brake_torque: float           # T_l = T_m r2 / r1, N m
    equivalent_force: float       # F_m,eq = T_m / r1, N
    frequency_ratio: float        # Omega = w_a / w_n
    mesh_frequency_ratio: float   # nu = w_e / w_n
    mean_force: float             # Fm = F_m,eq / (b k_m)
    ultrasonic_force_per_torque: float  # Fa / T_a, 1/(N m)
    te_ratio: float               # te_amplitude / b
    force_scale: float            # b k_m: N per unit of non-dimensional force
    ultrasonic_per_strobe: float  # ultrasonic cycles per strobe period
    mesh_per_strobe: float        # mesh cycles per strobe period (whole for mesh and common)
    strobe_period: float          # period of the Poincare section chosen by poincare_section, s

    @property
    def natural_frequency(self) -> float:
        """f_n in Hz."""
        return self.natural_angular_frequency / (2 * math.pi)


# A rig that can run: x = delta/b stays within this many backlashes under the static load,
# the TE and the ultrasonic force (beyond, round-off in x exceeds 1e-8 of the gap), and the
# step grid needs at most this many RK4 steps per simulated second (0.2 s of wall time per
# simulated ms at the kernel's speed).
MAX_SCALE = 1e8
MAX_STEP_RATE = 1e10   # steps per simulated second


def derive(p: RigParameters) -> Derived:
    """The paper's derived quantities; ParameterError if the rig is degenerate (see
    check_runnable)."""
    m_eq = p.j1 * p.j2 / (p.j1 * p.r2 ** 2 + p.j2 * p.r1 ** 2)
    force_scale = p.backlash * p.mesh_stiffness
    if not (math.isfinite(m_eq) and m_eq > 0):
        raise ParameterError('j1', p.j1, f'with j2 = {p.j2!r} kg m^2, r1 and r2 the equivalent '
                                         f'mass m_eq = {m_eq!r} kg is not a positive finite number')
    if not (math.isfinite(force_scale) and force_scale > 0):
        raise ParameterError('backlash', p.backlash,
                             f'with mesh_stiffness = {p.mesh_stiffness!r} N/m the force scale '
                             f'b k_m = {force_scale!r} N is not a positive finite number')
    w_n = math.sqrt(p.mesh_stiffness / m_eq)
    share_1 = p.j2 * p.r1 ** 2 / (p.j1 * p.r2 ** 2 + p.j2 * p.r1 ** 2)
    if p.poincare_section == 'common':
        ratio = commensurate_ratio(p.ultrasonic_frequency, p.mesh_frequency)
        ultrasonic, mesh = float(ratio.numerator), float(ratio.denominator)
    elif p.poincare_section == 'mesh':
        ultrasonic, mesh = p.ultrasonic_frequency / p.mesh_frequency, 1.0
    else:
        ultrasonic, mesh = 1.0, p.mesh_frequency / p.ultrasonic_frequency
    return check_runnable(p, Derived(
        equivalent_mass=m_eq,
        natural_angular_frequency=w_n,
        mesh_damping=2 * p.damping_ratio * math.sqrt(m_eq * p.mesh_stiffness),
        brake_torque=p.mean_torque * p.r2 / p.r1,
        equivalent_force=p.mean_torque / p.r1,
        frequency_ratio=2 * math.pi * p.ultrasonic_frequency / w_n,
        mesh_frequency_ratio=2 * math.pi * p.mesh_frequency / w_n,
        mean_force=p.mean_torque / p.r1 / force_scale,
        ultrasonic_force_per_torque=share_1 / (p.r1 * force_scale),
        te_ratio=p.te_amplitude / p.backlash,
        force_scale=force_scale,
        ultrasonic_per_strobe=ultrasonic,
        mesh_per_strobe=mesh,
        strobe_period=(mesh / p.mesh_frequency if p.poincare_section != 'ultrasonic'
                       else 1.0 / p.ultrasonic_frequency),
    ))


# What the step rate depends on, each named when a rig's grid is too fine.
RATE_PARAMETERS = ('mesh_stiffness', 'j1', 'j2', 'r1', 'r2', 'ultrasonic_frequency',
                   'mesh_frequency', 'steps_per_period')


def step_rate(p: Any) -> float:
    """Steps per simulated second the step grid needs: RK4 takes steps_per_period steps per
    shortest period (of f_n, f_a, f_e), the exact kernel at least two."""
    per_period = p.steps_per_period if p.integrator == 'rk4' else 2
    m_eq = p.j1 * p.j2 / (p.j1 * p.r2 ** 2 + p.j2 * p.r1 ** 2)
    natural = math.sqrt(p.mesh_stiffness / m_eq) / (2 * math.pi)
    return per_period * max(natural, p.ultrasonic_frequency, p.mesh_frequency)


def _rate_culprit(p: RigParameters) -> str:
    """The parameter whose value, put back to the table's, lowers the step rate the most:
    the one that makes the grid too fine."""
    table, values = RigParameters(), p.as_dict()

    def rate_without(name: str) -> float:
        return step_rate(SimpleNamespace(**{**values, name: getattr(table, name)}))
    return min(RATE_PARAMETERS, key=rate_without)


def _rate_reason(p: RigParameters, d: Derived) -> str:
    """The numbers the step rate comes from, as a refusal states them."""
    per_period = f'{p.steps_per_period} (steps_per_period)' if p.integrator == 'rk4' else '2'
    return (f'{per_period} steps per period of the fastest of f_n = '
            f'{d.natural_frequency:.4g} Hz (mesh_stiffness = {p.mesh_stiffness:g} N/m, '
            f'm_eq = {d.equivalent_mass:.3g} kg from j1 = {p.j1:g} and j2 = {p.j2:g} kg m^2, '
            f'r1 = {p.r1:g} and r2 = {p.r2:g} m), ultrasonic_frequency = '
            f'{p.ultrasonic_frequency:g} Hz and mesh_frequency = {p.mesh_frequency:g} Hz')


def check_runnable(p: RigParameters, d: Derived) -> Derived:
    """d if the equation is well scaled and its step grid affordable, else ParameterError
    naming the parameter to change and the quantity that is out of bounds."""
    if not all(math.isfinite(getattr(d, f.name)) for f in fields(d)):
        bad = [f.name for f in fields(d) if not math.isfinite(getattr(d, f.name))]
        raise ParameterError('backlash', p.backlash, f'derived {", ".join(bad)} not finite')
    scale = max(abs(1 + d.mean_force), d.te_ratio,
                d.ultrasonic_force_per_torque * p.ultrasonic_amplitude)
    if scale > MAX_SCALE:
        raise ParameterError('backlash', p.backlash,
                             f'too small for the loads: x = delta/b would reach {scale:.3g} '
                             f'backlashes (at most {MAX_SCALE:g}): the equation is not well '
                             'scaled')
    rate = step_rate(p)
    if rate > MAX_STEP_RATE:
        name = _rate_culprit(p)
        raise ParameterError(name, getattr(p, name), f'the step grid needs {rate:.3g} steps '
                             f'per simulated second (at most {MAX_STEP_RATE:g}): '
                             f'{_rate_reason(p, d)}')
    return d
