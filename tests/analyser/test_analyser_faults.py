"""The analyser (and recorder) under faults, live: separate processes over real DDS.

- A deliberately slow classification (classify_delay, the analyser's test-only parameter
  that sleeps in its worker thread after each classification): every chunk is still
  received, verdicts are skipped and counted, nothing is lost without a count.
- The simulator killed with SIGKILL under a running analyser and recorder: WARN on
  /diagnostics within the configured time, a stale verdict replaces the latched one,
  and a restarted simulator is a restart, not a gap, after which all is OK again.
"""

import signal
import subprocess
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import RegimeClassification
from lapping_msgs.srv import Step

from lapping_sim.ros.topics import REGIME_QOS
from ros_run import Probe, domain_for, start_node

DOMAIN_ID = domain_for('analyser_faults')
STALE_TIMEOUT = 1.5   # s, given to analyser and recorder
OK, WARN = 0, 1   # diagnostic_msgs/DiagnosticStatus levels


class Rig(Probe):
    """Node processes of one test and a probe node that watches regime and diagnostics."""

    def __init__(self, tmp_path):
        super().__init__('faults_test', DOMAIN_ID)
        self.tmp_path, self.procs = tmp_path, {}
        self.verdicts, self.status, self.changes = [], {}, []
        self.node.create_subscription(RegimeClassification, 'lapping/regime', self.verdicts.append,
                                      REGIME_QOS)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.on_diagnostics, 10)

    def on_diagnostics(self, message):
        for s in message.status:
            level = s.level[0] if isinstance(s.level, bytes) else s.level
            values = {kv.key: kv.value for kv in s.values}
            self.status[s.name] = (level, s.message, values, s.hardware_id)
            self.changes.append((time.monotonic(), s.name, level))

    def start(self, name, executable, *params):
        with open(self.tmp_path / f'{name}.log', 'w') as log:
            self.procs[name] = start_node(executable, log,
                                          *(arg for p in params for arg in ('-p', p)),
                                          domain_id=DOMAIN_ID)

    def level(self, name):
        return self.status.get(name, (None,))[0]

    def report(self):
        return [(n, s[:2]) for n, s in self.status.items() if "force" in n], [
            (v.regime_name, v.evidence[:60]) for v in self.verdicts[-2:]]

    def close(self):
        for name, proc in self.procs.items():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
                try:
                    proc.wait(15)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(5)
        super().close()


@pytest.fixture
def rig(tmp_path):
    r = Rig(tmp_path)
    yield r
    r.close()


def test_a_slow_classification_skips_verdicts_and_loses_no_chunk(rig):
    rig.start('simulator', 'simulator', 'lockstep:=true')
    rig.start('analyser', 'analyser', 'classify_delay:=1.5')
    step = rig.node.create_client(Step, 'lapping/step')
    assert rig.spin_until(lambda: step.service_is_ready()
                          and rig.node.count_subscribers('lapping/poincare') >= 1
                          and 'analyser: classification' in rig.status)
    rig.spin_until(lambda: False, timeout=3.5)   # discovery heartbeat: see test_analyser_node
    chunks = 0
    for _ in range(16):      # 8 s of simulated time at about real time: a verdict due every 0.5 s
        future = step.call_async(Step.Request(chunks=50))
        assert rig.spin_until(future.done) and future.result().success
        chunks = future.result().sequence
        rig.spin_until(lambda: False, timeout=0.5)
    # the worker finishes what it has; then every due verdict is published or skipped
    counts = lambda: rig.status['analyser: classification'][2]
    received = lambda: rig.status['analyser: /lapping/poincare'][2]['received']
    assert rig.spin_until(lambda: received() == '800' and int(counts()['verdicts_published']) + int(
        counts()['verdicts_skipped']) == int(counts()['verdicts_due']), timeout=20), rig.status
    assert chunks == 800
    for topic in ('/lapping/force', '/lapping/deflection', '/lapping/poincare'):
        level, text, values, hardware = rig.status[f'analyser: {topic}']
        assert (values['received'], values['dropped']) == ('800', '0'), (topic, values)
        assert hardware == 'lapping_rig'
    values = counts()
    assert int(values['verdicts_due']) == 15 and int(values['verdicts_skipped']) >= 3, values
    assert float(values['classify_ms_max']) >= 1500
    published = [v for v in rig.verdicts if not v.evidence.startswith('stale')]
    assert len(published) == int(values['verdicts_published'])
    assert rig.procs['analyser'].poll() is None


def test_a_killed_simulator_is_noticed_and_a_restarted_one_recovers(rig):
    sim = ('simulator', 'simulator', 'real_time_factor:=1.0')
    rig.start(*sim)
    rig.start('analyser', 'analyser', f'stale_timeout:={STALE_TIMEOUT}')
    rig.start('recorder', 'recorder', f'output:={rig.tmp_path / "bag"}',
              f'stale_timeout:={STALE_TIMEOUT}')
    force = '/lapping/force'
    # the recorder's row is OK too before its first message: it must have taken some
    recording = lambda: int(rig.status.get(f'recorder: {force}', (0, '', {}))[2].get(
        'received', 0)) > 0
    healthy = lambda: (rig.level('analyser: classification') == OK
                       and rig.level(f'analyser: {force}') == OK
                       and rig.level(f'recorder: {force}') == OK and recording()
                       and rig.verdicts and rig.verdicts[-1].regime_name == 'no separation')
    assert rig.spin_until(healthy, timeout=90), rig.report()
    rig.procs['simulator'].send_signal(signal.SIGKILL)
    rig.procs['simulator'].wait(10)
    killed = time.monotonic()
    stale = lambda: all(rig.level(n) == WARN for n in (
        'analyser: classification', f'analyser: {force}', f'recorder: {force}'))
    assert rig.spin_until(stale, timeout=15), rig.report()
    # the latest report period (1 s) and a loaded machine on top of the configured time
    first_warn = min(t for t, name, level in rig.changes if name == f'analyser: {force}'
                     and level == WARN and t >= killed)
    assert first_warn - killed < STALE_TIMEOUT + 2.0
    # the stale verdict is published before the first stale report, but on another topic,
    # so it may be taken after it
    rig.spin_until(lambda: rig.verdicts[-1].regime_name != 'no separation', timeout=3)
    latched = rig.verdicts[-1]
    seen = [(v.header.stamp.sec, v.header.stamp.nanosec, v.regime_name, v.evidence[:60])
            for v in rig.verdicts]
    assert latched.regime == RegimeClassification.REGIME_INSUFFICIENT_DATA, seen
    assert 'stale' in latched.evidence
    assert 'stale' in rig.status[f'recorder: {force}'][1]

    rig.start(*sim)          # a new simulator: sequence and simulated time from the start
    assert rig.spin_until(healthy, timeout=90), rig.report()
    assert rig.verdicts[-1].header.stamp.sec < 60        # the new rig's time, not the old one's
    # healthy may come from a status sent before the restart was counted: wait for the next
    counted = lambda: all(int(rig.status[n][2].get('restarts', 0)) > 0
                          for n in (f'analyser: {force}', f'recorder: {force}'))
    rig.spin_until(counted, timeout=5)
    for name in (f'analyser: {force}', f'recorder: {force}'):
        level, text, values, _ = rig.status[name]
        assert values.get('restarts') == '1', (name, values)
        assert values.get('dropped', values.get('missed')) == '0', (name, values)
