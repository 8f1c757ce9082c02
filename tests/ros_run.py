"""Find ROS package executables the way `ros2 run PACKAGE EXECUTABLE` does."""

import os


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
                 'params': (161, 175), 'soak': (176, 185), 'analyser_faults': (186, 200)}


def domain_for(suite):
    """A domain id for this test process in the suite's range."""
    low, high = DOMAIN_RANGES[suite]
    return low + os.getpid() % (high - low + 1)
