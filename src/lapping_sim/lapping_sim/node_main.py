"""main() of every node: --help before rclpy starts, init, spin, clean shutdown."""

import argparse
import sys

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args

from .core.errors import ParameterError, PresetError

# A node that cannot start from its parameters says why in one line and exits 2.
CONFIGURATION_ERRORS = (ParameterError, PresetError, InvalidParameterValueException,
                        InvalidParameterTypeException)


def run(node_class, prog, description, args=None):
    argv = sys.argv if args is None else args
    argparse.ArgumentParser(
        prog=prog, description=description,
        usage='%(prog)s [-h] [--ros-args -p NAME:=VALUE ... --params-file FILE]',
        formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = None
    try:
        node = node_class()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except CONFIGURATION_ERRORS as error:
        print(f'{prog.split()[-1]}: {error}', file=sys.stderr)
        return 2
    except RuntimeError:
        # rclpy can fail to take a message that was in flight when SIGINT shut the
        # context down; that is the shutdown asked for, anything else is not
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
