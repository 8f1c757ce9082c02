"""The analyser node (`ros2 run lapping_sim analyser`): where the rig is on the route to chaos.

It feeds the rig's published chunks into the same Analyser the offline bag
analysis uses and publishes a RegimeClassification on /lapping/regime
(reliable, transient local: late joiners get the latest verdict). Refreshes
are driven by the data's own simulated time, one every refresh_period of it,
so a verdict depends only on the data: the same in lockstep, paused, at any
real-time factor and in replay. Each change of regime is logged.

Classification runs in a worker thread (classifier_worker): the executor
only windows the chunks, so none is lost to a slow verdict; a verdict that
cannot keep up is skipped and counted. An input silent for stale_timeout
(steady clock) turns /diagnostics to WARN and replaces the latched verdict with
an insufficient-data one; both recover when data comes again.
"""

import functools
import sys

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection, RegimeClassification
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Header

from lapping_sim.analysis.published import verdict_values
from lapping_sim.analysis.rig_stream import RigStream
from lapping_sim.analysis.stream import Analyser
from lapping_sim.ros import topics
from lapping_sim.ros.diagnostics import diagnostic_array
from lapping_sim.ros.messages import to_time
from lapping_sim.ros.native_heap import bound_native_heap, trim_native_heap
from lapping_sim.ros.node_main import run
from lapping_sim.ros.node_parameters import analyser_specs, analysis_settings, check_analysis
from lapping_sim.ros.nodes.analyser.classifier_worker import ClassifierWorker, classification_row
from lapping_sim.ros.nodes.analyser.input_watch import InputWatch, stale_verdict
from lapping_sim.ros.parameters import NodeParameters, help_lines

INPUTS = ((LappingForce, topics.FORCE_TOPIC, 'force'),
          (MeshDeflection, topics.DEFLECTION_TOPIC, 'deflection'),
          (PoincareSection, topics.POINCARE_TOPIC, 'poincare'))   # RigStream's method per topic
HELP = '\n'.join(['', f'Subscribes {", ".join(topic for _, topic, _ in INPUTS)}; publishes',
                  f'{topics.REGIME_TOPIC} (latched) and {topics.DIAGNOSTICS_TOPIC}.', '',
                  'Parameters (name, default, description):',
                  *help_lines(analyser_specs({}))])


class AnalyserNode(Node):
    def __init__(self):
        super().__init__('analyser')
        bound_native_heap()
        self.p = p = NodeParameters(self, analyser_specs(self._parameter_overrides),
                                    check_analysis)
        self.analyser = Analyser(1.0 / p['mesh_frequency'], analysis_settings(p.values))
        self.stream = RigStream(self.analyser, p['refresh_period'], deferred=True)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.last_regime = self.last_verdict = None
        self.latched_is_current = False   # the latched verdict is on data, not a stale one
        self.regime_pub = self.create_publisher(RegimeClassification, topics.REGIME_TOPIC,
                                                topics.REGIME_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS_TOPIC,
                                              topics.DIAGNOSTICS_QOS)
        self.wake = self.create_guard_condition(self.publish_results)
        self.worker = ClassifierWorker(self.analyser.evaluate, self.wake.trigger,
                                       p['classify_delay'])
        inputs = []
        for kind, topic, method in INPUTS:
            inputs.append(self.resolve_topic_name(topic))
            self.create_subscription(kind, topic, functools.partial(
                self.on_message, getattr(self.stream, method), inputs[-1]), topics.DATA_QOS)
        self.poincare_topic = inputs[2]
        self.inputs = InputWatch(inputs, p['stale_timeout'], self.now())
        self.create_timer(p['diagnostics_period'], self.publish_diagnostics, clock=self.steady)
        self.create_timer(min(0.25, p['diagnostics_period']), self.check_stale, clock=self.steady)

    def now(self):
        return self.steady.now().nanoseconds * 1e-9

    def on_message(self, handler, topic, message, info):
        self.inputs.update(topic, info, self.now())
        snapshot = handler(message)
        if snapshot is not None:
            self.worker.submit(snapshot)

    def publish_results(self):
        while self.worker.results:
            verdict, _ = self.worker.results.popleft()
            self.publish_verdict(verdict)
            self.latched_is_current = True

    def publish_verdict(self, verdict):
        header = Header(stamp=to_time(verdict.end_time), frame_id='mesh')
        self.regime_pub.publish(RegimeClassification(header=header, **verdict_values(verdict)))
        self.last_verdict = verdict
        if verdict.regime != self.last_regime:
            self.last_regime = verdict.regime
            self.get_logger().info(
                f'regime: {verdict.regime_name} (period {verdict.period}, contact '
                f'{verdict.contact_name}, T_a {verdict.ultrasonic_amplitude:g} N m, '
                f'confidence {verdict.confidence:.2f}) at t = {verdict.end_time:.3f} s')

    def check_stale(self):
        if self.latch_stale():
            self.publish_diagnostics()

    def latch_stale(self):
        """Replace a current latched verdict by a stale one once an input is silent; True
        if it did. Called before every report, so no stale report precedes the verdict."""
        stale = self.inputs.stale(self.now())
        if not (stale and self.latched_is_current):
            return False
        self.latched_is_current = False
        verdict = stale_verdict(stale, self.inputs.stale_timeout)
        self.get_logger().warning(verdict.evidence)
        self.last_regime = verdict.regime   # logged above: no regime line with t = nan
        self.publish_verdict(verdict)
        return True

    def publish_diagnostics(self):
        self.latch_stale()
        trim_native_heap()
        now, name = self.now(), self.get_name()
        late = {self.poincare_topic: self.stream.late}
        rows = [classification_row(name, self.worker, self.last_verdict, self.inputs.stale(now),
                                   self.stream)] + self.inputs.rows(name, now, late)
        self.diag_pub.publish(diagnostic_array(rows, self.get_clock().now().to_msg()))

    def destroy_node(self):
        self.worker.stop()
        return super().destroy_node()


def main(args=None):
    return run(AnalyserNode, 'ros2 run lapping_sim analyser', __doc__ + HELP, args)


if __name__ == '__main__':
    sys.exit(main())
