"""Benchmark of the simulator's command path under a flood: `python benchmarks/command_flood.py`.

Starts the installed `simulator` (real-time factor 1) on a private ROS domain and measures,
side by side in one run, the achieved real-time factor (slope of chunk stamps against
their wall time of reception) over --seconds quiet and over --seconds of commands at
--rate per second (NaN, inf, -1, 1e300, 1e-320 and valid values), the chunks lost, and
whether /diagnostics accounts for every command sent (taken + superseded). Prints one
line per phase, then `flood_sent=... accounted=... rtf_quiet=... rtf_flood=... lost=...`
with the 1-minute load average before and after.
"""

import argparse
import math
import multiprocessing
import os
import signal
import subprocess
import time

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import LappingForce
import numpy as np
from std_msgs.msg import Float64

from common import executable, load_fields, machine_load
from lapping_sim.ros import topics
from lapping_sim.ros.probe import ProbeNode

VALUES = (math.nan, math.inf, -1.0, 1e300, 1e-320, 5.0, 12.0)
COUNTED = ('commands_taken', 'commands_superseded')   # every command sent is one of these


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--seconds', type=float, default=10.0)
    parser.add_argument('--rate', type=float, default=10_000.0, help='commands per second')
    parser.add_argument('--domain', type=int, default=205)
    args = parser.parse_args(argv)
    load_before = machine_load()
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain))
    sim = subprocess.Popen([executable('simulator'), '--ros-args', '-p', 'real_time_factor:=1.0'],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    probe = ProbeNode('command_flood', args.domain, period=0.01)
    forces, counts = [], {}
    probe.node.create_subscription(LappingForce, topics.FORCE_TOPIC,
                                   lambda m: forces.append((time.monotonic(), m)),
                                   topics.DATA_QOS)
    probe.node.create_subscription(
        DiagnosticArray, topics.DIAGNOSTICS_TOPIC, lambda m: counts.update(
            {kv.key: kv.value for s in m.status if s.name.endswith('simulator: rig')
             for kv in s.values}), topics.DIAGNOSTICS_QOS)
    try:
        probe.spin_until(lambda: forces and 'commands_taken' in counts, math.inf)
        probe.spin_for(3.0)
        quiet = phase(forces, probe.spin_for, args.seconds)
        before = sum(int(counts[k]) for k in COUNTED)
        spawn = multiprocessing.get_context('spawn')
        sent, flooding = spawn.Value('q', 0), spawn.Event()
        flooder = spawn.Process(target=flood, args=(args.domain, args.seconds, args.rate, sent,
                                                     flooding))
        flooder.start()   # its own process: the probe here only receives
        probe.spin_until(flooding.is_set, math.inf)
        start = len(forces)
        probe.spin_for(args.seconds)
        # spin while the flooder finishes: a bare join would leave the chunks unread
        probe.spin_until(lambda: not flooder.is_alive(), 60)
        flooder.join()
        sent = sent.value
        flood_rtf = fit(forces[start:])
        probe.spin_for(3.0)   # the last commands and two /diagnostics periods
        accounted = sum(int(counts[k]) for k in COUNTED) - before
        lost = int(np.count_nonzero(np.diff([m.sequence for _, m in forces]) != 1))
    finally:
        sim.send_signal(signal.SIGINT)
        sim.wait(15)
        probe.close()
    print(f'quiet: real-time factor {quiet[0]:.3f} over {args.seconds:g} s')
    print(f'flood: {sent} commands in {args.seconds:g} s, real-time factor {flood_rtf:.3f}; '
          f'diagnostics: {accounted} taken or superseded, rejected {counts["commands_rejected"]}, '
          f'clamped {counts["commands_clamped"]}')
    print(f'flood_sent={sent} accounted={accounted} rtf_quiet={quiet[0]:.3f} '
          f'rtf_flood={flood_rtf:.3f} lost={lost} {load_fields(load_before)}')
    return 0 if accounted == sent and lost == 0 else 1


def flood(domain, seconds, rate, sent, flooding):
    """In a process of its own: commands at rate per second for seconds."""
    probe = ProbeNode('command_flooder', domain)
    command = probe.node.create_publisher(Float64, topics.COMMAND_TOPIC, topics.COMMAND_QOS)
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
    probe.close()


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
