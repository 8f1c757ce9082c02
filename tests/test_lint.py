"""Lint and types as tests, with pyproject.toml's settings: ruff over the code (the package
with its launch files, the tests, the benchmarks), mypy over the ROS-free packages."""

from pathlib import Path
import subprocess

from mypy import api as mypy
from ruff.__main__ import find_ruff_bin

REPO = Path(__file__).resolve().parents[1]
LINTED = ('src', 'tests', 'benchmarks')


def test_ruff_finds_nothing():
    result = subprocess.run([find_ruff_bin(), 'check', '--no-fix', '--output-format', 'concise',
                             *LINTED], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr


def test_mypy_finds_nothing_in_the_ros_free_packages():
    report, errors, status = mypy.run(['--config-file', str(REPO / 'pyproject.toml')])
    assert status == 0, report + errors
