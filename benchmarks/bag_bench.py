"""Benchmark of the bag layer: `python benchmarks/bag_bench.py [--messages N] [--no-live]`.

1. The writer in process: LappingForce-sized messages (200 float64 samples, a noisy
   sine like the rig's force), chunk closed every 100 messages (the recorder's
   flush_period at the default 100 chunks/s), zstd and no compression: sustained
   MB/s of message bytes, messages/s, bytes on disk. No ROS involved.
2. If the simulator executable is installed: simulator and recorder as `ros2 run`
   starts them, at the simulator's default rate, on a ROS domain no process uses;
   the recorder's CPU share (fraction of one core, from /proc) over a steady
   window, and what it received and missed; how far past its SIGINT the bag goes
   (publish time of its last message less the time of the signal: the recorder's
   reaction); and, from a second recorder beside it killed with SIGKILL at the same
   moment and repaired with `lapping-bag recover`, how much a kill costs (the time of
   the kill less the log time of the last message kept: at most flush_period, 1 s, on
   an idle machine).

The last line printed is one JSON object with every figure and the 1-minute load average
before and after the run.
"""

import argparse
import glob
import json
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time

from mcap.reader import make_reader
import numpy as np

from common import cpu_seconds, executable, machine_load
from lapping_sim.bag.cdr import header_sequence_offset
from lapping_sim.bag.metadata import BagMetadata
from lapping_sim.bag.replay import read_messages
from lapping_sim.bag.writer import BagWriter
from lapping_sim.cli.processes import LaunchError
from lapping_sim.interface import FORCE_TOPIC, TOPIC_TYPES, absolute
from lapping_sim.ros.probe import ProbeNode

T0 = 1_700_000_000_000_000_000
TOPIC = absolute(FORCE_TOPIC)   # as the recorder records it


