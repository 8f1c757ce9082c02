"""Helpers of the bag tests: processes started as `ros2 run` would, a probe node that reads
the recorder's /diagnostics, and two independent readers.

Readers: rosbags (rosbags.rosbag2.Reader, a typestore with the project's types registered
from their .msg files) and the mcap library (make_reader + mcap_ros2's decoder, which
decodes with the schema text stored in the file). Neither shares code with the writer.

Each test session uses its own ROS domain (ros_run.DOMAIN_RANGES) so that other ROS
processes (other test suites running at the same time) cannot interfere.
"""

import ctypes
import glob
import io
import json
import os
import signal
import struct
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from lapping_sim.ros.topics import DIAGNOSTICS_QOS, DIAGNOSTICS_TOPIC
from ros_run import Probe, domain_for, find_executable, node_env

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
MSG_DIR = os.path.join(REPO, 'src', 'lapping_msgs', 'msg')
DOMAIN_ID = int(os.environ.get('LAPPING_BAG_TEST_DOMAIN_ID', 0)) or domain_for('bag')
DATA_TOPICS = ['/lapping/force', '/lapping/deflection', '/lapping/poincare']


class Proc:
    """A subprocess with stdout and stderr in files under a test's tmp_path."""

    def __init__(self, args, log_dir, name, preexec_fn=None, env=None):
        self.stdout_path = os.path.join(log_dir, f'{name}.out')
        self.stderr_path = os.path.join(log_dir, f'{name}.err')
        self._out, self._err = open(self.stdout_path, 'w'), open(self.stderr_path, 'w')
        self.proc = subprocess.Popen(args, env=env or node_env(DOMAIN_ID), stdout=self._out,
                                     stderr=self._err, preexec_fn=preexec_fn)

    @property
    def pid(self):
        return self.proc.pid

    def alive(self):
        return self.proc.poll() is None

    def send(self, sig):
        if self.alive():
            self.proc.send_signal(sig)

    def wait(self, timeout=30):
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(5)
            raise

    def stop(self, sig=signal.SIGINT, timeout=30):
        self.send(sig)
        rc = self.wait(timeout)
        self.close()
        return rc

    def close(self):
        if self.alive():
            self.proc.kill()
            self.proc.wait(5)
        self._out.close()
        self._err.close()

    def stdout(self):
        with open(self.stdout_path) as f:
            return f.read()

    def stderr(self):
        with open(self.stderr_path) as f:
            return f.read()

    def wait_for_output(self, text, timeout=60, stream='stderr'):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in (self.stderr() if stream == 'stderr' else self.stdout()):
                return True
            if not self.alive():
                return text in (self.stderr() if stream == 'stderr' else self.stdout())
            time.sleep(0.05)
        return False


class FrozenMainThread:
    """Holds a process's main thread in a ptrace stop while its other threads (the DDS
    middleware's) run on: messages reach its subscription queues, and are acknowledged to
    their writers, but its executor takes none. SIGSTOP cannot do this, since it stops every
    thread, and a transport may then drop what arrives, for the writer to resend only at its
    next heartbeat (3 s in Fast DDS). A process-directed signal sent meanwhile goes to a
    running thread (the kernel skips stopped ones), so it is pending when the main thread
    is released."""

    PTRACE_DETACH, PTRACE_SEIZE, PTRACE_INTERRUPT = 17, 0x4206, 0x4207
    WALL = 0x40000000

    def __init__(self, pid):
        self.pid = pid
        self.libc = ctypes.CDLL(None, use_errno=True)
        self.libc.ptrace.argtypes = [ctypes.c_long, ctypes.c_long, ctypes.c_void_p,
                                     ctypes.c_void_p]

    def _ptrace(self, request, data=None):
        if self.libc.ptrace(request, self.pid, None, data) != 0:
            raise OSError(ctypes.get_errno(), f'ptrace({request:#x}, {self.pid})')

    def __enter__(self):
        self._ptrace(self.PTRACE_SEIZE)
        self._ptrace(self.PTRACE_INTERRUPT)
        _, status = os.waitpid(self.pid, self.WALL)
        assert os.WIFSTOPPED(status), f'main thread of {self.pid} not stopped: {status:#x}'
        return self

    def __exit__(self, *exc):
        self._ptrace(self.PTRACE_DETACH)


