"""Axes of a study: any numeric rig parameter, over a range checked against its declared limits.

The names, units and ranges come from core.params.parameter_info(), so a
parameter added to the core is an axis without a change here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
import math
from typing import Any

import numpy as np

from lapping_sim.core.errors import ParameterError
from lapping_sim.core.params import ParameterInfo, RigParameters, parameter_info

# Values of one axis, and points of a grid: a map at the bound already takes days, and
# every point is checked as a rig before any work, so a larger one is refused at once.
MAX_AXIS_VALUES = 10_000
MAX_GRID_POINTS = 100_000


@dataclass(frozen=True)
class Axis:
    """One axis: a rig parameter and its values, in the order of increasing index."""

    name: str
    values: tuple[Any, ...]
    unit: str = ''

    def label(self) -> str:
        unit = '' if self.unit in ('', '1') else f' ({self.unit})'
        return f'{self.name}{unit}'


def numeric_parameters() -> dict[str, ParameterInfo]:
    """Parameters that can be an axis: those with a number type."""
    return {p.name: p for p in parameter_info() if p.type in (int, float)}


def allowed_range(info: ParameterInfo) -> str:
    """'0 <= name <= 1e+05 N m', as a refusal states it."""
    unit = '' if info.unit in ('', '1') else f' {info.unit}'
    low = '' if info.low is None else f'{info.low:g} {"<" if _low_open(info) else "<="} '
    high = '' if info.high is None else f' <= {info.high:g}'
    kind = ', integers' if info.type is int else ''
    return f'{low}{info.name}{high}{unit}{kind}'


def _low_open(info: ParameterInfo) -> bool:
    """Whether the low limit itself is refused (the field's metadata; ParameterInfo lacks it)."""
    meta: Mapping[str, Any] = {f.name: f.metadata for f in fields(RigParameters)}.get(info.name, {})
    return bool(meta.get('low_open', False))


def parse_axis(text: str, option: str = '--x') -> Axis:
    """'NAME=START:STOP:COUNT' (COUNT values from START to STOP inclusive) into an Axis.

    Refuses, naming the parameter and its allowed range: an unknown or non-numeric
    name, a malformed, empty, descending or too long range (MAX_AXIS_VALUES), values outside
    the parameter's limits. An axis runs upward; which way a row continues along it is
    the study's direction, so a descending axis would label its rows the wrong way round.
    """
    name, sep, spec = text.partition('=')
    name = name.strip()
    params = numeric_parameters()
    if not sep:
        raise ParameterError(option, text, 'expected NAME=START:STOP:COUNT')
    if name not in params:
        every = {p.name: p for p in parameter_info()}
        if name in every:
            raise ParameterError(name, text, f'{option}: not a numeric parameter (choices '
                                 f'{", ".join(every[name].choices)}); axes are numeric')
        raise ParameterError(name, text, f'{option}: no such rig parameter; axes: '
                             f'{", ".join(params)}')
    info = params[name]
    try:
        start_text, stop_text, count_text = spec.split(':')
        start, stop, count = float(start_text), float(stop_text), int(count_text)
    except ValueError:
        raise ParameterError(name, spec, f'{option}: expected START:STOP:COUNT, e.g. '
                             f'{name}={info.default}:{info.default}:1') from None
    if count < 1:
        raise ParameterError(name, spec, f'{option}: empty axis (COUNT = {count}, need >= 1)')
    if count > MAX_AXIS_VALUES:
        raise ParameterError(name, spec, f'{option}: COUNT = {count} values, at most '
                             f'{MAX_AXIS_VALUES}')
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ParameterError(name, spec, f'{option}: START and STOP must be finite')
    if start > stop:
        raise ParameterError(name, spec, f'{option}: START {start:g} > STOP {stop:g}: an axis '
                             'runs upward (for rows that continue downward: --direction down)')
    if count == 1 and start != stop:
        raise ParameterError(name, spec, f'{option}: COUNT 1 needs START = STOP')
    raw = np.linspace(start, stop, count)
    values = tuple(float(f'{v:.12g}') for v in raw)
    if info.type is int:
        if any(v != round(v) for v in values):
            raise ParameterError(name, spec, f'{option}: values must be integers '
                                 f'({allowed_range(info)})')
        values = tuple(int(round(v)) for v in values)
    for value in (values[0], values[-1]):
        too_low = info.low is not None and (
            value < info.low or (value == info.low and _low_open(info)))
        if too_low or (info.high is not None and value > info.high):
            raise ParameterError(name, value, f'{option}: outside the allowed range '
                                 f'{allowed_range(info)}')
    return Axis(name, values, info.unit)


def check_grid(base: RigParameters, x: Axis, y: Axis | None) -> None:
    """Every point of the grid must be a valid rig (ranges, commensurate frequencies)."""
    if y is not None and y.name == x.name:
        raise ParameterError(y.name, y.name, 'the x and y axes must be different parameters')
    points = len(x.values) * (len(y.values) if y else 1)
    if points > MAX_GRID_POINTS:
        raise ParameterError(x.name if y is None else y.name, points,
                             f'a grid of {points} points, at most {MAX_GRID_POINTS}')
    for y_value in (y.values if y else (None,)):
        for x_value in x.values:
            changes = {x.name: x_value}
            if y is not None:
                changes[y.name] = y_value
            try:
                base.replace(**changes)
            except ParameterError as error:
                where = ', '.join(f'{k} = {v!r}' for k, v in changes.items())
                raise ParameterError(error.name, error.value,
                                     f'{error.reason} (at the grid point {where})') from None
