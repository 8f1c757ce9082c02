"""What the ROS tests share: executables found the way `ros2 run PACKAGE EXECUTABLE` finds
them, started as node processes on a test suite's own ROS domain, and a probe node there."""

import os
import signal
import subprocess

from lapping_sim.ros.probe import ProbeNode

DISCOVERY_TIMEOUT = 60.0   # s: node start-up (imports, kernel from cache) and discovery
STOP_TIMEOUT = 60.0        # s a process may take to stop: a hang detector, not a speed claim


def find_package_prefix(package):
    """Return the first AMENT_PREFIX_PATH entry whose ament index lists package."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix and os.path.isfile(os.path.join(
                prefix, 'share', 'ament_index', 'resource_index', 'packages', package)):
            return prefix
    raise LookupError(f'package {package!r} not found on AMENT_PREFIX_PATH')


def find_executable(package, executable):
    """Return <prefix>/lib/<package>/<executable>, as `ros2 run` would run it."""
    path = os.path.join(find_package_prefix(package), 'lib', package, executable)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise LookupError(f'no executable {executable!r} in package {package!r} ({path})')
    return path


# ROS domains per test suite, so that suites (and other sessions on the machine)
# running at the same time never see each other's nodes. Fast DDS allows 0-232;
# 201-232 stay free for the benchmarks.
DOMAIN_RANGES = {'node': (1, 40), 'analyser': (41, 60), 'bag': (61, 100),
                 'controller': (101, 120), 'rig': (121, 140), 'rig_interrupted': (141, 160),
                 'params': (161, 175), 'soak': (176, 185), 'analyser_faults': (186, 195),
                 'live_view': (196, 200)}


def domain_for(suite):
    """A domain id for this test process in the suite's range."""
    low, high = DOMAIN_RANGES[suite]
    return low + os.getpid() % (high - low + 1)


def node_env(domain_id, **extra):
    """The environment of a node process on domain_id, its output unbuffered."""
    return dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED='1', **extra)


def start_node(executable, log, *ros_args, domain_id):
    """A lapping_sim executable as `ros2 run` starts it, with --ros-args ros_args, on
    domain_id; its stdout and stderr go to the open file log."""
    args = [find_executable('lapping_sim', executable), '--ros-args', *ros_args]
    return subprocess.Popen(args, env=node_env(domain_id), stdout=log, stderr=subprocess.STDOUT)


def stop_process(proc, sig=signal.SIGINT, timeout=STOP_TIMEOUT):
    """Send sig to a running process and wait for it, killing it if it outlasts timeout s;
    its exit status (negative: the signal that ended it)."""
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


class Probe(ProbeNode):
    """A test-side node (ProbeNode) whose spin_until waits DISCOVERY_TIMEOUT unless told."""

    def spin_until(self, predicate, timeout=None):
        return super().spin_until(predicate, DISCOVERY_TIMEOUT if timeout is None else timeout)
