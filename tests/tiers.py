"""The tiers of the tests: unit, ros, bench (exactly one each) and slow (on top of one).

A test carries its tier as a pytest mark, its own (a module's pytestmark, a decorator) or
else the one TIER_OF_PATH gives its file (tests/conftest.py adds it); pyproject.toml
registers the marks and says what each tier holds."""

import os

import pytest

TESTS_DIR = os.path.dirname(os.path.abspath(__file__))
TIERS = ('unit', 'ros', 'bench')    # every test has exactly one; slow comes on top of one
# The tier of the tests under a path of tests/ (the longest match wins) that do not carry one
# of their own: unit tests start no process (linters aside) and no ROS context.
TIER_OF_PATH = {
    'test_layers.py': 'unit', 'test_lint.py': 'unit', 'test_tiers.py': 'unit',
    'analysis/': 'unit',
    'analyser/': 'ros', 'analyser/test_intake.py': 'unit',
    'bag/': 'unit', 'bag/test_bag_recorder.py': 'ros', 'bag/test_bag_writer.py': 'ros',
    'benchmarks/': 'bench',
    'controller/': 'unit', 'controller/test_controller_node.py': 'ros',
    'core/': 'unit', 'core/test_cli.py': 'ros', 'core/test_degenerate.py': 'ros',
    'infra/': 'ros',
    'live_view/': 'ros',
    'node/': 'ros', 'node/test_chunk_ahead.py': 'unit',
    'params/': 'ros', 'params/test_specs.py': 'unit',
    'replay/': 'ros',
    'rig/': 'ros', 'rig/test_launch_file.py': 'unit',
    'studies/': 'ros',
}
# every collected test, before -m or -k deselect any
COLLECTED = pytest.StashKey[list]()


def path_tier(path):
    """The tier TIER_OF_PATH gives a test file (None: none)."""
    relative = os.path.relpath(path, TESTS_DIR).replace(os.sep, '/')
    matches = [prefix for prefix in TIER_OF_PATH if relative.startswith(prefix)]
    return TIER_OF_PATH[max(matches, key=len)] if matches else None
