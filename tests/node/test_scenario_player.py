"""The scenario player against a rig already past its schedule: it plays relative to the rig's
time and says so, logs one line per step and one when done, nothing per tick."""

import time

from lapping_msgs.msg import LappingForce

from node_harness import NodeProcess


def test_a_late_player_plays_from_the_rigs_time_and_logs_once_when_done(ros, start_simulator,
                                                                       tmp_path):
    forces = ros.collect(LappingForce, '/late/lapping/force')
    sim = start_simulator('-p', 'real_time_factor:=2.0', namespace='/late')
    assert ros.spin_until(lambda: forces and forces[-1][1].header.stamp.sec >= 2), sim.output()
    schedule = tmp_path / 'short.yaml'
    schedule.write_text('steps:\n  - {amplitude: 3.0, duration: 0.4}\n'
                        '  - {amplitude: 6.0, duration: 0.4}\n')
    player = NodeProcess('scenario_player', tmp_path / 'player.log', '-p', f'schedule:={schedule}',
                         '-p', 'exit_when_done:=false', namespace='/late')
    try:
        assert ros.spin_until(lambda: 'scenario done' in player.output(), 60.0), player.output()
        # the chunks of the last step may still be on their way to this process
        played = lambda: {3.0, 6.0} <= {m.ultrasonic_amplitude for _, m in forces}
        assert ros.spin_until(played, 10.0), 'the schedule was not played'
        amplitudes = [m.ultrasonic_amplitude for _, m in forces]
        assert amplitudes.index(6.0) > amplitudes.index(3.0)
        ros.spin_for(1.0)   # ticks go on every 20 ms: the log must not
        time.sleep(0.2)
        log = player.output()
        assert 'past the end of the schedule' in log and 'playing it from t =' in log
        assert log.count('scenario done') == 1
        assert len(log.splitlines()) <= 5, log
    finally:
        assert player.stop() == 0, player.output()
