"""The simulator node (`ros2 run lapping_sim simulator`): the lapping rig in scaled real time.

Every chunk_period of wall time it integrates real_time_factor x chunk_period of
simulated time with the core, carrying the state, and publishes the chunk,
/clock and /diagnostics; it takes T_a commands and offers pause, resume, step
and reset for controller-in-the-loop tests. docs/reference.md ("simulator")
documents stamps, QoS, start-up, command accounting, stepping and parameter changes.
"""

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg

from lapping_sim.core.params import parameter_names
from lapping_sim.core.presets import DEFAULT_PRESET
from lapping_sim.core.rig import LappingRig
from lapping_sim.ros import topics
from lapping_sim.ros.dds_profile import transports_in_use, use_simulator_profile
from lapping_sim.ros.messages import chunk_messages, poincare_message, to_time
from lapping_sim.ros.node_main import run
from lapping_sim.ros.node_parameters import (
    MAX_STEP_CHUNKS,
    SIMULATOR,
    check_simulator,
    rig_of,
    rig_specs,
    simulator_specs,
)
from lapping_sim.ros.nodes.simulator.chunk_ahead import ChunkAhead
from lapping_sim.ros.nodes.simulator.command_inbox import CommandInbox
from lapping_sim.ros.nodes.simulator.diagnostics import diagnostics_message
from lapping_sim.ros.nodes.simulator.guarded_amplitude import GuardedAmplitude
from lapping_sim.ros.nodes.simulator.pacing import Pace
from lapping_sim.ros.nodes.simulator.services import RigServices
from lapping_sim.ros.nodes.simulator.start_gate import StartGate
from lapping_sim.ros.parameters import NodeParameters, help_lines

PHYSICAL = set(parameter_names()) - {'ultrasonic_amplitude'}


