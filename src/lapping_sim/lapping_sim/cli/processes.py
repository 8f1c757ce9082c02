"""Node processes started as `ros2 run` starts them, and stopped by their own PIDs."""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import time

from lapping_sim.errors import LappingError


class LaunchError(LappingError, RuntimeError):
    """An executable cannot be found or a process cannot be started."""


def find_executable(package: str, executable: str) -> Path:
    """<prefix>/lib/<package>/<executable> for the first ament prefix that has the package."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        marker = Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages' / package
        if prefix and marker.is_file():
            path = Path(prefix) / 'lib' / package / executable
            if not os.access(path, os.X_OK):
                raise LaunchError(f'package {package!r} has no executable {executable!r} ({path})')
            return path
    raise LaunchError(f'package {package!r} not found on AMENT_PREFIX_PATH '
                      '(source launch_scripts/env.sh)')


class ProcessGroup:
    """Processes with their output in log files; stop() ends each, newest first, by PID."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.processes: dict[str, subprocess.Popen] = {}

    def start(self, name: str, executable: str, *ros_args: str,
              package: str = 'lapping_sim') -> subprocess.Popen:
        path = find_executable(package, executable)
        log = open(self.log_dir / f'{name}.log', 'w')
        process = subprocess.Popen([str(path), '--ros-args', *ros_args], stdout=log,
                                   stderr=subprocess.STDOUT,
                                   env=dict(os.environ, PYTHONUNBUFFERED='1'))
        log.close()
        self.processes[name] = process
        with open(self.log_dir / 'pids.txt', 'a') as pids:   # for whoever must check on them
            pids.write(f'{name} {process.pid}\n')
        return process

    def log(self, name: str) -> str:
        return (self.log_dir / f'{name}.log').read_text()

    def failed(self) -> list[str]:
        """Names of processes that exited with an error."""
        return [n for n, p in self.processes.items() if p.poll() not in (None, 0)]

    def stop(self, name: str, timeout: float = 15.0) -> int | None:
        """SIGINT, then SIGTERM, then SIGKILL, each given time to work."""
        process = self.processes[name]
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            if process.poll() is not None:
                break
            process.send_signal(sig)
            try:
                process.wait(wait)
            except subprocess.TimeoutExpired:
                continue
        return process.returncode

    def stop_all(self) -> dict[str, int | None]:
        return {name: self.stop(name) for name in reversed(list(self.processes))}

    def wait(self, name: str, timeout: float, poll=None) -> bool:
        """Wait for a process to exit, calling poll() meanwhile; False on timeout."""
        end = time.monotonic() + timeout
        while self.processes[name].poll() is None:
            if time.monotonic() > end:
                return False
            if poll:
                poll()
            else:
                time.sleep(0.1)
        return True
