"""Benchmark of the simulator node over real DDS: `python benchmarks/node_bench.py`.

Starts the installed `simulator` executable (found like `ros2 run` finds it) in a
subprocess on a private ROS domain and measures, in one run, with a probe node that
subscribes to the force and deflection topics like a recorder:

1. the node's CPU share at real-time factor 1 (from /proc/<pid>/stat), integrate_ahead
   off and on, alternated;
2. command-to-effect latency: wall time from publishing an amplitude command to
   receiving the first chunk that carries it (p50, p99 over --commands commands);
3. the highest real-time factor sustained with publishing at the default sample
   rate: the factor is raised at run time through the parameter service; a factor
   is sustained when simulated time (chunk stamps) advances at >= 95 % of it with
   no sequence gap on either topic; the ramp runs twice, with integrate_ahead off
   (every chunk integrated in the timer's callback) and on (the node's default);
4. before all that, in this process, where one chunk's time goes: the kernel, building
   its messages, serialising them (a 50x chunk of 0.5 s simulated at 0 and 10 N m);
5. and, on a simulator of its own in lockstep, what a step of the most chunks allowed
   (minutes of work) leaves responsive: how long a parameter get takes to be answered
   meanwhile, and how long the process takes to exit after SIGTERM.

With --live-view it measures only what the live view (default settings) costs the
simulator: the achieved real-time factor at 1x and 20x without a live_view process beside
it, with one, and with one serving a Foxglove client (tests/live_view/client.js under node,
decoding every channel; its npm libraries installed by tests/live_view), alternated round
by round, and the ratios.

Prints the figures, then one JSON line with all of them and the 1-minute load average
before and after.
"""

import argparse
from collections import namedtuple
import gc
import json
import os
import random
import signal
import struct
import subprocess
import sys
import tempfile
import time

from lapping_msgs.msg import LappingForce, MeshDeflection
from lapping_msgs.srv import Step
import numpy as np
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64

from common import cpu_seconds, executable, machine_load
from lapping_sim.bag.cdr import ENCAPSULATION_HEADER, header_sequence, header_sequence_offset
from lapping_sim.core.params import DEFAULT_PUBLISH_SAMPLE_RATE
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from lapping_sim.ros import topics
from lapping_sim.ros.messages import chunk_messages
from lapping_sim.ros.probe import ProbeNode

FACTORS = (1, 2, 5, 10, 15, 20, 25, 30, 40, 50, 60, 70, 80, 100)
STEP_CHUNKS, STEP_RTF = 10000, 50.0   # the long step: 5000 s simulated
Received = namedtuple('Received', 'wall stamp sequence sample_period amplitude')
SIMULATOR = '/simulator'   # the node benchmarked, started under this name


def received(wall, data):
    """A serialized LappingForce's stamp (s), sequence, sample_period and T_a: the three
    fields after its Header's sequence are float64s, 8-byte aligned like it."""
    offset, order = header_sequence_offset(data)
    sec, nanosec = struct.unpack_from(order + 'iI', data, ENCAPSULATION_HEADER)
    return Received(wall, sec + 1e-9 * nanosec, *struct.unpack_from(order + 'Qdd', data, offset))


class Probe(ProbeNode):
    """Subscribes to the force and deflection topics like a recorder; commands T_a; sets and
    reads the simulator's parameters."""

    def __init__(self, domain_id):
        super().__init__('node_bench_probe', domain_id, period=0.01)
        # Serialized messages, as the recorder takes them: decoding 1.5 MB of samples into
        # Python per chunk at 60x would cost this process a quarter of a core on the two
        # the node runs on. Kept: what each chunk's header says, not the chunk.
        self.forces, self.deflection_sequences = [], []
        self.node.create_subscription(
            LappingForce, topics.FORCE_TOPIC,
            lambda data: self.forces.append(received(time.monotonic(), data)), topics.DATA_QOS,
            raw=True)
        self.node.create_subscription(
            MeshDeflection, topics.DEFLECTION_TOPIC,
            lambda data: self.deflection_sequences.append(header_sequence(data)),
            topics.DATA_QOS, raw=True)
        self.command = self.node.create_publisher(Float64, topics.COMMAND_TOPIC,
                                                  topics.COMMAND_QOS)
        self.parameters = AsyncParameterClient(self.node, SIMULATOR)

    def wait_for(self, predicate, timeout):
        if not self.spin_until(predicate, timeout):
            raise TimeoutError('the simulator did not answer in time')

    def set(self, **values):
        future = self.parameters.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        self.wait_for(future.done, 30.0)
        results = future.result().results
        if not all(r.successful for r in results):
            raise RuntimeError(f'parameters refused: {[r.reason for r in results]}')

    def get(self, name):
        future = self.parameters.get_parameters([name])
        self.wait_for(future.done, 30.0)
        return parameter_value_to_python(future.result().values[0])


