"""Parameters of every node: one table of specs, one validation at start and at run time.

A node lists its parameters as Spec entries (name, default, description, unit, enforced
range with open or closed bounds, choices, read-only) and calls declare(). Each parameter
gets its own ParameterDescriptor built from its spec, so `ros2 param describe` shows what
is enforced; an exclusive bound is advertised as the range's end and said in the
description. The same check runs on the start-up values (`-p`, `--params-file`) and on
every run-time change:

* a name the node does not have is refused, with the closest valid one (difflib);
* a value of the wrong type, outside its range or not among its choices is refused;
* the node's own check of the whole configuration (a callable given to declare) runs
  last, on the values as they would be after the change.

Every refusal is a ParameterError whose text starts with the parameter's name; at start
it stops the node (node_main exits 2 with that line), at run time it is the
SetParametersResult's reason and counts in `refused`. An INTEGER given for a DOUBLE
parameter (`-p real_time_factor:=10`) is taken as that DOUBLE.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
import difflib
import math
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.parameter import Parameter

from lapping_sim.core.errors import ParameterError

# Parameters every rclpy node may be given without declaring them itself.
STANDARD = ('use_sim_time', 'start_type_description_service', 'start_parameter_event_publisher')
STANDARD_PREFIXES = ('qos_overrides.',)

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
          list: ParameterType.PARAMETER_STRING_ARRAY}
_TYPE_NAMES = {bool: 'a bool', int: 'an integer', float: 'a number', str: 'a string',
               list: 'a list of strings'}


@dataclass(frozen=True)
class Spec:
    """One parameter. low/high are enforced; a str names another parameter of the node
    (declared before this one and read-only) whose value is the bound."""

    name: str
    default: Any
    description: str
    unit: str = ''
    low: float | str | None = None
    high: float | str | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] = ()
    read_only: bool = False
    also: str = ''   # a constraint together with other parameters, checked by the node


    @property
    def kind(self) -> type:
        return type(self.default) if type(self.default) in _TYPES else list

    def bounds(self, values: Mapping[str, Any]) -> tuple[Any, Any]:
        return tuple(values[b] if isinstance(b, str) else b for b in (self.low, self.high))

    def text(self, values: Mapping[str, Any] | None = None) -> str:
        """The description as describe shows it: unit, exclusive bounds, choices."""
        low, high = self.bounds(values) if values is not None else (self.low, self.high)
        notes = [f'{">" if self.low_open else ">="} {format_bound(low)}'] if low is not None else []
        notes += ([f'{"<" if self.high_open else "<="} {format_bound(high)}']
                  if high is not None else [])
        notes += [f'one of {", ".join(self.choices)}'] if self.choices else []
        unit = f' [{self.unit}]' if self.unit not in ('', '1') else ''
        return (self.description + unit + (f' (enforced: {", ".join(notes)})' if notes else '')
                + (f'; {self.also}' if self.also else ''))

    def descriptor(self, values: Mapping[str, Any]) -> ParameterDescriptor:
        d = ParameterDescriptor(name=self.name, type=_TYPES[self.kind], read_only=self.read_only,
                                description=self.text(values))
        if self.choices:
            d.additional_constraints = 'one of: ' + ', '.join(self.choices)
        low, high = self.bounds(values)
        if self.kind is int and low is not None and high is not None:
            d.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
        elif self.kind is float and low is not None and high is not None:
            d.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                         to_value=float(high), step=0.0)]
        return d

    def check(self, value: Any, values: Mapping[str, Any]) -> Any:
        """The value as the node keeps it, or ParameterError naming the parameter."""
        kind = self.kind
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is list:
            if isinstance(value, tuple):
                value = list(value)
            ok = isinstance(value, list) and all(isinstance(v, str) for v in value)
        else:
            ok = type(value) is kind
        if not ok:
            raise ParameterError(self.name, value, f'must be {_TYPE_NAMES[kind]}, '
                                                   f'got {type(value).__name__}')
        if self.choices and value not in self.choices:
            raise ParameterError(self.name, value, f'must be one of {", ".join(self.choices)}')
        if kind in (int, float):
            if not math.isfinite(value):
                raise ParameterError(self.name, value, 'must be finite')
            low, high = self.bounds(values)
            unit = '' if self.unit in ('', '1') else f' {self.unit}'
            if low is not None and (value <= low if self.low_open else value < low):
                raise ParameterError(self.name, value, f'must be {">" if self.low_open else ">="} '
                                                       f'{format_bound(low)}{unit}')
            if high is not None and (value >= high if self.high_open else value > high):
                raise ParameterError(self.name, value, f'must be {"<" if self.high_open else "<="} '
                                                       f'{format_bound(high)}{unit}')
        return value


def format_bound(bound: Any) -> str:
    """A bound as the descriptions and refusals write it."""
    return f'{bound:g}' if isinstance(bound, float) else str(bound)


class Refused(ParameterNotDeclaredException):
    """A run-time refusal raised before rclpy's own checks; the parameter service answers
    with its text as the reason (rclpy's own texts omit the name)."""

    def __init__(self, error: ParameterError) -> None:
        Exception.__init__(self, str(error))


def unknown_name(name: str, value: Any, names: Sequence[str], node: str) -> ParameterError:
    close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
    hint = f"; did you mean '{close[0]}'?" if close else f'; {node} has: {", ".join(names)}'
    return ParameterError(name, value, f'no such parameter of {node}{hint}')


class NodeParameters:
    """The declared parameters of one node and their values, checked alike at start and later.

    check(values, changed) sees the whole configuration as it would be (values) and the
    names being changed; it raises ParameterError to refuse. apply(changes) is called
    after a run-time change was accepted.
    """

    def __init__(self, node, specs: Sequence[Spec],
                 check: Callable[[dict[str, Any], set[str]], None] | None = None,
                 apply: Callable[[dict[str, Any]], None] | None = None) -> None:
        self.node, self.specs = node, {s.name: s for s in specs}
        self.check, self.apply, self.refused, self.internal = check, apply, 0, False
        overrides = {n: p.value for n, p in getattr(node, '_parameter_overrides', {}).items()}
        for name in overrides:
            if name not in self.specs and name not in STANDARD \
                    and not name.startswith(STANDARD_PREFIXES):
                raise unknown_name(name, overrides[name], list(self.specs), node.get_name())
        self.values: dict[str, Any] = {}
        for spec in specs:   # in table order: a bound naming a parameter sees its value
            self.values[spec.name] = spec.check(overrides.get(spec.name, spec.default),
                                                self.values)
        if check:
            check(dict(self.values), set(overrides) & set(self.specs))
        for spec in specs:
            node.declare_parameter(spec.name, self.values[spec.name],
                                   spec.descriptor(self.values), ignore_override=True)
        node.add_pre_set_parameters_callback(self._pre_set)
        node.add_on_set_parameters_callback(self._on_set)

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def _pre_set(self, parameters: list[Parameter]) -> list[Parameter]:
        """Name, type, range, read-only; raising here makes the service answer with the reason."""
        if self.internal:
            return parameters
        checked = []
        try:
            for p in parameters:
                spec = self.specs.get(p.name)
                if spec is None:
                    if p.name in STANDARD:
                        checked.append(p)
                        continue
                    raise unknown_name(p.name, p.value, list(self.specs), self.node.get_name())
                if spec.read_only:
                    raise ParameterError(p.name, p.value, 'read-only: set it at start '
                                                          '(-p or --params-file)')
                value = spec.check(p.value, self.values)
                checked.append(Parameter(p.name, value=value) if value is not p.value else p)
        except ParameterError as error:
            self.refused += 1
            raise Refused(error) from None
        return checked

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters if p.name in self.specs}
        if self.internal or not changes:
            return SetParametersResult(successful=True)
        try:
            if self.check:
                self.check(dict(self.values, **changes), set(changes))
        except ParameterError as error:
            self.refused += 1
            return SetParametersResult(successful=False, reason=str(error))
        self.values.update(changes)
        if self.apply:
            self.apply(changes)
        return SetParametersResult(successful=True)

    def publish_value(self, name: str, value: Any) -> None:
        """Make the parameter read back a value the node itself put in force."""
        if self.values[name] != value:
            self.values[name] = value
            self.internal = True
            try:
                self.node.set_parameters([Parameter(name, value=value)])
            finally:
                self.internal = False


def markdown_table(specs: Sequence[Spec]) -> str:
    """Rows name | unit | range | default | description, for docs/reference.md."""
    rows = ['| parameter | unit | range | default | description |',
            '| --- | --- | --- | --- | --- |']
    for s in specs:
        low = '' if s.low is None else f'{"(" if s.low_open else "["}{format_bound(s.low)}'
        high = '' if s.high is None else f'{format_bound(s.high)}{")" if s.high_open else "]"}'
        span = f'{low or "(-inf"}, {high or "inf)"}' if low or high else (
            ', '.join(s.choices) if s.choices else '')
        default = (', '.join(s.default) if isinstance(s.default, (list, tuple))
                   else format_bound(s.default))
        notes = (' (read-only)' if s.read_only else '') + (' *' if s.also else '')
        rows.append(f'| `{s.name}` | {s.unit if s.unit not in ("", "1") else ""} | {span} | '
                    f'{default or "(empty)"} | {s.description}{notes} |')
    return '\n'.join(rows)


def help_lines(specs: Sequence[Spec]) -> list[str]:
    return [f'  {s.name:26} {format_bound(s.default)!s:14} {s.text()}' for s in specs]
