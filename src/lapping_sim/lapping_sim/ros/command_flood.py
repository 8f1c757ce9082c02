"""Benchmark of the simulator's command path under a flood: `python -m lapping_sim.ros.command_flood`.

Starts the installed `simulator` (real-time factor 1) on a private ROS domain and measures,
side by side in one run, the achieved real-time factor (slope of chunk stamps against
their wall time of reception) over --seconds quiet and over --seconds of commands at
--rate per second (NaN, inf, -1, 1e300, 1e-320 and valid values), the chunks lost, and
whether /diagnostics accounts for every command sent (taken + superseded). Prints one
line per phase, then `flood_sent=... accounted=... rtf_quiet=... rtf_flood=... lost=...`.
"""

import argparse
import math
import multiprocessing
import os
import signal
import subprocess
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import LappingForce
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float64

from lapping_sim.ros import qos
from lapping_sim.ros.node_bench import simulator_executable

VALUES = (math.nan, math.inf, -1.0, 1e300, 1e-320, 5.0, 12.0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seconds', type=float, default=10.0)
    parser.add_argument('--rate', type=float, default=10_000.0, help='commands per second')
    parser.add_argument('--domain', type=int, default=205)
    args = parser.parse_args(argv)
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain))
    sim = subprocess.Popen([simulator_executable(), '--ros-args', '-p', 'real_time_factor:=1.0'],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=args.domain)
    node = rclpy.create_node('command_flood', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    forces, counts = [], {}
    node.create_subscription(LappingForce, 'lapping/force',
                             lambda m: forces.append((time.monotonic(), m)), qos.DATA)
    node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: counts.update(
        {kv.key: kv.value for s in m.status if s.name.endswith('simulator: rig') for kv in s.values}),
        qos.DIAGNOSTICS)

    def spin(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)

    try:
        while not (forces and 'commands_taken' in counts):
            spin(0.1)
        spin(3.0)
        quiet = phase(forces, spin, args.seconds)
        before = sum(int(counts[k]) for k in ('commands_taken', 'commands_superseded'))
        spawn = multiprocessing.get_context('spawn')
        sent, flooding = spawn.Value('q', 0), spawn.Event()
        flooder = spawn.Process(target=flood, args=(args.domain, args.seconds, args.rate, sent,
                                                     flooding))
        flooder.start()   # its own process: the probe here only receives
        while not flooding.is_set():
            spin(0.05)
        start = len(forces)
        spin(args.seconds)
        flooder.join(60)
        sent = sent.value
        flood_rtf = fit(forces[start:])
        spin(3.0)   # the last commands and two /diagnostics periods
        accounted = sum(int(counts[k]) for k in ('commands_taken', 'commands_superseded')) - before
        lost = int(np.count_nonzero(np.diff([m.sequence for _, m in forces]) != 1))
    finally:
        sim.send_signal(signal.SIGINT)
        sim.wait(15)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    print(f'quiet: real-time factor {quiet[0]:.3f} over {args.seconds:g} s')
    print(f'flood: {sent} commands in {args.seconds:g} s, real-time factor {flood_rtf:.3f}; '
          f'diagnostics: {accounted} taken or superseded, rejected {counts["commands_rejected"]}, '
          f'clamped {counts["commands_clamped"]}')
    print(f'flood_sent={sent} accounted={accounted} rtf_quiet={quiet[0]:.3f} '
          f'rtf_flood={flood_rtf:.3f} lost={lost}')
    return 0 if accounted == sent and lost == 0 else 1


def flood(domain, seconds, rate, sent, flooding):
    """In a process of its own: commands at rate per second for seconds."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('command_flooder', context=context)
    command = node.create_publisher(Float64, 'lapping/ultrasonic_amplitude', qos.COMMAND)
    while not command.get_subscription_count():
        time.sleep(0.05)
    time.sleep(1.0)
    command.publish(Float64(data=0.0))   # the first command: counted from here on
    time.sleep(1.0)
    count, start = 1, time.monotonic()
    flooding.set()
    while time.monotonic() - start < seconds:
        command.publish(Float64(data=VALUES[count % len(VALUES)]))
        count += 1
        if count % 100 == 0:
            time.sleep(max(0.0, start + count / rate - time.monotonic()))
    sent.value = count
    time.sleep(1.0)   # the last ones delivered
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def fit(received):
    wall = np.array([t for t, _ in received])
    sim = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in received])
    return float(np.polyfit(wall, sim, 1)[0])


def phase(forces, spin, seconds):
    start = len(forces)
    spin(seconds)
    return fit(forces[start:]), start, len(forces)


if __name__ == '__main__':
    raise SystemExit(main())