def profile_chunk(amplitude, seconds=0.5, rounds=5):
    """Median ms of the kernel, the message building and the serialisation of one chunk."""
    rig = LappingRig(load_preset())
    rig.amplitude = amplitude
    decimation, steps = rig.decimation_for(DEFAULT_PUBLISH_SAMPLE_RATE), rig.steps_for(seconds)
    # one untimed round: the first messages of a process cost several times a later one's
    # (measured 2.28 against 0.32 to 0.48 ms), which no node pays per chunk
    for message in chunk_messages(rig.advance(steps, decimation), 1,
                                  decimation * rig.grid.step_seconds, 'rig', rig.time):
        serialize_message(message)
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        chunk = rig.advance(steps, decimation)
        t1 = time.perf_counter()
        messages = chunk_messages(chunk, 1, decimation * rig.grid.step_seconds, 'rig', rig.time)
        t2 = time.perf_counter()
        for message in messages:
            serialize_message(message)
        times.append((t1 - t0, t2 - t1, time.perf_counter() - t2))
    return {name: round(1e3 * float(np.median([t[i] for t in times])), 3)
            for i, name in enumerate(('kernel_ms', 'messages_ms', 'serialize_ms'))}


def measure_cpu(probe, pid, seconds):
    probe.spin_for(1.0)
    cpu0, wall0 = cpu_seconds(pid), time.monotonic()
    probe.spin_for(seconds)
    return (cpu_seconds(pid) - cpu0) / (time.monotonic() - wall0)


def timer_jitter(period, seconds):
    """How late a plain sleep of one chunk period wakes on this machine: the floor under
    any latency a timer-driven node can show (virtual machines have pauses of tens of ms)."""
    late, end = [], time.monotonic() + seconds
    while time.monotonic() < end:
        start = time.monotonic()
        time.sleep(period)
        late.append(time.monotonic() - start - period)
    return np.array(late)


def measure_latency(probe, count, chunk_period):
    # the probe keeps every message; freeze them so its own collections do not pose as latency
    gc.collect()
    gc.freeze()
    latencies = []
    for i in range(count):
        value = 1.0 + 0.125 * (i % 64)   # exact in binary; consecutive values differ
        start = len(probe.forces)
        sent = time.monotonic()
        probe.command.publish(Float64(data=value))
        probe.wait_for(lambda value=value, start=start: any(
            r.amplitude == value for r in probe.forces[start:]), 10.0)
        arrived = next(r.wall for r in probe.forces[start:] if r.amplitude == value)
        latencies.append(arrived - sent)
        probe.spin_for(random.uniform(0.0, chunk_period))   # sample every phase of the timer
    return np.array(latencies)


def achieved_factor(probe, factor, window):
    probe.set(real_time_factor=float(factor))
    probe.spin_for(1.0)   # settle
    start, start_deflection = len(probe.forces), len(probe.deflection_sequences)
    probe.spin_for(window)
    received = probe.forces[start:]
    wall, sim = np.array([r.wall for r in received]), np.array([r.stamp for r in received])
    gaps = sum(sequence_gaps(s) for s in (
        [r.sequence for r in received], probe.deflection_sequences[start_deflection:]))
    if len(wall) < 3:
        return 0.0, gaps
    return float(np.polyfit(wall, sim, 1)[0]), gaps


