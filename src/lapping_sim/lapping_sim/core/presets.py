"""Shipped presets and parameter files, in the ROS 2 ``--params-file`` YAML layout.

A file holds ``<node name or /**>: {ros__parameters: {name: value}}`` so the
same file configures the core offline and a node through
``--ros-args --params-file FILE``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from lapping_sim.core.errors import ParameterError, PresetError
from lapping_sim.core.params import RigParameters, parameter_names

PRESET_DIR = Path(__file__).resolve().parent.parent / 'presets'
DEFAULT_PRESET = 'paper-regimes'


def preset_names() -> tuple[str, ...]:
    return tuple(sorted(p.stem for p in PRESET_DIR.glob('*.yaml')))


def preset_path(name: str) -> Path:
    path = PRESET_DIR / f'{name}.yaml'
    if not path.is_file():
        raise PresetError(f'unknown preset {name!r}; shipped presets: {", ".join(preset_names())}')
    return path


def read_parameter_file(path: str | Path) -> dict[str, Any]:
    """All ros__parameters of a file, merged over its sections in file order."""
    try:
        document = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise PresetError(f'cannot read parameter file {str(path)!r}: {error}') from None
    if not isinstance(document, dict):
        raise PresetError(f'parameter file {str(path)!r} is not a mapping of node names')
    merged: dict[str, Any] = {}
    for node, section in document.items():
        if not isinstance(section, dict) or not isinstance(section.get('ros__parameters'), dict):
            raise PresetError(f'parameter file {str(path)!r}: section {node!r} has no '
                              'ros__parameters')
        merged.update(section['ros__parameters'])
    return merged


def rig_parameters_from(values: dict[str, Any], base: RigParameters | None = None,
                        ignore_unknown: bool = False) -> RigParameters:
    """Rig parameters from a name->value mapping, over a base (default: the paper's table)."""
    known = set(parameter_names())
    unknown = sorted(set(values) - known)
    if unknown and not ignore_unknown:
        raise ParameterError(unknown[0], values[unknown[0]], 'no such rig parameter')
    return (base or RigParameters()).replace(**{k: v for k, v in values.items() if k in known})


def load_preset(name: str = DEFAULT_PRESET, **overrides: Any) -> RigParameters:
    return rig_parameters_from(read_parameter_file(preset_path(name))).replace(**overrides)


def load_parameter_file(path: str | Path, ignore_unknown: bool = False) -> RigParameters:
    return rig_parameters_from(read_parameter_file(path), ignore_unknown=ignore_unknown)
