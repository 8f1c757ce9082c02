"""main() of every node: --help before rclpy starts, init, spin, clean shutdown."""

import argparse
import contextlib
import gc
import os
import re
import signal
import sys
import threading

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from lapping_sim.analysis.errors import AnalysisError
from lapping_sim.control.scenario import ScenarioError
from lapping_sim.core.errors import ParameterError, PresetError

# A node that cannot start from its parameters says why in one line and exits 2.
CONFIGURATION_ERRORS = (ParameterError, PresetError, ScenarioError, AnalysisError,
                        InvalidParameterValueException, InvalidParameterTypeException)
# Longest wait of the executor, s: how soon a signal is acted upon.
SPIN_TIMEOUT = 0.1
# Longest wait for the middleware's teardown, s, once the node's own work is closed. Fast
# DDS's has hung here twice, both times in a recorder SIGSTOPped and continued before SIGINT.
TEARDOWN_SECONDS = 10.0


class StartupInterrupted(BaseException):
    """SIGINT or SIGTERM came while the node was being made: it stops there. A
    BaseException, as KeyboardInterrupt, so that no `except Exception` on the way holds it."""


def ros_args_error(error):
    """rcl's refusal of the ROS arguments as one line, without its source locations."""
    text = ' '.join(str(error).split())
    return re.sub(r'(, at [^,]+:\d+)+', '', text).strip()


def check_params_files(argv):
    """None, or why a --params-file of argv cannot be read (rcl would say it in a traceback)."""
    for flag, path in zip(argv, argv[1:]):
        if flag != '--params-file':
            continue
        try:
            with open(path, 'rb'):
                pass
        except OSError as error:
            return f'--params-file {path!r}: {error.strerror}'
    return None


@contextlib.contextmanager
def exit_if_stuck(seconds, code, message):
    """Run the body; if it has not ended after seconds, print message and exit the process
    with code at once (os._exit: a hung thread cannot be joined, nor interrupted)."""
    def give_up():
        print(message, file=sys.stderr, flush=True)
        sys.stdout.flush()
        os._exit(code)

    timer = threading.Timer(seconds, give_up)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def run(node_class, prog, description, args=None, failures=()):
    """Run node_class until SIGINT or SIGTERM. A node with drain(executor) takes what is
    already queued after the signal; one with close() finishes its work before it is
    destroyed. An exception of a `failures` type (raised while running or closing) is
    printed as '<name>: error: ...' and exits 1."""
    argv = sys.argv if args is None else args
    name = prog.split()[-1]
    own_args, bad_args = [], check_params_files(argv)
    try:
        own_args = remove_ros_args(argv)[1:]
    except RCLError as error:
        bad_args = bad_args or ros_args_error(error)
    argparse.ArgumentParser(
        prog=prog, description=description,
        usage='%(prog)s [-h] [--ros-args -p NAME:=VALUE ... --params-file FILE]',
        formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(own_args)
    if bad_args is not None:
        print(f'{name}: {bad_args}', file=sys.stderr)
        return 2
    # SIGINT and SIGTERM only ask the loop below to stop. An exception raised by a signal
    # handler lands wherever Python happens to be, and inside rclpy's take of a message it
    # turns into a RuntimeError (rclpy's own handler, which shuts the context down under a
    # take, can even leave the node impossible to destroy). Until the node is made nothing
    # is taken, so there a signal interrupts at once whatever it is doing (reading a file,
    # a compilation), by StartupInterrupted.
    stop, starting = [], [True]

    def on_signal(*_):
        stop.append(True)
        if starting[0]:
            starting[0] = False
            raise StartupInterrupted

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as error:
        print(f'{name}: {ros_args_error(error)}', file=sys.stderr)
        return 2
    except StartupInterrupted:
        return 0
    node = failure = None
    code = 0
    try:
        node = node_class()
        starting[0] = False
        # Start-up objects (numba, rclpy, numpy) would make every full garbage collection
        # a pause of tens of ms in the callbacks; freezing them leaves only what runs.
        gc.freeze()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop:
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
        if rclpy.ok() and hasattr(node, 'drain'):
            node.drain(executor)
    except (ExternalShutdownException, StartupInterrupted):
        pass
    except CONFIGURATION_ERRORS as error:
        print(f'{name}: {error}', file=sys.stderr)
        code = 2
        return code
    except failures as error:
        failure = error
    finally:
        if node is not None:
            try:
                if hasattr(node, 'close'):
                    node.close()
            except failures as error:
                failure = failure or error
        # the node's work is done: a middleware that hangs in its teardown loses nothing
        with exit_if_stuck(TEARDOWN_SECONDS, code or (0 if failure is None else 1),
                           f'{name}: the middleware did not shut down within '
                           f'{TEARDOWN_SECONDS:g} s; exiting without it'):
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
    if failure is not None:
        print(f'{name}: error: {failure}', file=sys.stderr, flush=True)
        return 1
    return 0
