"""The scenario player (`ros2 run lapping_sim scenario_player`): an amplitude schedule on the rig.

It publishes each step's T_a on lapping/ultrasonic_amplitude when the rig's
simulated time (/clock: the player always runs with use_sim_time) reaches
the step, repeats the command every republish_period wall seconds (so a rig
with a command_timeout dead-man switch stays armed), and with exit_when_done
exits once the schedule has run out.
"""

import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from . import qos as profiles
from .node_main import run
from .scenario import DEFAULT_SCENARIO, load_schedule

HELP = """
Parameters: schedule (YAML file, default the shipped paper-scenario: steps of
{amplitude: N m, duration: s}), step_duration (s, > 0 overrides every step's duration),
republish_period (s, wall), exit_when_done (bool, default true)."""


class ScenarioPlayer(Node):
    def __init__(self, qos=profiles):
        super().__init__('scenario_player',
                         parameter_overrides=[Parameter('use_sim_time', value=True)])
        schedule = load_schedule(self.declare_parameter('schedule', str(DEFAULT_SCENARIO)).value)
        step_duration = self.declare_parameter('step_duration', 0.0).value
        self.schedule = schedule.with_durations(step_duration) if step_duration > 0 else schedule
        self.exit_when_done = self.declare_parameter('exit_when_done', True).value
        self.publisher = self.create_publisher(Float64, 'lapping/ultrasonic_amplitude', qos.COMMAND)
        self.current = None
        steady = Clock(clock_type=ClockType.STEADY_TIME)   # ticks even while the rig is paused
        self.create_timer(0.02, self.on_tick, clock=steady)
        self.create_timer(self.declare_parameter('republish_period', 1.0).value, self.republish,
                          clock=steady)

    def on_tick(self):
        now = self.get_clock().now().nanoseconds * 1e-9   # 0 until the first /clock
        if now >= self.schedule.duration:
            self.get_logger().info(f'scenario done at t = {now:.3f} s')
            if self.exit_when_done:
                raise SystemExit(0)
            return
        index = self.schedule.index_at(now)
        if index != self.current:
            self.current = index
            step = self.schedule.steps[index]
            self.get_logger().info(f'step {index + 1}/{len(self.schedule.steps)} at t = {now:.3f} s: '
                                   f'T_a = {step.amplitude:g} N m for {step.duration:g} s')
            self.republish()

    def republish(self):
        if self.current is not None:
            self.publisher.publish(Float64(data=self.schedule.steps[self.current].amplitude))


def main(args=None):
    return run(ScenarioPlayer, 'ros2 run lapping_sim scenario_player', __doc__ + HELP, args)


if __name__ == '__main__':
    sys.exit(main())
