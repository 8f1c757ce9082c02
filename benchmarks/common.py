"""What the benchmarks share: the machine's load, a process's CPU time and memory, the
installed executables, and a probe node of their own.

A figure means little without the load it was measured under on a shared machine: every
benchmark prints the 1-minute load average (the first figure `uptime` prints) beside its
figures. Run the benchmarks after `source launch_scripts/env.sh`, as
`python benchmarks/<name>.py [--help]`.
"""

from __future__ import annotations

import os
from pathlib import Path

from lapping_sim.cli.processes import find_executable

PAGE = os.sysconf('SC_PAGE_SIZE')
TICKS = os.sysconf('SC_CLK_TCK')


def machine_load() -> float:
    """The 1-minute load average."""
    return os.getloadavg()[0]


def load_fields(before: float) -> str:
    """'load_before=X load_after=Y', for a benchmark's last, machine-readable line."""
    return f'load_before={before:.2f} load_after={machine_load():.2f}'


def cpu_seconds(pid: int) -> float:
    """User and system CPU time of a process so far, s (utime + stime in /proc/<pid>/stat)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def rss_mb(pid: int) -> float:
    """Resident memory of a process, MB (/proc/<pid>/statm)."""
    return int(Path(f'/proc/{pid}/statm').read_text().split()[1]) * PAGE / 2**20


def executable(name: str) -> str:
    """The installed lapping_sim executable, as `ros2 run lapping_sim <name>` finds it
    (LaunchError if it is not installed)."""
    return str(find_executable('lapping_sim', name))
