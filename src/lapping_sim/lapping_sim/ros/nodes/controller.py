"""The controller node (`ros2 run lapping_sim controller`): closed-loop search for the operating
point.

It finds the largest T_a with periodic impacts (lapping_sim.control.search) from the
analyser's verdicts on lapping/regime. In lockstep (default) it sets the simulator's
ultrasonic_amplitude parameter and calls lapping/step, each batch ending on the chunk that
makes a verdict due (control.loop), so every run probes alike; else it commands
lapping/ultrasonic_amplitude (re-sent every 0.2 s) and waits on the running rig's verdicts.
At the end it commands the settled T_a and prints `controller: settled amplitude=X ...`.
All decisions are control.loop.ControlLoop's; this node does the ROS input and output.
"""

import sys
import time

from lapping_msgs.msg import LappingForce, RegimeClassification
from lapping_msgs.srv import Step
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from std_msgs.msg import Float64

from lapping_sim.analysis.published import stamp_seconds
from lapping_sim.control.loop import DONE, PROBE, STEP, ControlLoop
from lapping_sim.control.search import AmplitudeSearch
from lapping_sim.ros import topics
from lapping_sim.ros.node_main import run
from lapping_sim.ros.node_parameters import CONTROLLER, check_search, search_settings
from lapping_sim.ros.parameters import NodeParameters, help_lines


def guarded(callback):
    """rclpy keeps an exception of a future's done-callback in a task nobody awaits: exit."""
    def call(self, future):
        try:
            return callback(self, future)
        except Exception as error:
            self.get_logger().fatal(f'{callback.__name__}: {type(error).__name__}: {error}')
            raise SystemExit(3) from error
    return call


class ControllerNode(Node):
    def __init__(self):
        super().__init__('controller')
        self.p = p = NodeParameters(self, CONTROLLER, check_search)
        search = AmplitudeSearch(search_settings(p.values))
        self.loop = ControlLoop(search, float(p['refresh_period']), bool(p['lockstep']),
                                self.get_logger().info)
        self.command = self.create_publisher(Float64, topics.COMMAND_TOPIC, topics.COMMAND_QOS)
        self.forces = self.create_subscription(LappingForce, topics.FORCE_TOPIC, lambda m: self.do(
            self.loop.chunk(m, stamp_seconds(m.header))), topics.DATA_QOS)
        self.create_subscription(RegimeClassification, topics.REGIME_TOPIC, lambda m: self.do(
            self.loop.verdict(m, stamp_seconds(m.header))), topics.REGIME_QOS)
        self.step_client = self.create_client(Step, topics.STEP_SERVICE)
        self.parameters = AsyncParameterClient(self, p['simulator_node'])
        self.state, self.ready_since, self.progress = 'waiting', None, time.monotonic()
        self.create_timer(0.2, self.tick)

    def ready(self):
        """The simulator is up, an analyser listens on every data topic, and so do we."""
        ready = self.forces.get_publisher_count() >= 1 \
            and self.count_publishers(topics.REGIME_TOPIC) \
            and all(self.count_subscribers(t) for t in (topics.DEFLECTION_TOPIC,
                                                        topics.POINCARE_TOPIC))
        return ready and (not self.p['lockstep'] or (
            self.step_client.service_is_ready() and self.parameters.services_are_ready()))

    def tick(self):
        """Start once ready for start_delay s; then re-send the command, watch the progress."""
        now, s = time.monotonic(), self.loop.search
        if self.state == 'waiting':
            self.ready_since = (self.ready_since or now) if self.ready() else None
            if self.ready_since is not None and now - self.ready_since >= self.p['start_delay']:
                self.state = 'running'
                self.do(PROBE)
        elif self.state == 'running':
            if not self.p['lockstep']:
                self.command.publish(Float64(data=float(s.current)))
            if 0 < self.p['progress_timeout'] < now - self.progress:
                self.finish(f'no progress for {self.p["progress_timeout"]:g} s (does the analyser '
                            'get every chunk? is the simulator in lockstep?)')

    def do(self, action):
        if action is None or self.state != 'running':
            return
        self.progress = time.monotonic()
        {STEP: self.step, PROBE: self.probe, DONE: self.finish}[action]()

    def probe(self):
        a = float(self.loop.search.current)
        self.get_logger().info(f'probe T_a = {a:g} N m ({self.loop.search.phase})')
        if self.p['lockstep']:
            self.parameters.set_parameters([Parameter('ultrasonic_amplitude', value=a)]
                                           ).add_done_callback(self.on_set)
        else:
            self.command.publish(Float64(data=a))

    @guarded
    def on_set(self, future):
        result = future.result().results[0]
        if not result.successful:
            return self.finish(f'simulator refused T_a = {self.loop.search.current:g} N m: '
                               f'{result.reason}')
        self.do(STEP)

    def step(self):
        request = Step.Request(chunks=self.loop.batch(int(self.p['max_chunks_per_step'])))
        self.step_client.call_async(request).add_done_callback(self.on_stepped)

    @guarded
    def on_stepped(self, future):
        response = future.result()
        if not response.success:
            return self.finish(f'step failed: {response.message}')
        self.do(self.loop.stepped(response.sequence))

    def finish(self, error=''):
        log, search = self.get_logger(), self.loop.search
        log.info('probes: ' + '; '.join(map(str, search.history)))
        settled, self.state = self.loop.report(error), 'finished'
        (log.info if settled.verified else log.error)(f'{error or search.reason}; {settled.text}')
        print(settled.line, flush=True)
        self.command.publish(Float64(data=float(settled.amplitude)))
        self.command.wait_for_all_acked(Duration(seconds=2.0))
        if self.p['exit_when_settled']:
            raise SystemExit(0 if settled.verified else 1)


def main(args=None):
    return run(ControllerNode, 'ros2 run lapping_sim controller',
               __doc__ + '\n\nParameters (name, default, description):\n'
               + '\n'.join(help_lines(CONTROLLER)), args)


if __name__ == '__main__':
    sys.exit(main())
