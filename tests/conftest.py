"""Shared pytest setup: makes tests/ importable (e.g. `from ros_run import find_executable`),
and leaves no Fast DDS shared memory behind."""

import os
import shutil
import subprocess
import sys

TESTS_DIR = os.path.dirname(os.path.abspath(__file__))

if TESTS_DIR not in sys.path:
    sys.path.insert(0, TESTS_DIR)


def pytest_sessionfinish(session, exitstatus):
    """Fast DDS's zombie cleaner, once at the end: tests that kill node processes with
    SIGKILL (on purpose) leave their participants' segments in /dev/shm, about 0.5 to 33 MB
    each, which nothing else removes until a reboot. It removes only segments and ports whose
    owner is gone."""
    cleaner = shutil.which('fastdds')
    if cleaner:
        subprocess.run([cleaner, 'shm', 'clean'], capture_output=True, timeout=120)
