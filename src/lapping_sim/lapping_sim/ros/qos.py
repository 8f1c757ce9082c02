"""QoS profiles of the simulator node's endpoints, in one place so they are passed in, not buried.

DATA (``lapping/force``, ``lapping/deflection``, ``lapping/poincare``):
    RELIABLE, KEEP_LAST 100, VOLATILE. A recorder must lose nothing: with
    reliable delivery, a message is lost only when a subscriber falls 100
    chunks (1 s at the default chunk_period) behind. Subscribers must be
    RELIABLE too (a BEST_EFFORT subscriber also matches, but may drop).
CLOCK (``/clock``):
    BEST_EFFORT, KEEP_LAST 1, as simulators publish it and as rclpy's and
    rclcpp's TimeSource subscribe to it: only the latest time matters.
COMMAND (``lapping/ultrasonic_amplitude``, subscribed):
    RELIABLE, KEEP_LAST 10. A set-point topic: the latest value wins, so under
    a burst the middleware may drop older commands instead of queueing them.
    Publishers must be RELIABLE (the ROS default) to match.
REGIME (``lapping/regime``, the analyser's verdicts):
    RELIABLE, KEEP_LAST 1, TRANSIENT_LOCAL: latched, so a late joiner gets
    the latest verdict at once. Subscribers must be TRANSIENT_LOCAL to get it.
DIAGNOSTICS (``/diagnostics``):
    RELIABLE, KEEP_LAST 10, as diagnostic_updater publishes it.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

DATA = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                  reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                   reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
DIAGNOSTICS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
REGIME = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)
