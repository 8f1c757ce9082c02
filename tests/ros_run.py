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