class SimulatorNode(Node):
    def __init__(self):
        super().__init__('simulator')
        self.get_logger().info(transports_in_use())
        self.p = p = NodeParameters(self, simulator_specs(self._parameter_overrides),
                                    check_simulator, self.on_change)
        self.rig = LappingRig(rig_of(p.values), p['publish_sample_rate'])
        self.rig.advance(0)  # load the compiled kernel now, not in the first chunk
        pub = self.create_publisher
        self.pubs = tuple(pub(kind, topic, topics.DATA_QOS) for kind, topic in zip(
            (LappingForce, MeshDeflection, PoincareSection), topics.DATA_TOPICS))
        self.clock_pub = pub(ClockMsg, topics.CLOCK_TOPIC, topics.CLOCK_QOS)
        self.diag_pub = pub(DiagnosticArray, topics.DIAGNOSTICS_TOPIC, topics.DIAGNOSTICS_QOS)
        self.initial_amplitude = p['ultrasonic_amplitude']
        self.amplitude = GuardedAmplitude(self.get_logger(), self.initial_amplitude)
        self.inbox = CommandInbox(self, topics.COMMAND_TOPIC, topics.COMMAND_QOS)
        self.rig_services = RigServices(self)
        self.sequence = self.strobe_sequence = 0
        self.paused, self.failure = False, ''
        self.pace, self.carry, self.ahead = Pace(), 0.0, ChunkAhead()
        self.gate = StartGate(self.pubs, topics.DATA_TOPICS, p['wait_for_subscribers'],
                              p['wait_timeout'], self.get_logger())
        self.set_decimation()
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(p['chunk_period'], self.on_tick, clock=self.steady)
        self.create_timer(p['diagnostics_period'], self.on_diagnostics, clock=self.steady)

    def set_decimation(self):
        self.decimation = self.rig.decimation_for(self.p['publish_sample_rate'])

    def publish_clock(self):
        self.clock_pub.publish(ClockMsg(clock=to_time(self.rig.time)))

    def allowed(self):
        return self.gate.allowed((self.sequence, self.sequence, self.strobe_sequence))

    def on_tick(self):
        now, p = time.monotonic(), self.p
        for value in self.inbox.take():
            self.amplitude.command(value, p['max_amplitude'])
        periods = self.pace.periods(now, p['chunk_period'])
        self.amplitude.watchdog(now, now - self.pace.last, p['command_timeout'],
                                p['timeout_ramp_time'])
        allowed = self.allowed()
        running = not (self.paused or p['lockstep'] or self.failure) and allowed != 0
        steps = self.advance_chunk(periods if allowed is None else 1, ahead=allowed is None
                                   ).steps if running else 0
        self.rig_services.work_off(self.allowed())
        self.pace.ran(now, running and allowed is None, steps * self.rig.grid.step_seconds,
                      self.ahead.seconds)
        self.p.publish_value('ultrasonic_amplitude', self.amplitude.value)
        self.publish_clock()

    def on_diagnostics(self):
        self.amplitude.report(self.p['max_amplitude'])
        self.diag_pub.publish(diagnostics_message(self))

    def chunk_steps(self, periods):
        """Steps of a chunk of periods chunk periods, and the fraction of a step carried on."""
        exact = self.carry + periods * self.p['real_time_factor'] * self.p['chunk_period'] \
            / self.rig.grid.step_seconds
        return round(exact), exact - round(exact)

    def advance_chunk(self, periods=1, ahead=False):
        n, self.carry = self.chunk_steps(periods)
        self.rig.amplitude = self.amplitude.value
        c = self.ahead.advance(self.rig, n, self.decimation)
        if c.status != 0:   # nothing of a failed chunk is published: it may hold NaN
            self.failure = (f'integration stopped at t = {self.rig.time:.9g} s: non-finite '
                            f'state (status {c.status}); nothing of the chunk published')
            self.failed_at = self.rig.time
            self.get_logger().error(self.failure + '; change a parameter, then reset')
            return c
        if ahead and self.p['integrate_ahead']:   # the next chunk, while this one is published
            self.ahead.start(self.rig, self.chunk_steps(1)[0], self.decimation)
        self.sequence += 1
        frame = self.p['frame_id']
        sample_period = self.decimation * self.rig.grid.step_seconds
        for publisher, message in zip(self.pubs, chunk_messages(
                c, self.sequence, sample_period, frame, self.rig.time)):
            publisher.publish(message)
        if len(c.strobe_time):
            self.strobe_sequence += 1
            self.pubs[2].publish(poincare_message(c, self.strobe_sequence, self.rig, frame))
        return c

    def on_change(self, changes):
        """Apply an accepted change: T_a at once, a physical change rebuilds the rig."""
        if 'ultrasonic_amplitude' in changes:
            self.amplitude.set(changes['ultrasonic_amplitude'])
        if PHYSICAL & set(changes) or 'publish_sample_rate' in changes:   # the exact step serves it
            self.rig = self.rig.rebuilt(rig_of(self.p.values),
                                        self.p['publish_sample_rate'])
            self.get_logger().info(f'rig rebuilt at t = {self.rig.time:.9g} s')
        self.set_decimation()
        if 'chunk_period' in changes:
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(changes['chunk_period'], self.on_tick, clock=self.steady)


def help_text():
    lines = ['Emulates the ultrasonic lapping rig of a spiral bevel gear pair in real time.',
             '', 'Topics:']
    lines += [f'  {name:30} {topics.short_type(topics.TOPIC_TYPES[name]):32} {way:3}  {text}'
              for name, way, text in topics.SIMULATOR_TOPICS]
    lines += ['', 'Services:']
    lines += [f'  {name:30} {topics.short_type(topics.SERVICE_TYPES[name]):32} {text}'
              for name, text in topics.SIMULATOR_SERVICES]
    lines += ['', f'MAX_STEP_CHUNKS = {MAX_STEP_CHUNKS}', '', 'Node parameters (name, default, '
              'description):', *help_lines(SIMULATOR), '', f'Rig parameters (default: preset '
              f'{DEFAULT_PRESET}; changes at run time rebuild the rig at the current state):',
              *help_lines(rig_specs(DEFAULT_PRESET))]
    return '\n'.join(lines)


def main(args=None):
    use_simulator_profile()   # before rclpy.init creates the participant
    return run(SimulatorNode, 'ros2 run lapping_sim simulator', help_text(), args)


if __name__ == '__main__':
    sys.exit(main())