def highest_factor(probe, factors, window, mode):
    """The factor ramp: the highest factor sustained before the first that is not."""
    best, tried = 0.0, []
    for factor in factors:
        achieved, gaps = achieved_factor(probe, factor, window)
        ok = achieved >= 0.95 * factor and gaps == 0
        tried.append({'factor': factor, 'achieved': round(achieved, 3), 'gaps': gaps})
        print(f'[{mode}] real-time factor {factor:g}: achieved {achieved:.3f}, sequence gaps '
              f'{gaps} -> {"sustained" if ok else "NOT sustained"}', flush=True)
        if not ok:
            break
        best = factor
    return best, tried


def long_step(domain_id, gets=20):
    """Parameter get round trips (s) during a long lockstep step, the wall s from SIGTERM to
    the exit of the process, and its exit status."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    log = tempfile.TemporaryFile('w+')
    proc = subprocess.Popen([executable('simulator'), '--ros-args', '-r', '__ns:=/stepping',
                             '-p', 'lockstep:=true', '-p', f'real_time_factor:={STEP_RTF}'],
                            env=env, stdout=log, stderr=log)
    probe = ProbeNode('node_bench_stepper', domain_id, period=0.01)
    try:
        stepper = probe.node.create_client(Step, '/stepping/lapping/step')
        parameters = AsyncParameterClient(probe.node, '/stepping/simulator')
        if not (probe.spin_until(stepper.service_is_ready, 60.0)
                and probe.spin_until(parameters.services_are_ready, 60.0)):
            raise TimeoutError('the stepping simulator did not come up')
        stepping = stepper.call_async(Step.Request(chunks=STEP_CHUNKS))
        answers = []
        for _ in range(gets):
            asked = time.monotonic()
            future = parameters.get_parameters(['real_time_factor'])
            if not probe.spin_until(future.done, 60.0):
                raise TimeoutError('no answer to a parameter get during the step')
            answers.append(time.monotonic() - asked)
        if stepping.done():
            raise RuntimeError('the step ended before it was measured')
        signalled = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        proc.wait(60)
        return np.array(answers), time.monotonic() - signalled, proc.returncode
    finally:
        probe.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        log.close()


REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIENT_JS = os.path.join(REPO, 'tests', 'live_view', 'client.js')


def npm_modules():
    """node_modules of the Foxglove client libraries tests/live_view installs (None: not
    installed; run tests/live_view once)."""
    root = os.environ.get('LAPPING_NPM_DIR') or os.path.expanduser(
        '~/.cache/lapping_sim/live_view_npm')
    modules = os.path.join(root, 'node_modules')
    return modules if os.path.isdir(os.path.join(modules, '@foxglove', 'ws-protocol')) else None


def start_live_view(probe, env, client):
    """A live_view beside the simulator, subscribed; with client, a Foxglove client
    (tests/live_view/client.js) reading and decoding every channel."""
    log = tempfile.NamedTemporaryFile('w+', suffix='.log')
    view = subprocess.Popen([executable('live_view'), '--ros-args', '-p', 'port:=0'], env=env,
                            stdout=log, stderr=subprocess.STDOUT)
    probe.wait_for(lambda: probe.node.count_subscribers(topics.FORCE_TOPIC) >= 2, 60.0)
    reader = None
    if client:
        probe.wait_for(lambda: ' on ws://' in open(log.name).read(), 60.0)
        url = open(log.name).read().split(' on ', 1)[1].split()[0]
        out = tempfile.NamedTemporaryFile(suffix='.json')
        reader = subprocess.Popen(['node', CLIENT_JS, url, out.name, 'sequences', '1000000000'],
                                  env=dict(env, NODE_PATH=client), stdin=subprocess.PIPE,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        probe.spin_for(1.0)   # connected and subscribed
    return view, reader, log


SIDES = {'without': 'without the live view', 'with': 'with the live view',
         'with_client': 'with the live view and a client'}


def live_view_cost(probe, env, factors=(1.0, 20.0), rounds=2, window=3.0):
    """{factor: {'without': [achieved, ...], 'with': [...], 'with_client': [...]}},
    alternated round by round."""
    client = npm_modules()
    sides = ('without', 'with') + (('with_client',) if client else ())
    if not client:
        print('the Foxglove client libraries are not installed (run tests/live_view once): '
              'measuring without a client only', flush=True)
    results = {factor: {side: [] for side in sides} for factor in factors}
    for factor in factors:
        for _ in range(rounds):
            for side in sides:
                started = (start_live_view(probe, env, client if side == 'with_client' else None)
                           if side != 'without' else None)
                try:
                    achieved, gaps = achieved_factor(probe, factor, window)
                finally:
                    for proc in (started or ())[:2]:
                        if proc is not None:
                            proc.send_signal(signal.SIGTERM)
                            proc.wait(30)
                results[factor][side].append(achieved)
                print(f'real-time factor {factor:g} {SIDES[side]}: achieved {achieved:.3f} '
                      f'(sequence gaps {gaps})', flush=True)
    return results


def run_live_view_cost(args):
    load_before = machine_load()
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain_id))
    proc = subprocess.Popen([executable('simulator'), '--ros-args',
                             '-r', f'__node:={SIMULATOR[1:]}'], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    probe = Probe(args.domain_id)
    try:
        probe.wait_for(lambda: len(probe.forces) > 10, 60.0)
        probe.wait_for(probe.parameters.services_are_ready, 30.0)
        results = live_view_cost(probe, env, window=args.window)
        ratios = {f'{f:g}': {side: round(float(np.mean(r[side]) / np.mean(r['without'])), 4)
                             for side in r if side != 'without'} for f, r in results.items()}
        for factor, ratio in ratios.items():
            print(f'real-time factor {factor}, achieved against without the live view: '
                  + ', '.join(f'{SIDES[side]} {v:.3f}' for side, v in ratio.items()))
        print(json.dumps({'live_view_ratio': ratios,
                          'achieved': {f'{f:g}': r for f, r in results.items()},
                          'load_before': load_before, 'load_after': machine_load()}))
        return 0
    finally:
        probe.close()
        stop_simulator(proc)


def stop_simulator(proc):
    """SIGINT, as Ctrl-C; a simulator still running 15 s later is killed."""
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(15)
    except subprocess.TimeoutExpired:
        proc.kill()


def sequence_gaps(sequences):
    """Places where a sequence number is not the one before plus 1 (-1: too few to tell)."""
    return int(np.sum(np.diff(sequences) != 1)) if len(sequences) > 1 else -1


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python benchmarks/node_bench.py',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--factors', default=','.join(map(str, FACTORS)),
                        help='real-time factors to try, in increasing order')
    parser.add_argument('--window', type=float, default=3.0, help='wall s per factor')
    parser.add_argument('--commands', type=int, default=100, help='latency samples')
    parser.add_argument('--cpu-seconds', type=float, default=5.0)
    parser.add_argument('--amplitude', type=float, default=0.0,
                        help='T_a, N m, commanded before the real-time factors are tried '
                             '(default 0, the rig default; 10 is impacting)')
    parser.add_argument('--domain-id', type=int, default=201 + os.getpid() % 31,
                        help='private ROS domain of the run (default: 201..231 by pid)')
    parser.add_argument('--live-view', action='store_true',
                        help='measure only the live view\'s cost to the simulator at 1x and 20x')
    args = parser.parse_args(argv)
    if args.live_view:
        return run_live_view_cost(args)
    load_before = machine_load()
    profile = {}
    for amplitude in (0.0, 10.0):
        profile[f'{amplitude:g}'] = figures = profile_chunk(amplitude)
        print(f'one 0.5 s chunk at T_a={amplitude:g} N m: kernel {figures["kernel_ms"]:.2f} ms, '
              f'messages {figures["messages_ms"]:.2f} ms, '
              f'serialise {figures["serialize_ms"]:.2f} ms')
    answers, stop_s, stop_status = long_step(args.domain_id)
    print(f'during a {STEP_CHUNKS}-chunk lockstep step: a parameter get answered in p50 '
          f'{1e3 * np.median(answers):.1f} ms, max {1e3 * answers.max():.1f} ms; SIGTERM to exit '
          f'{1e3 * stop_s:.0f} ms (exit status {stop_status})', flush=True)
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain_id))
    log = tempfile.TemporaryFile('w+')
    proc = subprocess.Popen([executable('simulator'), '--ros-args',
                             '-r', f'__node:={SIMULATOR[1:]}', '-p', 'real_time_factor:=1.0'],
                            env=env, stdout=log, stderr=log)
    probe = Probe(args.domain_id)
    try:
        probe.wait_for(lambda: len(probe.forces) > 10, 60.0)
        probe.wait_for(probe.parameters.services_are_ready, 30.0)
        chunk_period = probe.get('chunk_period')
        rate = 1.0 / probe.forces[-1].sample_period
        cpu = {}
        for ahead in (False, True, False, True):   # alternated: the load changes meanwhile
            probe.set(integrate_ahead=ahead)
            cpu.setdefault('ahead' if ahead else 'in_place', []).append(
                measure_cpu(probe, proc.pid, args.cpu_seconds / 2))
        cpu = {k: float(np.mean(v)) for k, v in cpu.items()}
        print(f'CPU at real-time factor 1: {100 * cpu["ahead"]:.1f} % of one core '
              f'({100 * cpu["in_place"]:.1f} % with integrate_ahead off)')
        jitter = timer_jitter(chunk_period, 3.0)
        print(f'this machine: a {1e3 * chunk_period:g} ms sleep wakes late by p99 '
              f'{1e3 * np.percentile(jitter, 99):.2f} ms, max {1e3 * jitter.max():.2f} ms')
        latency = measure_latency(probe, args.commands, chunk_period)
        p50, p99 = np.percentile(latency, 50), np.percentile(latency, 99)
        print(f'command-to-effect latency over {len(latency)} commands: p50 {1e3 * p50:.2f} ms, '
              f'p99 {1e3 * p99:.2f} ms, max {1e3 * latency.max():.2f} ms '
              f'(chunk period {1e3 * chunk_period:g} ms)')
        # the latency commands left T_a where they ended: measure the factors at the rig's
        # default (no impacts), the exact kernel's cost there being the steps alone
        probe.command.publish(Float64(data=args.amplitude))
        probe.spin_for(0.5)
        factors = [float(f) for f in args.factors.split(',')]
        best, tried = {}, {}
        for ahead in (False, True):   # the node's default, integrate_ahead true, last
            probe.set(integrate_ahead=ahead, real_time_factor=1.0)
            mode = 'ahead' if ahead else 'in_place'
            best[mode], tried[mode] = highest_factor(probe, factors, args.window, mode)
        print(f'highest real-time factor sustained: {best["ahead"]:g} (in place: '
              f'{best["in_place"]:g}; ratio {best["ahead"] / max(best["in_place"], 1e-9):.2f}; '
              f'publishing at {rate:.6g} Hz samples, T_a = {args.amplitude:g} N m)')
        print(json.dumps({'max_real_time_factor': best['ahead'],
                          'max_real_time_factor_in_place': best['in_place'],
                          'latency_p50_ms': round(1e3 * p50, 3),
                          'latency_p99_ms': round(1e3 * p99, 3),
                          'sleep_late_p99_ms': round(1e3 * np.percentile(jitter, 99), 3),
                          'sleep_late_max_ms': round(1e3 * jitter.max(), 3),
                          'chunk_period_ms': 1e3 * chunk_period,
                          'cpu_share_at_real_time': round(cpu['ahead'], 4),
                          'cpu_share_at_real_time_in_place': round(cpu['in_place'], 4),
                          'sample_rate_hz': rate,
                          'step_parameter_get_p50_ms': round(1e3 * np.median(answers), 3),
                          'step_parameter_get_max_ms': round(1e3 * answers.max(), 3),
                          'step_sigterm_exit_ms': round(1e3 * stop_s, 1),
                          'chunk_profile': profile, 'factors': tried,
                          'load_before': load_before, 'load_after': machine_load()}))
        return 0
    finally:
        probe.close()
        stop_simulator(proc)
        if proc.returncode != 0:
            log.seek(0)
            print(f'simulator exited with {proc.returncode}:', log.read()[-2000:], file=sys.stderr)
        log.close()


if __name__ == '__main__':
    sys.exit(main())
