"""The processes a test session started, found by the variable each of them inherits
(tests/conftest.py sets it): also those whose parent is gone, such as the nodes of a
lapping-rig killed with SIGKILL."""

import os
from pathlib import Path

SESSION_VARIABLE = 'LAPPING_TEST_SESSION'


def session_processes():
    """{pid: command line} of every live process of this session but this one."""
    token = f'{SESSION_VARIABLE}={os.environ[SESSION_VARIABLE]}'.encode()
    found = {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if token not in (entry / 'environ').read_bytes().split(b'\0'):
                continue
            command = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode().strip()
        except OSError:   # gone meanwhile, or not ours to read
            continue
        if command:       # a zombie has none: it is gone but for its exit status
            found[int(entry.name)] = command
    return found


def describe(processes):
    return '\n'.join(f'  {pid}: {command[:200]}' for pid, command in sorted(processes.items()))
