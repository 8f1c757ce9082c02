"""Topics, services and QoS of the rig's nodes: the one module the nodes take them from.

Names and types are defined once, ROS-free, in lapping_sim.interface (the bag replay and
the offline tools read them there) and re-exported here beside the QoS profiles, so a
name changes in one place. The QoS profiles live here, passed in, not buried:

DATA_QOS (``lapping/force``, ``lapping/deflection``, ``lapping/poincare``):
    RELIABLE, KEEP_LAST 100, VOLATILE. A recorder must lose nothing: with
    reliable delivery, a message is lost only when a subscriber falls 100
    chunks (1 s at the default chunk_period) behind. Subscribers must be
    RELIABLE too (a BEST_EFFORT subscriber also matches, but may drop).
CLOCK_QOS (``/clock``):
    BEST_EFFORT, KEEP_LAST 1, as simulators publish it and as rclpy's and
    rclcpp's TimeSource subscribe to it: only the latest time matters.
COMMAND_QOS (``lapping/ultrasonic_amplitude``, subscribed):
    RELIABLE, KEEP_LAST 10. A set-point topic: the latest value wins, so under
    a burst the middleware may drop older commands instead of queueing them.
    Publishers must be RELIABLE (the ROS default) to match.
REGIME_QOS (``lapping/regime``, the analyser's verdicts):
    RELIABLE, KEEP_LAST 1, TRANSIENT_LOCAL: latched, so a late joiner gets
    the latest verdict at once. Subscribers must be TRANSIENT_LOCAL to get it.
DIAGNOSTICS_QOS (``/diagnostics``):
    RELIABLE, KEEP_LAST 10, as diagnostic_updater publishes it.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from lapping_sim.interface import (
    CLOCK_TOPIC,
    COMMAND_TOPIC,
    DATA_TOPICS,
    DEFLECTION_TOPIC,
    DIAGNOSTICS_TOPIC,
    FORCE_TOPIC,
    PAUSE_SERVICE,
    POINCARE_TOPIC,
    REGIME_TOPIC,
    RESET_SERVICE,
    RESUME_SERVICE,
    RIG_DATA_TOPICS,
    RIG_TOPIC_TYPES,
    SERVICE_TYPES,
    STEP_SERVICE,
    TOPIC_TYPES,
    absolute,
    short_type,
)

__all__ = ['CLOCK_QOS', 'CLOCK_TOPIC', 'COMMAND_QOS', 'COMMAND_TOPIC', 'DATA_QOS', 'DATA_TOPICS',
           'DEFLECTION_TOPIC', 'DIAGNOSTICS_QOS', 'DIAGNOSTICS_TOPIC', 'FORCE_TOPIC',
           'PAUSE_SERVICE', 'POINCARE_TOPIC', 'REGIME_QOS', 'REGIME_TOPIC', 'RESET_SERVICE',
           'RESUME_SERVICE', 'RIG_DATA_TOPICS', 'RIG_TOPIC_TYPES', 'SERVICE_TYPES',
           'SIMULATOR_SERVICES', 'SIMULATOR_TOPICS', 'STEP_SERVICE', 'TOPIC_TYPES', 'absolute',
           'short_type']


def _keep_last(depth: int, reliability: ReliabilityPolicy,
               durability: DurabilityPolicy = DurabilityPolicy.VOLATILE) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability,
                      durability=durability)


DATA_QOS = _keep_last(100, ReliabilityPolicy.RELIABLE)
CLOCK_QOS = _keep_last(1, ReliabilityPolicy.BEST_EFFORT)
COMMAND_QOS = _keep_last(10, ReliabilityPolicy.RELIABLE)
DIAGNOSTICS_QOS = _keep_last(10, ReliabilityPolicy.RELIABLE)
REGIME_QOS = _keep_last(1, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)

# The simulator's interface as its --help lists it: (name, direction, what it carries).
SIMULATOR_TOPICS = (
    (FORCE_TOPIC, 'out', 'W samples and per-chunk statistics'),
    (DEFLECTION_TOPIC, 'out', 'delta and d(delta)/dt samples'),
    (POINCARE_TOPIC, 'out', 'strobes of the chunk; only chunks that hold strobes'),
    (CLOCK_TOPIC, 'out', 'simulated time, every chunk period, also paused'),
    (DIAGNOSTICS_TOPIC, 'out', 'health, every diagnostics_period'),
    (COMMAND_TOPIC, 'in', 'T_a command, N m, applied at the next chunk'),
)
SIMULATOR_SERVICES = (
    (PAUSE_SERVICE, 'stop advancing simulated time (/clock goes on)'),
    (RESUME_SERVICE, 'advance again with the wall clock'),
    (STEP_SERVICE, 'advance N chunks (N <= MAX_STEP_CHUNKS) while paused or in lockstep'),
    (RESET_SERVICE, 't = 0, static equilibrium, T_a = ultrasonic_amplitude'),
)
