"""The analyser (and recorder) under faults, live: separate processes over real DDS.

- A deliberately slow classification (classify_delay, the analyser's test-only parameter
  that sleeps in its worker thread after each classification): every chunk is still
  received, verdicts are skipped and counted, nothing is lost without a count.
- The simulator killed with SIGKILL under a running analyser and recorder: WARN on
  /diagnostics once silent for the configured time, a stale verdict replaces the latched one,
  and a restarted simulator that waits for both is a restart, not a gap, after which all is
  OK again (one that does not wait may publish before they hear it: that would be missed).
"""

import signal
import time

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import RegimeClassification
from lapping_msgs.srv import Step
import pytest

from lapping_sim.ros.topics import REGIME_QOS
from ros_run import Probe, domain_for, start_node, stop_process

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
            self.changes.append((time.monotonic(), s.name, level, values.get('silent_s')))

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
        for proc in self.procs.values():
            stop_process(proc)
        super().close()


@pytest.fixture
def rig(tmp_path):
    r = Rig(tmp_path)
    yield r
    r.close()


def test_a_slow_classification_skips_verdicts_and_loses_no_chunk(rig):
    rig.start('simulator', 'simulator', 'lockstep:=true', 'wait_for_subscribers:=1')
    rig.start('analyser', 'analyser', 'classify_delay:=1.5', 'diagnostics_period:=0.1')
    step = rig.node.create_client(Step, 'lapping/step')
    assert rig.spin_until(lambda: step.service_is_ready()
                          and 'analyser: classification' in rig.status), (
        step.service_is_ready(), rig.status)

    def counts():
        return rig.status['analyser: classification'][2]

    def received(topic):
        return int(rig.status.get(f'analyser: {topic}', (0, '', {}))[2].get('received', 0))
    # 8 s of simulated time, 0.5 s a step (the start gate holds the first until the analyser
    # listens), each step taken in before the next, so that no burst outruns the queues: a
    # verdict comes due with every step, far faster than one 1.5 s classification
    for _ in range(16):
        future = step.call_async(Step.Request(chunks=50))
        assert rig.spin_until(future.done) and future.result().success
        sequence = future.result().sequence
        assert rig.spin_until(lambda sequence=sequence: min(
            received('/lapping/force'), received('/lapping/deflection')) >= sequence), rig.status
    assert sequence == 800

    def worked_off():   # every chunk in; every due verdict then published or skipped
        return rig.status['analyser: /lapping/poincare'][2]['received'] == '800' and (
            int(counts()['verdicts_published']) + int(counts()['verdicts_skipped'])
            == int(counts()['verdicts_due']))
    assert rig.spin_until(worked_off), rig.status
    for topic in ('/lapping/force', '/lapping/deflection', '/lapping/poincare'):
        level, text, values, hardware = rig.status[f'analyser: {topic}']
        assert (values['received'], values['dropped']) == ('800', '0'), (topic, values)
        assert hardware == 'lapping_rig'
    values = counts()
    assert int(values['verdicts_due']) == 15 and int(values['verdicts_skipped']) >= 1, values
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
    def recording():   # the recorder's row is OK before its first message: it must have some
        return int(rig.status.get(f'recorder: {force}', (0, '', {}))[2].get('received', 0)) > 0

    def healthy():
        return (rig.level('analyser: classification') == OK
                and rig.level(f'analyser: {force}') == OK
                and rig.level(f'recorder: {force}') == OK and recording()
                and rig.verdicts and rig.verdicts[-1].regime_name == 'no separation')

    def stale():
        return all(rig.level(n) == WARN for n in (
            'analyser: classification', f'analyser: {force}', f'recorder: {force}'))
    assert rig.spin_until(healthy, timeout=90), rig.report()
    rig.procs['simulator'].send_signal(signal.SIGKILL)
    rig.procs['simulator'].wait(10)
    killed = time.monotonic()
    assert rig.spin_until(stale), rig.report()
    # not before the configured silence (how long after it: one report period, load aside)
    first_warns = {}
    for t, name, level, silent in rig.changes:
        if t >= killed and level == WARN and name.endswith(force):
            first_warns.setdefault(name, silent)
    assert set(first_warns) == {f'analyser: {force}', f'recorder: {force}'}, rig.changes[-6:]
    # silent_s is rounded to 0.1 s, so a silence just past the limit reads as the limit
    assert all(float(s) >= STALE_TIMEOUT for s in first_warns.values()), first_warns
    # the stale verdict is published before the first stale report, but on another topic,
    # so it may be taken after it
    assert rig.spin_until(lambda: rig.verdicts[-1].regime_name != 'no separation')
    latched = rig.verdicts[-1]
    seen = [(v.header.stamp.sec, v.header.stamp.nanosec, v.regime_name, v.evidence[:60])
            for v in rig.verdicts]
    assert latched.regime == RegimeClassification.REGIME_INSUFFICIENT_DATA, seen
    assert 'stale' in latched.evidence
    assert 'stale' in rig.status[f'recorder: {force}'][1]

    # a new simulator: sequence and simulated time from the start, its first chunk held
    # until analyser and recorder have it
    rig.start(*sim, 'wait_for_subscribers:=2')
    assert rig.spin_until(healthy, timeout=90), rig.report()
    assert rig.verdicts[-1].header.stamp.sec < 60        # the new rig's time, not the old one's
    # healthy may come from a status sent before the restart was counted: wait for the next
    assert rig.spin_until(lambda: all(int(rig.status[n][2].get('restarts', 0)) > 0
                                      for n in (f'analyser: {force}', f'recorder: {force}')))
    for name in (f'analyser: {force}', f'recorder: {force}'):
        level, text, values, _ = rig.status[name]
        assert values.get('restarts') == '1', (name, values)
        assert values.get('dropped', values.get('missed')) == '0', (name, values)
