"""The scenario player against a rig already past its schedule: it plays relative to the rig's
time and says so, logs one line per step and one when done, nothing per tick."""

from lapping_msgs.msg import LappingForce
from std_msgs.msg import Float64

from lapping_sim.ros.topics import COMMAND_QOS
from node_harness import NodeProcess

REPUBLISH_PERIOD = 0.1   # s: the player's repeats of the command show its timers run on


def test_a_late_player_plays_from_the_rigs_time_and_logs_once_when_done(ros, start_simulator,
                                                                       tmp_path):
    forces = ros.collect(LappingForce, '/late/lapping/force')
    commands = ros.collect(Float64, '/late/lapping/ultrasonic_amplitude', COMMAND_QOS)
    sim = start_simulator('-p', 'real_time_factor:=2.0', namespace='/late')
    assert ros.spin_until(lambda: forces and forces[-1][1].header.stamp.sec >= 2), sim.output()
    schedule = tmp_path / 'short.yaml'
    # steps of many chunks: a player starved under load for a few of them still plays each
    schedule.write_text('steps:\n  - {amplitude: 3.0, duration: 1.5}\n'
                        '  - {amplitude: 6.0, duration: 1.5}\n')
    player = NodeProcess('scenario_player', tmp_path / 'player.log', '-p', f'schedule:={schedule}',
                         '-p', 'exit_when_done:=false',
                         '-p', f'republish_period:={REPUBLISH_PERIOD}',
                         namespace='/late')
    try:
        assert ros.spin_until(lambda: 'scenario done' in player.output(), 60.0), player.output()

        def played():   # the chunks of the last step may still be on their way here
            return {3.0, 6.0} <= {m.ultrasonic_amplitude for _, m in forces}
        assert ros.spin_until(played, 10.0), 'the schedule was not played'
        amplitudes = [m.ultrasonic_amplitude for _, m in forces]
        assert amplitudes.index(6.0) > amplitudes.index(3.0)
        # ticks go on every 20 ms once done, and the log must not: the player's repeats of its
        # last command, sent after what it logged meanwhile, show that dozens ticked by
        done = len(commands)
        assert ros.spin_until(lambda: len(commands) >= done + 5), 'the player stopped repeating'
        log = player.output()
        assert 'past the end of the schedule' in log and 'playing it from t =' in log
        assert log.count('scenario done') == 1
        assert len(log.splitlines()) <= 5, log
    finally:
        assert player.stop() == 0, player.output()
