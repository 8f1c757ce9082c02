"""Shared pytest setup: makes tests/ importable (e.g. `from ros_run import find_executable`)."""

import os
import sys

TESTS_DIR = os.path.dirname(os.path.abspath(__file__))

if TESTS_DIR not in sys.path:
    sys.path.insert(0, TESTS_DIR)
