"""The simulator node (`ros2 run lapping_sim simulator`): the lapping rig in scaled real time.

Every chunk_period of wall time it integrates real_time_factor x chunk_period of
simulated time with the core, carrying the state, and publishes the chunk,
/clock and /diagnostics; it takes T_a commands and offers pause, resume, step
and reset for controller-in-the-loop tests. README.md ("The simulator node")
documents stamps, QoS, catch-up and parameter changes.
"""

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection
from lapping_msgs.srv import Step
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from . import qos as profiles
from . import sim_params
from ..core.errors import ParameterError
from ..core.rig import LappingRig
from .node_main import run
from .pacing import Amplitude, Pace
from .rig_messages import chunk_messages, diagnostics_message, poincare_message, to_time


class SimulatorNode(Node):
    def __init__(self, qos=profiles):
        super().__init__('simulator')
        self.settings, self.params = sim_params.declare(self)
        self.rig = LappingRig(self.params)
        self.rig.advance(0)  # load the compiled kernel now, not in the first chunk
        pub = self.create_publisher
        self.pubs = (pub(LappingForce, 'lapping/force', qos.DATA),
                     pub(MeshDeflection, 'lapping/deflection', qos.DATA),
                     pub(PoincareSection, 'lapping/poincare', qos.DATA))
        self.clock_pub = pub(ClockMsg, '/clock', qos.CLOCK)
        self.diag_pub = pub(DiagnosticArray, '/diagnostics', qos.DIAGNOSTICS)
        self.amplitude = Amplitude(self.get_logger(), self.params.ultrasonic_amplitude)
        self.create_subscription(Float64, 'lapping/ultrasonic_amplitude', lambda m: self.amplitude
                                 .command(m.data, self.settings['max_amplitude']), qos.COMMAND)
        for name, paused in (('pause', True), ('resume', False)):
            self.create_service(Trigger, f'lapping/{name}',
                                lambda _, response, p=paused: self.on_pause_or_resume(p, response))
        self.create_service(Trigger, 'lapping/reset', self.on_reset)
        self.create_service(Step, 'lapping/step', self.on_step)
        self.sequence = self.strobe_sequence = self.refused = 0
        self.paused = self.failed = False
        self.pace, self.carry = Pace(), 0.0
        self.set_decimation()
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(self.settings['chunk_period'], self.on_tick,
                                       clock=self.steady)
        self.create_timer(self.settings['diagnostics_period'],
                          lambda: self.diag_pub.publish(diagnostics_message(self)), clock=self.steady)
        self.add_on_set_parameters_callback(self.on_parameters)

    def set_decimation(self):
        self.decimation = self.rig.decimation_for(self.settings['publish_sample_rate'])

    def publish_clock(self):
        self.clock_pub.publish(ClockMsg(clock=to_time(self.rig.time)))

    def on_tick(self):
        now, s = time.monotonic(), self.settings
        periods = self.pace.periods(now, s['chunk_period'])
        self.amplitude.watchdog(now, now - self.pace.last, s['command_timeout'],
                                s['timeout_ramp_time'])
        running = not (self.paused or s['lockstep'] or self.failed)
        steps = self.advance_chunk(periods).steps if running else 0
        self.pace.ran(now, running, steps * self.rig.grid.step_seconds)
        self.publish_clock()

    def advance_chunk(self, periods=1):
        rtf, period = self.settings['real_time_factor'], self.settings['chunk_period']
        self.carry += periods * rtf * period / self.rig.grid.step_seconds
        n = round(self.carry)
        self.carry -= n
        self.rig.amplitude = self.amplitude.value
        c = self.rig.advance(n, self.decimation)
        self.sequence += 1
        frame = self.settings['frame_id']
        for publisher, message in zip(self.pubs, chunk_messages(
                c, self.sequence, self.decimation * self.rig.grid.step_seconds, frame, self.rig.time)):
            publisher.publish(message)
        if len(c.strobe_time):
            self.strobe_sequence += 1
            self.pubs[2].publish(poincare_message(c, self.strobe_sequence, self.rig, frame))
        if c.status != 0:
            self.failed = True
            self.get_logger().error(f'integration stopped at t = {self.rig.time:.9g} s: '
                                    f'non-finite state (status {c.status}); call reset')
        return c

    def on_pause_or_resume(self, paused, response):
        self.paused, response.success = paused, True
        response.message = (f'paused at t = {self.rig.time:.9f} s' if paused else
                            'lockstep: only step advances' if self.settings['lockstep'] else 'ok')
        return response

    def on_reset(self, request, response):
        self.rig.reset()
        self.failed, self.carry = False, 0.0
        self.amplitude.set(self.params.ultrasonic_amplitude)
        self.pace.restart()
        self.publish_clock()
        response.success, response.message = True, f'reset: t = 0, T_a = {self.amplitude.value:g}'
        return response

    def on_step(self, request, response):
        response.success = (self.paused or self.settings['lockstep']) and not self.failed
        for _ in range(request.chunks if response.success else 0):
            response.success = self.advance_chunk().status == 0
            if not response.success:
                break
        self.publish_clock()
        response.message = 'ok' if response.success else (
            'integration failed: reset first' if self.failed else 'step needs pause or lockstep')
        response.sim_time, response.sequence = to_time(self.rig.time), self.sequence
        return response

    def on_parameters(self, parameters):
        """Validate a change as a whole (refused: the core's reason), then apply it."""
        try:
            settings, params = sim_params.split_changes(
                parameters, self.params, self.rig.grid.step_seconds, self.settings)
        except ParameterError as error:
            self.refused += 1
            self.get_logger().warning(f'refused parameter change: {error}')
            return SetParametersResult(successful=False, reason=str(error))
        old, self.params = self.params, params
        self.settings.update(settings)
        if any(p.name == 'ultrasonic_amplitude' for p in parameters):
            self.amplitude.set(params.ultrasonic_amplitude)
        if params.replace(ultrasonic_amplitude=0.0) != old.replace(ultrasonic_amplitude=0.0):
            self.rig = self.rig.rebuilt(params)
            self.get_logger().info(f'rig rebuilt at t = {self.rig.time:.9g} s')
        self.set_decimation()
        if 'chunk_period' in settings:
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(settings['chunk_period'], self.on_tick,
                                           clock=self.steady)
        return SetParametersResult(successful=True)


def main(args=None):
    return run(SimulatorNode, 'ros2 run lapping_sim simulator', sim_params.help_text(), args)


if __name__ == '__main__':
    sys.exit(main())
