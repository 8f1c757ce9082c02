"""The analyser node (`ros2 run lapping_sim analyser`): where the rig is on the route to chaos.

It feeds the rig's published chunks into the same Analyser the offline bag
analysis uses and publishes a RegimeClassification on /lapping/regime
(reliable, transient local: late joiners get the latest verdict). Refreshes
are driven by the data's own simulated time, one every refresh_period of it,
so a verdict depends only on the data: the same in lockstep, paused, at any
real-time factor and in replay. Each change of regime is logged.
"""

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection, RegimeClassification
from rclpy.node import Node
from std_msgs.msg import Header

from . import qos as profiles
from ..analysis.stream import Analyser
from .messages import RigStream, verdict_values
from .node_main import run
from .node_parameters import analyser_specs, analysis_settings, check_analysis
from .parameters import NodeParameters, help_lines
from .rig_messages import to_time


HELP = '\n'.join(['', 'Subscribes lapping/force, lapping/deflection, lapping/poincare; publishes',
                  'lapping/regime (latched) and /diagnostics.', '', 'Parameters (name, default, '
                  'description):', *help_lines(analyser_specs({}))])


class AnalyserNode(Node):
    def __init__(self, qos=profiles):
        super().__init__('analyser')
        self.p = p = NodeParameters(self, analyser_specs(self._parameter_overrides),
                                    check_analysis)
        self.stream = RigStream(Analyser(1.0 / p['mesh_frequency'], analysis_settings(p.values)),
                                p['refresh_period'])
        self.last_regime = None
        self.regime_pub = self.create_publisher(RegimeClassification, 'lapping/regime', qos.REGIME)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', qos.DIAGNOSTICS)
        for kind, topic, handler in ((LappingForce, 'lapping/force', self.stream.force),
                                     (MeshDeflection, 'lapping/deflection', self.stream.deflection),
                                     (PoincareSection, 'lapping/poincare', self.stream.poincare)):
            self.create_subscription(kind, topic, lambda m, h=handler: self.timed(h, m), qos.DATA)

    def timed(self, handler, message):
        start = time.perf_counter()
        verdict = handler(message)
        if verdict is not None:
            self.publish_verdict(verdict, time.perf_counter() - start)

    def publish_verdict(self, verdict, cost):
        header = Header(stamp=to_time(verdict.end_time), frame_id='mesh')
        self.regime_pub.publish(RegimeClassification(header=header, **verdict_values(verdict)))
        if verdict.regime != self.last_regime:
            self.last_regime = verdict.regime
            self.get_logger().info(
                f'regime: {verdict.regime_name} (period {verdict.period}, contact '
                f'{verdict.contact_name}, T_a {verdict.ultrasonic_amplitude:g} N m, '
                f'confidence {verdict.confidence:.2f}) at t = {verdict.end_time:.3f} s')
        self.publish_diagnostics(verdict, cost)

    def publish_diagnostics(self, verdict, cost):
        values = {'regime': verdict.regime_name, 'evidence': verdict.evidence,
                  'classify_ms': f'{1e3 * cost:.2f}', 'window_s': f'{verdict.window_length:.3f}',
                  'strobes': str(verdict.strobes)}
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name='lapping_sim: analyser',
                                  hardware_id='lapping_rig', message=verdict.regime_name,
                                  values=[KeyValue(key=k, value=v) for k, v in values.items()])
        self.diag_pub.publish(DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()),
                                              status=[status]))


def main(args=None):
    return run(AnalyserNode, 'ros2 run lapping_sim analyser', __doc__ + HELP, args)


if __name__ == '__main__':
    sys.exit(main())
