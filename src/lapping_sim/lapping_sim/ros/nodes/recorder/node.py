"""The recorder node (`ros2 run lapping_sim recorder`): topics into a rosbag2 MCAP bag.

Topics are subscribed once published (on the rig's own topics: publishers of the rig's type
only), with their QoS, and written as received. Gaps, restarts, silence and ignored
publishers go to /diagnostics (1 Hz, and once more at exit: a write failure's ERROR is
published before the recorder exits) and stdout. Gaps are counted per publisher from the
middleware's publication numbers (bag.stats), on every topic. SIGINT or SIGTERM finish the bag
once what was published before them and is still queued is written (at most 2 s; a
message the transport dropped, which its writer resends at its next heartbeat, 3 s in Fast
DDS, is not waited for); `lapping-bag recover` repairs the bag of a killed recorder.
"""

from datetime import datetime
import functools
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from lapping_sim.bag import BagError, BagWriteError, BagWriter
from lapping_sim.bag.qos import offered, request_policies
from lapping_sim.bag.stats import Reception, publisher_key
from lapping_sim.ros import topics
from lapping_sim.ros.diagnostics import diagnostic_array
from lapping_sim.ros.messages import message_class
from lapping_sim.ros.native_heap import bound_native_heap, trim_native_heap
from lapping_sim.ros.node_main import run
from lapping_sim.ros.node_parameters import RECORDER
from lapping_sim.ros.nodes.recorder.publisher_choice import take_publishers
from lapping_sim.ros.parameters import NodeParameters, help_lines

HELP = '\nParameters (name, default, description):\n' + '\n'.join(help_lines(RECORDER))
DEPTH = 1000            # subscription history: a burst the callbacks fall behind on is kept
DISCOVERY_PERIOD = 0.5  # s between looks at the publishers of every topic
DRAIN_SECONDS = 2.0     # s at most spent, after SIGINT or SIGTERM, taking what is queued
DRAIN_QUIET = 0.2       # s without a new message that ends the drain
LAST_REPORT_WAIT = 1.0  # s at most spent at exit waiting for the last report's acknowledgement


class Recorder(Node):
    def __init__(self):
        super().__init__('recorder')
        bound_native_heap()
        self.p = p = NodeParameters(self, RECORDER)
        output = str(p['output']) or datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        self.bag = BagWriter(output, max_bag_size=int(p['max_bag_size']),
                             max_bag_duration=float(p['max_bag_duration']),
                             compression=str(p['compression'])).start()
        self.topics, self.pending = set(p['topics']), set(p['topics'])
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.taken = 0
        self.stopped_at = None   # ns, wall clock of the stop signal, once it came
        self.left_out = 0        # messages published after it, taken while draining
        self.reception = Reception(self.get_name(), p['expected_topics'], p['stale_timeout'],
                                   self.now())
        self.diagnostics = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS_TOPIC,
                                                 topics.DIAGNOSTICS_QOS)
        self.create_timer(DISCOVERY_PERIOD, self.discover, clock=self.steady)
        self.create_timer(float(p['flush_period']), lambda: (self.bag.flush(), trim_native_heap()),
                          clock=self.steady)
        self.create_timer(1.0, self.report, clock=self.steady)
        self.discover()

    def report(self):
        self.diagnostics.publish(diagnostic_array(self.rows(), self.get_clock().now().to_msg()))

    def now(self):
        return self.steady.now().nanoseconds * 1e-9

    def discover(self):
        for topic in sorted(self.topics):
            taken, warnings = take_publishers(self.reception, topic,
                                              self.get_publishers_info_by_topic(topic))
            for text in warnings:
                self.get_logger().warning(text)
            if taken and topic in self.pending:
                self.subscribe(topic, taken)

    def subscribe(self, topic, infos):
        self.pending.discard(topic)
        type_name, profiles, type_hash = offered(infos)
        try:
            self.bag.register(topic, type_name, qos=profiles, type_hash=type_hash)
            msg_class = message_class(type_name)
        except (BagError, ImportError, AttributeError, ValueError) as exc:
            if isinstance(exc, BagWriteError):
                raise
            return self.get_logger().error(f'not recording {topic}: {exc}')
        reliability, durability = request_policies(profiles)
        qos = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy[reliability.upper()],
                         durability=DurabilityPolicy[durability.upper()])
        # the publishers found now may have published before: what they did is not missed
        self.reception.add_topic(topic, type_name, self.now(),
                                 [publisher_key(info.endpoint_gid) for info in infos])
        self.create_subscription(msg_class, topic, functools.partial(self.on_message, topic), qos,
                                 raw=True)
        self.get_logger().info(f'recording {topic} ({type_name}, {reliability}, {durability})')

    def on_message(self, topic, data, info):
        # log time: when taken, in delivery order (received_timestamp is not: a resent sample
        # arrives after its successor)
        now = time.time_ns()
        sent = info['source_timestamp'] or now
        if self.stopped_at is not None and sent > self.stopped_at:
            self.left_out += 1   # published after the stop signal: not this bag's
            return
        self.bag.add(topic, data, now, sent, info.get('publication_sequence_number') or 0)
        self.reception.update(topic, info, self.now())
        self.taken += 1

    def drain(self, executor):
        """After a stop signal, take what was published before it and is still queued or
        on its way, so that the bag ends where the signal came: until DRAIN_QUIET passes
        with nothing more of it, for at most DRAIN_SECONDS."""
        self.stopped_at = time.time_ns()
        deadline = time.monotonic() + DRAIN_SECONDS
        quiet_since, seen = time.monotonic(), self.taken
        while time.monotonic() < deadline and time.monotonic() - quiet_since < DRAIN_QUIET:
            executor.spin_once(timeout_sec=0.05)
            if self.taken != seen:
                quiet_since, seen = time.monotonic(), self.taken

    def rows(self):
        return self.reception.rows(self.pending, self.bag, self.now())

    def close(self):
        """Finish the bag, print what was received and missed per topic and publish it, with
        the bag's ERROR if writing failed, acknowledged before the node goes."""
        try:
            self.bag.finish()
        finally:
            print('\n'.join(f'{name}: {text}' for name, _, text, _ in self.rows()), flush=True)
            if self.context.ok():   # not after an external shutdown: nothing to send on
                self.report()
                self.diagnostics.wait_for_all_acked(Duration(seconds=LAST_REPORT_WAIT))
            if self.left_out:
                print(f'{self.get_name()}: {self.left_out} messages published after the stop '
                      'signal left out', flush=True)


def main(args=None):
    # output path, disk full: exit 1 with the message (a bad parameter exits 2, as every node)
    return run(Recorder, 'ros2 run lapping_sim recorder', __doc__ + HELP, args,
               failures=(BagError, ValueError, TypeError))


if __name__ == '__main__':
    sys.exit(main())
