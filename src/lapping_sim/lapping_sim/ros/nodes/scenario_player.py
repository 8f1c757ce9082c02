"""The scenario player (`ros2 run lapping_sim scenario_player`): an amplitude schedule on the rig.

It starts once it has the rig's /clock and its command publisher has matched the rig's
subscription (a command sent before that would be lost), then publishes each step's T_a on
lapping/ultrasonic_amplitude when the rig's simulated time (/clock: the player always runs
with use_sim_time) reaches the step, repeats the command every republish_period wall seconds
(so a rig with a command_timeout dead-man switch stays armed), logs one line per step and
one when the schedule ends, and with exit_when_done exits then. Started against a rig whose
time is already past the end of the schedule, it plays the schedule from the rig's time at
its first /clock and says so.
"""

import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from lapping_sim.control.scenario import load_schedule
from lapping_sim.ros import topics
from lapping_sim.ros.node_main import run
from lapping_sim.ros.node_parameters import SCENARIO_PLAYER
from lapping_sim.ros.parameters import NodeParameters, help_lines

HELP = '\n\nParameters (name, default, description):\n' + '\n'.join(help_lines(SCENARIO_PLAYER))


class ScenarioPlayer(Node):
    def __init__(self):
        super().__init__('scenario_player',
                         parameter_overrides=[Parameter('use_sim_time', value=True)])
        self.p = p = NodeParameters(self, SCENARIO_PLAYER)
        schedule = load_schedule(p['schedule'])
        self.schedule = (schedule.with_durations(p['step_duration']) if p['step_duration'] > 0
                         else schedule)
        self.publisher = self.create_publisher(Float64, topics.COMMAND_TOPIC, topics.COMMAND_QOS)
        self.current = self.origin = None
        self.done = False
        steady = Clock(clock_type=ClockType.STEADY_TIME)   # ticks even while the rig is paused
        self.create_timer(0.02, self.on_tick, clock=steady)
        self.create_timer(p['republish_period'], self.republish, clock=steady)

    def on_tick(self):
        now = self.get_clock().now().nanoseconds * 1e-9   # 0 until the first /clock
        if self.origin is None:
            if now <= 0 or not self.publisher.get_subscription_count():
                return   # no /clock yet, or the rig's command subscription unmatched: lost
            self.origin = now if now >= self.schedule.duration else 0.0
            if self.origin:
                self.get_logger().warning(
                    f'the rig is at t = {now:.3f} s, past the end of the schedule '
                    f'({self.schedule.duration:g} s): playing it from t = {now:.3f} s (reset the '
                    'rig first to play it from t = 0)')
        elapsed = now - (self.origin or 0.0)
        if elapsed >= self.schedule.duration:
            if not self.done:
                self.done = True
                self.get_logger().info(f'scenario done at t = {now:.3f} s')
            if self.p['exit_when_done']:
                raise SystemExit(0)
            return
        index = self.schedule.index_at(elapsed)
        if index != self.current:
            self.current = index
            step = self.schedule.steps[index]
            self.get_logger().info(f'step {index + 1}/{len(self.schedule.steps)} '
                                   f'at t = {now:.3f} s: T_a = {step.amplitude:g} N m '
                                   f'for {step.duration:g} s')
            self.republish()

    def republish(self):
        if self.current is not None:
            self.publisher.publish(Float64(data=self.schedule.steps[self.current].amplitude))


def main(args=None):
    return run(ScenarioPlayer, 'ros2 run lapping_sim scenario_player', __doc__ + HELP, args)


if __name__ == '__main__':
    sys.exit(main())
