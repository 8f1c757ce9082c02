"""The launch file for `ros2 launch` (launch itself is not installable here: checked statically)."""

import ast
from pathlib import Path

from ros_run import find_executable, find_package_prefix


def test_launch_file_is_installed_and_names_real_executables():
    path = Path(find_package_prefix('lapping_sim')) / 'share' / 'lapping_sim' / 'launch' / 'rig.launch.py'
    tree = ast.parse(path.read_text())
    executables = {kw.value.value for node in ast.walk(tree) if isinstance(node, ast.Call)
                   for kw in node.keywords if kw.arg == 'executable'}
    assert executables == {'simulator', 'analyser', 'recorder', 'scenario_player', 'controller'}
    for name in executables:
        find_executable('lapping_sim', name)
    functions = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert functions == ['generate_launch_description']