def start_recorder(tmp_path, output, *params, name='recorder', preexec_fn=None):
    args = [find_executable('lapping_sim', 'recorder'), '--ros-args', '-p', f'output:={output}']
    for p in params:
        args += ['-p', p]
    return Proc(args, str(tmp_path), name, preexec_fn=preexec_fn)


def start_publisher(tmp_path, *args, name='publisher'):
    return Proc([sys.executable, os.path.join(HERE, 'publisher.py'), *args], str(tmp_path), name)


def published_report(publisher):
    """The JSON line the publisher prints at exit: {"published": ..., "acknowledged": ...}."""
    for line in publisher.stdout().splitlines():
        if line.startswith('{'):
            return json.loads(line)
    raise AssertionError(f'publisher printed no counts:\n{publisher.stdout()}\n'
                         f'{publisher.stderr()}')


def published_counts(publisher):
    return published_report(publisher)['published']


class RecorderReports(Probe):
    """A probe node on DOMAIN_ID that keeps the recorder's latest /diagnostics row per topic,
    and every ERROR status reported (name, message)."""

    def __init__(self):
        super().__init__('bag_test_reports', DOMAIN_ID)
        self.rows, self.errors = {}, []
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self.on_report,
                                      DIAGNOSTICS_QOS)

    def on_report(self, message):
        for status in message.status:
            self.rows[status.name] = {kv.key: kv.value for kv in status.values}
            if status.level == DiagnosticStatus.ERROR:
                self.errors.append((status.name, status.message))

    def received(self, topic):
        return int(self.rows.get(f'recorder: {topic}', {}).get('received', 0))

    def wait_received(self, counts):
        """Until the recorder reports having taken at least counts[topic] of each topic."""
        assert self.spin_until(lambda: all(self.received(t) >= n for t, n in counts.items())), \
            f'the recorder did not report taking {counts}: {self.rows}'


def reliable_counts(published):
    """The published counts of the topics whose delivery is promised (/clock's is not)."""
    return {topic: n for topic, n in published.items() if topic != '/clock'}


def typestore():
    """rosbags' Kilted typestore plus the project's types from their .msg files."""
    store = get_typestore(Stores.ROS2_KILTED)
    types = {}
    for path in sorted(glob.glob(os.path.join(MSG_DIR, '*.msg'))):
        name = os.path.splitext(os.path.basename(path))[0]
        with open(path) as f:
            types.update(get_types_from_msg(f.read(), f'lapping_msgs/msg/{name}'))
    store.register(types)
    return store


def read_rosbags(bag_dir):
    """{topic: [(log_time, decoded message)]} and the connections, read with rosbags."""
    store = typestore()
    out = {}
    with Reader(bag_dir) as reader:
        connections = {c.topic: c for c in reader.connections}
        for conn, log_time, raw in reader.messages():
            out.setdefault(conn.topic, []).append(
                (log_time, store.deserialize_cdr(raw, conn.msgtype)))
    return out, connections


def read_mcap(path):
    """{topic: [(log_time, decoded message)]} and the summary of one MCAP file, read with the
    mcap library and mcap_ros2's decoder (types from the schema text in the file)."""
    out = {}
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        header = reader.get_header()
        for _, channel, message, decoded in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out, summary, header


def sequences(messages):
    return [m.sequence for _, m in messages]


def sequences_on_disk(path, topic='/lapping/force'):
    """The sequence numbers of topic in an MCAP file a recorder is writing, up to where it
    has written so far (its last chunk may be half written: the read stops there)."""
    if not os.path.exists(path):
        return []
    with open(path, 'rb') as f:
        reader = NonSeekingReader(io.BytesIO(f.read()), decoder_factories=[DecoderFactory()])
    found = []
    try:
        for _, channel, _, decoded in reader.iter_decoded_messages(log_time_order=False):
            if channel.topic == topic:
                found.append(decoded.sequence)
    except (EndOfFile, McapError, struct.error):   # the end of what is written
        pass
    return found