def lapping_force_cdr(sequence, force, frame_id='lapping_rig', stamp_ns=0, stats=(0.0,) * 4,
                      impacts=(0, 0), sample_period=5e-5, amplitude=10.0):
    """A lapping_msgs/msg/LappingForce serialized as ROS 2 does (XCDR1 little endian)."""
    out = bytearray(b'\x00\x01\x00\x00')

    def pad(n):
        out.extend(b'\x00' * (-(len(out) - 4) % n))

    name = frame_id.encode() + b'\x00'
    out += struct.pack('<iII', stamp_ns // 10**9, stamp_ns % 10**9, len(name)) + name
    pad(8)
    out += struct.pack('<Qdd', sequence, sample_period, amplitude)
    out += struct.pack('<I', len(force))
    if len(force):
        pad(8)
        out += np.asarray(force, dtype='<f8').tobytes()
    pad(8)
    out += struct.pack('<4d2I', *stats, *impacts)
    return bytes(out)


def writer_throughput(directory, compression, messages=50000, samples=200, flush_every=100):
    """Samples: a sine plus noise, close to incompressible (the worst case for zstd's cost)."""
    rng = np.random.default_rng(1)
    k = np.arange(samples)
    pool = [lapping_force_cdr(0, 300 * np.sin(0.0329 * (k + i * samples))
                              + rng.normal(0, 5, samples),
                              stats=(420.0, 210.0, -1e-6, 4e-6), impacts=(3, 1))
            for i in range(200)]
    offset, _ = header_sequence_offset(pool[0])
    path = os.path.join(directory, f'bench_{compression}')
    bag = BagWriter(path, compression=compression).start()
    bag.register(TOPIC, TOPIC_TYPES[FORCE_TOPIC])
    payload = 0
    start = time.perf_counter()
    for i in range(1, messages + 1):
        data = bytearray(pool[i % len(pool)])
        data[offset:offset + 8] = struct.pack('<Q', i)
        payload += len(data)
        t = T0 + i * 10_000_000
        bag.add(TOPIC, bytes(data), t, t)
        if i % flush_every == 0:
            bag.flush()
    bag.finish()
    seconds = time.perf_counter() - start
    on_disk = bag.closed_bytes
    shutil.rmtree(path)
    return {'messages': messages, 'message_bytes': len(pool[0]), 'seconds': seconds,
            'mb_per_s': payload / seconds / 1e6, 'messages_per_s': messages / seconds,
            'bytes_on_disk': on_disk, 'compression_ratio': payload / on_disk}


def last_publish_time(bag_dir):
    """ns, wall clock: the latest publish time (the writer's source timestamp) in a bag."""
    latest = 0
    for path in glob.glob(os.path.join(bag_dir, '*.mcap')):
        with open(path, 'rb') as f:
            latest = max([latest] + [m.publish_time for _, _, m in make_reader(f).iter_messages()])
    return latest


def free_domain(candidates=range(233 - 1, 200, -1)):
    """A ROS domain in which no participant shows up within a second."""
    for domain in candidates:
        probe = ProbeNode('bench_probe', domain)
        probe.spin_for(1.0)
        others = [n for n, _ in probe.node.get_node_names_and_namespaces() if n != 'bench_probe']
        probe.close()
        if not others:
            return domain
    raise RuntimeError('no free ROS domain found')


def recorder_cpu(directory, window=10.0, write=print):
    try:
        simulator, recorder = executable('simulator'), executable('recorder')
    except LaunchError as error:
        return {'skipped': str(error)}
    env = dict(os.environ, ROS_DOMAIN_ID=str(free_domain()), PYTHONUNBUFFERED='1')
    bag_dir = os.path.join(directory, 'live')
    killed_dir = os.path.join(directory, 'killed')
    logs = {n: open(os.path.join(directory, f'{n}.log'), 'w+')
            for n in ('sim', 'rec', 'rec_out', 'killed')}
    sim = subprocess.Popen([simulator], env=env, stdout=logs['sim'], stderr=subprocess.STDOUT)
    rec = subprocess.Popen([recorder, '--ros-args', '-p', f'output:={bag_dir}'], env=env,
                           stdout=logs['rec_out'], stderr=logs['rec'])
    killed = subprocess.Popen([recorder, '--ros-args', '-p', f'output:={killed_dir}',
                               '-r', '__node:=killed_recorder'], env=env,
                              stdout=logs['killed'], stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and f'recording {TOPIC}' not in open(
                logs['rec'].name).read():
            if rec.poll() is not None or sim.poll() is not None:
                return {'skipped': 'simulator or recorder exited early'}
            time.sleep(0.2)
        time.sleep(3.0)   # steady state
        c0, s0, w0 = cpu_seconds(rec.pid), cpu_seconds(sim.pid), time.monotonic()
        time.sleep(window)
        c1, s1, w1 = cpu_seconds(rec.pid), cpu_seconds(sim.pid), time.monotonic()
    finally:
        signalled = time.time_ns()
        for proc, sig in ((killed, signal.SIGKILL), (rec, signal.SIGINT), (sim, signal.SIGINT)):
            if proc.poll() is None:
                proc.send_signal(sig)
        for proc in (killed, rec, sim):
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                proc.kill()
        for f in logs.values():
            f.close()
    report = open(logs['rec_out'].name).read()
    write(report.strip())
    meta = BagMetadata.load(bag_dir)
    force = meta.topics.get(TOPIC)
    subprocess.run([executable('lapping-bag'), 'recover', killed_dir], capture_output=True,
                   check=True, timeout=300)
    killed_kept = list(read_messages(killed_dir, {TOPIC}))
    return {'recorder_cpu_share': (c1 - c0) / (w1 - w0),
            'simulator_cpu_share': (s1 - s0) / (w1 - w0),
            'window_s': w1 - w0, 'bag_messages': meta.message_count,
            'bag_seconds': meta.duration / 1e9,
            'force_messages_per_s': force.message_count / (meta.duration / 1e9) if force else 0,
            'bag_bytes_per_s': sum(os.path.getsize(os.path.join(bag_dir, f.path))
                                   for f in meta.files) / (meta.duration / 1e9),
            'missed': sum(int(line.split('missed ')[1].split()[0]) for line in report.splitlines()
                          if 'missed ' in line),
            'past_sigint_ms': (last_publish_time(bag_dir) - signalled) / 1e6,
            'sigkill_loss_s': (signalled - max(t for _, t, _ in killed_kept)) / 1e9}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--messages', type=int, default=50000)
    parser.add_argument('--no-live', action='store_true', help='skip the simulator + recorder run')
    parser.add_argument('--window', type=float, default=10.0, help='s of CPU measurement')
    args = parser.parse_args(argv)
    results = {'load_before': machine_load()}
    with tempfile.TemporaryDirectory(prefix='lapping_bag_bench_') as directory:
        for compression in ('zstd', 'none'):
            r = results[f'writer_{compression}'] = writer_throughput(directory, compression,
                                                                     args.messages)
            print(f'writer, {compression} (noisy synthetic samples): {r["mb_per_s"]:.1f} MB/s, '
                  f'{r["messages_per_s"]:.0f} messages/s ({r["message_bytes"]} B each), '
                  f'{r["bytes_on_disk"] / 1e6:.1f} MB on disk, ratio {r["compression_ratio"]:.2f}',
                  flush=True)
        if not args.no_live:
            r = results['recorder_live'] = recorder_cpu(directory, args.window)
            if 'skipped' in r:
                print(f'recorder live: skipped ({r["skipped"]})')
            else:
                print(f'recorder at the default rig rate: {100 * r["recorder_cpu_share"]:.1f} % '
                      f'of one core (simulator {100 * r["simulator_cpu_share"]:.1f} %), '
                      f'{r["force_messages_per_s"]:.0f} force messages/s, '
                      f'{r["bag_bytes_per_s"] / 1e3:.0f} kB/s to disk, missed {r["missed"]}; '
                      f'the bag ends {r["past_sigint_ms"]:.0f} ms after SIGINT; a SIGKILL lost '
                      f'the last {r["sigkill_loss_s"]:.2f} s', flush=True)
    results['load_after'] = machine_load()
    print(json.dumps(results))
    return 0


if __name__ == '__main__':
    sys.exit(main())
