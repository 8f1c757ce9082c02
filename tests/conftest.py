"""Shared pytest setup: makes tests/ importable (e.g. `from ros_run import find_executable`),
keeps the unit tier free of processes and ROS, leaves no process and no Fast DDS shared
memory behind."""

import os
import shutil
import signal
import subprocess
import sys
import time
import uuid

import pytest

TESTS_DIR = os.path.dirname(os.path.abspath(__file__))

if TESTS_DIR not in sys.path:
    sys.path.insert(0, TESTS_DIR)

from processes import SESSION_VARIABLE, describe, session_processes  # noqa: E402
from tiers import COLLECTED, TIERS, path_tier  # noqa: E402

LINTERS = ('ruff',)                 # the only executables a unit test may start
STOP_GRACE = 10.0                   # s a process left behind gets for SIGTERM before SIGKILL


def pytest_configure(config):
    # Every process the tests start inherits this variable, whoever starts it (a node, the
    # rig's node, a node's child), so that what is left behind can be found and stopped.
    os.environ[SESSION_VARIABLE] = f'{os.getpid()}-{uuid.uuid4().hex}'
    # CI or a terminal that ends the run with SIGTERM or SIGHUP: pytest unwinds as for
    # Ctrl-C, so fixtures stop their processes and the sweep below runs.
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.default_int_handler)


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Give each test without a tier of its own its path's, before -m selects any; keep
    every collected test for tests/test_tiers.py."""
    for item in items:
        tier = path_tier(item.path)
        if tier and not any(item.get_closest_marker(name) for name in TIERS):
            item.add_marker(tier)
    config.stash[COLLECTED] = list(items)


@pytest.fixture(autouse=True)
def unit_tests_start_nothing(request, monkeypatch):
    """A unit test that starts a process (a linter aside) or a ROS context fails, naming it:
    such a test belongs to the ros tier."""
    if request.node.get_closest_marker('unit') is None:
        return
    popen_init = subprocess.Popen.__init__

    def only_linters(self, args, *rest, **options):
        program = os.path.basename(str(args if isinstance(args, (str, bytes, os.PathLike))
                                       else args[0]))
        if program not in LINTERS:
            raise AssertionError(f'a unit test started a process ({args!r}): mark it ros')
        popen_init(self, args, *rest, **options)

    monkeypatch.setattr(subprocess.Popen, '__init__', only_linters)
    if 'rclpy' in sys.modules:
        def no_context(*args, **kwargs):
            raise AssertionError('a unit test initialised a ROS context: mark it ros')
        monkeypatch.setattr(sys.modules['rclpy'], 'init', no_context)


def stop(pids):
    """SIGTERM, then SIGKILL what is still there after STOP_GRACE s."""
    for sig, grace in ((signal.SIGTERM, STOP_GRACE), (signal.SIGKILL, 5.0)):
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        end = time.monotonic() + grace
        while pids and time.monotonic() < end:
            pids = [p for p in pids if p in session_processes()]
            time.sleep(0.1)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_teardown(item, nextitem):
    """After the last test of a module (its fixtures torn down), nothing it started may run
    on: a process left behind is stopped and fails that test's teardown, naming it."""
    result = yield
    if nextitem is not None and nextitem.module is item.module:
        return result
    left = session_processes()
    if left:
        described = describe(left)
        stop(list(left))
        pytest.fail(f'{item.module.__name__} left processes behind (now stopped):\n{described}',
                    pytrace=False)
    return result


def pytest_sessionfinish(session, exitstatus):
    """The last sweep, for a run cut short (Ctrl-C, SIGTERM, -x at a module's start), then
    Fast DDS's zombie cleaner: nodes killed with SIGKILL (some tests do it on purpose, and
    the sweep may) leave their participants' segments in /dev/shm, about 0.5 to 33 MB each,
    which nothing else removes until a reboot. It removes only segments and ports whose
    owner is gone."""
    left = session_processes()
    if left:
        print(f'\nconftest: stopping processes the tests left behind:\n{describe(left)}',
              file=sys.stderr)
        stop(list(left))
        if session.exitstatus == 0:
            session.exitstatus = 1
    cleaner = shutil.which('fastdds')
    if cleaner:
        subprocess.run([cleaner, 'shm', 'clean'], capture_output=True, timeout=120)
