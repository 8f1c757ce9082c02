"""The analyser node on the live rig: simulator and analyser in their own processes, real DDS."""

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import RegimeClassification
from lapping_msgs.srv import Step
import pytest
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from lapping_sim.ros.topics import DIAGNOSTICS_QOS, REGIME_QOS
from ros_run import Probe, domain_for, start_node, stop_process

DOMAIN_ID = domain_for('analyser')
CHUNKS_PER_VERDICT = 50          # 0.5 s of simulated time at the default chunk: one refresh slot
NODES = (   # the simulator's start gate holds the first step until the analyser listens
    ('simulator', ['-p', 'lockstep:=true', '-p', 'publish_sample_rate:=100000.0',
                   '-p', 'wait_for_subscribers:=1']),
    ('analyser', ['-p', 'diagnostics_period:=0.05']))


class AnalyserProbe(Probe):
    """Steps the simulator, sets its T_a, and keeps the verdicts and the analyser's
    /diagnostics rows."""

    def __init__(self):
        super().__init__('analyser_test', DOMAIN_ID)
        self.verdicts, self.rows = [], {}
        self.regime = self.node.create_subscription(RegimeClassification, 'lapping/regime',
                                                    self.verdicts.append, REGIME_QOS)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.on_diagnostics,
                                      DIAGNOSTICS_QOS)
        self.stepper = self.node.create_client(Step, 'lapping/step')
        self.parameters = AsyncParameterClient(self.node, '/simulator')

    def on_diagnostics(self, message):
        for status in message.status:
            self.rows[status.name] = {kv.key: kv.value for kv in status.values}

    def count(self, row, key):
        return int(self.rows.get(f'analyser: {row}', {}).get(key, -1))

    def step(self, chunks):
        """Step the rig; the sequence of its last chunk."""
        assert self.spin_until(self.stepper.service_is_ready), 'no step service'
        future = self.stepper.call_async(Step.Request(chunks=chunks))
        assert self.spin_until(future.done) and future.result().success, future.result()
        return future.result().sequence

    def set_amplitude(self, value):
        """T_a through the parameter service: in force for the next step once answered."""
        assert self.spin_until(self.parameters.services_are_ready), 'no simulator parameters'
        future = self.parameters.set_parameters([Parameter('ultrasonic_amplitude', value=value)])
        assert self.spin_until(future.done) and future.result().results[0].successful


@pytest.fixture
def rig(tmp_path):
    procs, probe = [], None
    try:
        for exe, args in NODES:
            with open(tmp_path / f'{exe}.log', 'w') as log:
                procs.append(start_node(exe, log, *args, domain_id=DOMAIN_ID))
        probe = AnalyserProbe()
        yield probe
        died = [proc.args[0] for proc in procs if proc.poll() is not None]
    finally:
        for proc in procs:
            stop_process(proc)
        if probe is not None:
            probe.close()
    assert not died, f'died during the test: {died}'


def test_live_verdicts_follow_the_route_to_chaos(rig):
    # matched on this side: no verdict published from now on can miss this probe
    assert rig.spin_until(lambda: rig.regime.get_publisher_count() > 0), 'no analyser'
    final, first = {}, {}
    for amplitude in (0.0, 10.0, 16.5):
        rig.set_amplitude(amplitude)
        for _ in range(5):       # 2.5 s of simulated time, one verdict per half second
            before, due = len(rig.verdicts), rig.count('classification', 'verdicts_due')
            chunks = CHUNKS_PER_VERDICT
            # a verdict at boundary T is due once a chunk starting after T has arrived
            while True:
                sequence = rig.step(chunks)
                assert rig.spin_until(lambda sequence=sequence: min(
                    rig.count(topic, 'received') for topic in (
                        '/lapping/force', '/lapping/deflection')) >= sequence), rig.rows
                if rig.count('classification', 'verdicts_due') > due:
                    break
                chunks = 1
            assert rig.spin_until(lambda before=before: len(rig.verdicts) > before), rig.rows
            first.setdefault(amplitude, rig.verdicts[-1])
        final[amplitude] = rig.verdicts[-1]
    assert final[0.0].regime == RegimeClassification.REGIME_NO_SEPARATION
    assert final[10.0].regime == RegimeClassification.REGIME_PERIODIC_IMPACTS
    assert final[10.0].period == 1
    assert final[10.0].contact_type == RegimeClassification.CONTACT_SINGLE_SIDED
    assert final[16.5].regime == RegimeClassification.REGIME_CHAOTIC
    assert final[16.5].contact_type == RegimeClassification.CONTACT_DOUBLE_SIDED
    assert final[16.5].ultrasonic_amplitude == 16.5
    # each first verdict after a change saw only post-change, post-transient data
    for amplitude, verdict in first.items():
        assert verdict.ultrasonic_amplitude == amplitude
        assert 0 < verdict.window_length < 0.5
