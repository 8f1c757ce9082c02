"""The package's layers, read from the imports of every module: no processes, no ROS.

LAYERS below is the one definition of the layer order (module prefix -> layer). A module
may import from a lower layer or from its own subpackage (the longest prefix of LAYERS it
falls under), nothing else: neither upward nor across to another subpackage of its own
layer (analysis and bag, control and studies). Below the rclpy layer no module imports
ROS: rclpy, its interfaces and message packages, launch, ament. Each subpackage's
__init__.py says in words which layer it is and what it may import.

Imports are read with ast, wherever they stand (a function's lazy import counts), and
relative ones are resolved as Python resolves them.
"""

import ast
from pathlib import Path
import shutil

import pytest

SOURCE = Path(__file__).resolve().parents[1] / 'src' / 'lapping_sim'   # holds lapping_sim/

LAYERS = {
    'lapping_sim': 0,              # the package's own __init__
    'lapping_sim.errors': 0,       # the one base exception
    'lapping_sim.interface': 0,    # topic and service names and types, plain data
    'lapping_sim.core': 1,
    'lapping_sim.analysis': 2,
    'lapping_sim.bag': 2,
    'lapping_sim.control': 3,
    'lapping_sim.studies': 3,
    'lapping_sim.ros': 4,          # the rclpy layer
    'lapping_sim.cli': 5,
}
RCLPY_LAYER = LAYERS['lapping_sim.ros']
ROS_PACKAGES = {'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_srvs',
                'ament_index_python'}
ROS_PREFIXES = ('rosidl', 'launch', 'rmw')
ROS_SUFFIXES = ('_msgs',)

MAX_FUNCTION_LINES = 100
MAX_PARAMETERS = 12


def modules(root):
    """{module name: path} of every module under root/lapping_sim (a package by its name)."""
    found = {}
    for path in sorted((root / 'lapping_sim').rglob('*.py')):
        parts = path.relative_to(root).with_suffix('').parts
        found['.'.join(parts[:-1] if parts[-1] == '__init__' else parts)] = path
    return found


def imports(name, path, known):
    """The modules `name` (at path) imports: lapping_sim modules resolved to the module or
    package named (`from lapping_sim.x import y` is lapping_sim.x.y if that is a module),
    others by their top-level package."""
    package = name if path.name == '__init__.py' else name.rpartition('.')[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                anchor = package.split('.')[:len(package.split('.')) - (node.level - 1)]
                base = '.'.join(anchor + ([node.module] if node.module else []))
            for alias in node.names:
                found.add(f'{base}.{alias.name}' if f'{base}.{alias.name}' in known else base)
    return {m if m.split('.')[0] == 'lapping_sim' else m.split('.')[0] for m in found}


def unit(module):
    """The prefix of LAYERS a module belongs to (the longest that contains it)."""
    return max((p for p in LAYERS if module == p or module.startswith(p + '.')), key=len)


def is_ros(package):
    return (package in ROS_PACKAGES or package.startswith(ROS_PREFIXES)
            or package.endswith(ROS_SUFFIXES))


def layer_violations(root=SOURCE):
    """One line per import against the layers: which module imports what, and why not."""
    known = modules(root)
    found = []
    for name, path in known.items():
        mine = unit(name)
        for imported in sorted(imports(name, path, known)):
            if imported.split('.')[0] == 'lapping_sim':
                theirs = unit(imported)
                if theirs != mine and LAYERS[theirs] >= LAYERS[mine]:
                    found.append(f'{name} imports {imported}: {mine} (layer {LAYERS[mine]}) may '
                                 f'not import {theirs} (layer {LAYERS[theirs]})')
            elif LAYERS[mine] < RCLPY_LAYER and is_ros(imported):
                found.append(f'{name} imports {imported}: {mine} (layer {LAYERS[mine]}) is '
                             f'below the rclpy layer and imports nothing of ROS')
    return found


def test_every_import_follows_the_layers():
    violations = layer_violations()
    assert not violations, 'imports against the layers:\n' + '\n'.join(violations)


def test_every_module_of_the_package_has_a_layer():
    assert all(unit(name) for name in modules(SOURCE))
    subpackages = {n for n, p in modules(SOURCE).items() if p.name == '__init__.py'}
    assert {'lapping_sim.' + n for n in ('core', 'analysis', 'bag', 'control', 'studies', 'ros',
                                         'cli')} <= subpackages


PLANTED = {   # case: (module of the copy, the import planted in it, what the checker says)
    'an upward import': ('core/params.py', 'from lapping_sim.cli import sim',
                         'lapping_sim.core.params imports lapping_sim.cli.sim: lapping_sim.core '
                         '(layer 1) may not import lapping_sim.cli (layer 5)'),
    'rclpy below the rclpy layer': ('analysis/period.py', 'import rclpy',
                                    'lapping_sim.analysis.period imports rclpy: '
                                    'lapping_sim.analysis (layer 2) is below the rclpy layer '
                                    'and imports nothing of ROS'),
    'a relative upward import': ('core/presets.py', 'from ..ros import topics',
                                 'lapping_sim.core.presets imports lapping_sim.ros.topics: '
                                 'lapping_sim.core (layer 1) may not import lapping_sim.ros '
                                 '(layer 4)'),
    'a peer import of bag': ('bag/cdr.py', 'from lapping_sim.analysis.period import detect_period',
                             'lapping_sim.bag.cdr imports lapping_sim.analysis.period: '
                             'lapping_sim.bag (layer 2) may not import lapping_sim.analysis '
                             '(layer 2)'),
    'a peer import of control': ('control/search.py', 'from lapping_sim import studies',
                                 'lapping_sim.control.search imports lapping_sim.studies: '
                                 'lapping_sim.control (layer 3) may not import '
                                 'lapping_sim.studies (layer 3)'),
}


@pytest.mark.parametrize('case', PLANTED)
def test_a_planted_import_against_the_layers_is_reported_alone(tmp_path, case):
    module, line, expected = PLANTED[case]
    shutil.copytree(SOURCE / 'lapping_sim', tmp_path / 'lapping_sim',
                    ignore=shutil.ignore_patterns('__pycache__', '*.pyc'))
    assert layer_violations(tmp_path) == []
    path = tmp_path / 'lapping_sim' / module
    path.write_text(path.read_text() + f'\n{line}\n')
    assert layer_violations(tmp_path) == [expected]


def test_no_function_is_over_100_lines_or_takes_over_12_parameters():
    found = []
    for path in sorted((SOURCE / 'lapping_sim').rglob('*.py')):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                a = node.args
                count = (len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
                         + (a.vararg is not None) + (a.kwarg is not None))
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES or count > MAX_PARAMETERS:
                    found.append(f'{path.relative_to(SOURCE)}:{node.lineno} {node.name}: '
                                 f'{lines} lines, {count} parameters')
    assert not found, '\n'.join(found)
