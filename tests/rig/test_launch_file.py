"""The launch file for `ros2 launch` (launch itself is not installable here: checked statically)."""

import ast
from pathlib import Path
import re

from ros_run import find_executable, find_package_prefix

REPO = Path(__file__).resolve().parents[2]


def launch_tree():
    share = Path(find_package_prefix('lapping_sim')) / 'share' / 'lapping_sim'
    path = share / 'launch' / 'rig.launch.py'
    return ast.parse(path.read_text())


def calls(tree, name):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, 'id', getattr(n.func, 'attr', None)) == name]


def keyword(call, name):
    return next((kw.value for kw in call.keywords if kw.arg == name), None)


def test_launch_file_is_installed_and_names_real_executables():
    tree = launch_tree()
    executables = {kw.value.value for node in ast.walk(tree) if isinstance(node, ast.Call)
                   for kw in node.keywords if kw.arg == 'executable'}
    assert executables == {'simulator', 'analyser', 'recorder', 'scenario_player', 'controller',
                           'live_view'}
    for name in executables:
        find_executable('lapping_sim', name)
    functions = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert functions == ['fail_on_error', 'generate_launch_description']


def test_every_argument_is_described_and_matches_launch_scripts_rig():
    arguments = {}
    for call in calls(launch_tree(), 'DeclareLaunchArgument'):
        description = keyword(call, 'description')
        assert description is not None, ast.dump(call)
        text = ''.join(c.value for c in ast.walk(description) if isinstance(c, ast.Constant))
        arguments[call.args[0].value] = text
    assert all(len(text) > 10 for text in arguments.values()), arguments
    usage = (REPO / 'launch_scripts' / 'rig').read_text()
    options = {o.replace('-', '_') for o in re.findall(r'^  --([a-z-]+)', usage, re.MULTILINE)}
    # launch_scripts/rig has also --amplitudes (a list) and --timeout (its own wall clock)
    assert set(arguments) == options - {'amplitudes', 'timeout'}


def test_the_player_or_controller_ends_the_launch_and_an_error_fails_it():
    tree = launch_tree()
    handlers = calls(tree, 'OnProcessExit')
    targets = {keyword(h, 'target_action').id for h in handlers if keyword(h, 'target_action')}
    assert targets == {'player', 'controller'}
    for h in handlers:
        if keyword(h, 'target_action') is not None:
            assert calls(keyword(h, 'on_exit'), 'Shutdown')
    untargeted = [h for h in handlers if keyword(h, 'target_action') is None]
    assert [keyword(h, 'on_exit').id for h in untargeted] == ['fail_on_error']
    fail = next(n for n in tree.body
                if isinstance(n, ast.FunctionDef) and n.name == 'fail_on_error')
    assert any(isinstance(n, ast.Raise) for n in ast.walk(fail))   # launch's non-zero exit


def test_the_simulator_waits_for_its_consumers_as_launch_scripts_rig_does():
    from lapping_sim.cli.rig import CONSUMERS
    tree = launch_tree()
    simulator = next(c for c in calls(tree, 'Node')
                     if keyword(c, 'executable').value == 'simulator')
    parameters = keyword(simulator, 'parameters').elts[0]
    names = [k.value for k in parameters.keys]
    assert 'wait_for_subscribers' in names
    constant = next(n.value.value for n in tree.body if isinstance(n, ast.Assign)
                    and n.targets[0].id == 'CONSUMERS')
    assert constant == CONSUMERS == 2
