"""The controller node in the loop: simulator, analyser and controller in their own processes,
real DDS on a private domain. In lockstep two runs must probe alike, bit for bit as the
middleware-free loop predicts; free-running, it must still settle in the periodic band."""

import os
import subprocess
from threading import Thread

import pytest
from rclpy.parameter import parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from std_msgs.msg import Float64

from controller_support import DOMAIN_ID, LiveRig, core_ramp
from lapping_sim.control.offline import report, run_offline
from lapping_sim.control.search import SearchSettings
from lapping_sim.ros.topics import COMMAND_QOS
from ros_run import Probe, find_executable

# coarse_step an integer on purpose; a start of 6.2 keeps the bisection off 11.5 N m, where
# the rig is periodic from one state and chaotic from another (the confirm step fails there)
SEARCH = dict(start_amplitude=6.2, coarse_step=1, tolerance=0.1)
ARGS = [arg for name, value in SEARCH.items() for arg in ('-p', f'{name}:={value}')]


class Watcher(Probe):
    """A test-side node: the commands on lapping/ultrasonic_amplitude, the simulator's T_a."""

    def __init__(self):
        super().__init__('controller_test', DOMAIN_ID)
        self.commands = []
        self.node.create_subscription(Float64, 'lapping/ultrasonic_amplitude',
                                      lambda m: self.commands.append(m.data), COMMAND_QOS)

    def amplitude_parameter(self):
        client = AsyncParameterClient(self.node, '/simulator')
        future = client.get_parameters(['ultrasonic_amplitude'])
        for _ in range(600):
            if future.done():
                return parameter_value_to_python(future.result().values[0])
            self.executor.spin_once(timeout_sec=0.05)
        raise AssertionError('no answer from /simulator/get_parameters')


@pytest.fixture
def watcher():
    w = Watcher()
    yield w
    w.close()


def run_in_lockstep(tmp_path, watcher):
    """One fresh rig, one controller run; the run and the simulator's T_a afterwards."""
    rig = LiveRig(tmp_path, '-p', 'lockstep:=true')
    try:
        result = {}
        thread = Thread(target=lambda: result.update(run=rig.run_controller(*ARGS)))
        thread.start()
        while thread.is_alive():   # the watcher takes the commands meanwhile
            watcher.spin_for(0.2)
        run = result['run']
        # the controller's last command, sent before it exited, may still be on its way
        watcher.spin_until(lambda: watcher.commands and watcher.commands[-1] == run.amplitude)
        return run, watcher.amplitude_parameter()
    finally:
        rig.stop()


@pytest.mark.slow   # whole searches on a live rig
def test_lockstep_runs_settle_alike_as_predicted(tmp_path_factory, watcher):
    predicted = run_offline(SearchSettings(**SEARCH))
    expected = report(predicted)
    runs = []
    for k in range(2):
        run, parameter = run_in_lockstep(tmp_path_factory.mktemp(f'lockstep{k}'), watcher)
        assert run.returncode == 0, run.log[-3000:]
        assert run.line == expected.line, run.log[-3000:]
        assert run.probes == '; '.join(map(str, predicted.search.history))
        assert parameter == run.amplitude
        assert watcher.commands and watcher.commands[-1] == run.amplitude
        runs.append(run)
        print(f'lockstep run {k}: {run.wall:.1f} s wall: {run.line}')
    assert runs[0].line == runs[1].line and runs[0].probes == runs[1].probes

    settled = runs[0].amplitude
    assert 11.0 <= settled <= 11.5
    # the kernel's judgement, on from the state the rig was left in (the prediction's, which
    # is the live rig's: same data bit for bit)
    first_chaotic = next(p.amplitude for p in predicted.search.history if p.beyond_onset)
    at, above, chaotic = core_ramp([settled, settled + 2 * SEARCH['tolerance'], first_chaotic],
                                   rig=predicted.rig)
    assert at.lyapunov < 0 and at.impacts > 0, at
    assert above.lyapunov > 0 and chaotic.lyapunov > 0, (above, chaotic)


@pytest.mark.slow   # whole searches on a live rig
def test_free_running_settles_in_the_periodic_band(tmp_path, watcher):
    rig = LiveRig(tmp_path, '-p', 'real_time_factor:=2.0')
    try:
        run = rig.run_controller('-p', 'lockstep:=false', '-p', 'start_amplitude:=9.0',
                                 '-p', 'tolerance:=0.5')
    finally:
        rig.stop()
    assert run.returncode == 0, run.log[-3000:]
    print(f'free-running: {run.wall:.1f} s wall: {run.line}')
    assert 10.5 <= run.amplitude <= 11.5, run.line
    assert 'regime=periodic_impacts' in run.line   # as the analyser saw the rig at the end


def test_help_and_a_bad_setting_need_no_rig():
    controller = find_executable('lapping_sim', 'controller')
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID))
    shown = subprocess.run([controller, '--help'], env=env, capture_output=True, text=True,
                           timeout=60)
    assert shown.returncode == 0
    for name in ('lockstep', 'exit_when_settled', 'simulator_node', 'start_amplitude',
                 'coarse_step', 'max_amplitude', 'tolerance', 'margin', 'start_delay'):
        assert f'  {name} ' in shown.stdout
    refused = subprocess.run([controller, '--ros-args', '-p', 'tolerance:=-0.5'], env=env,
                             capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2
    assert refused.stderr.strip().splitlines()[-1] == (
        "controller: parameter 'tolerance' = -0.5: must be > 0 N m")
