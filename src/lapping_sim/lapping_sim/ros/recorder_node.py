"""The recorder node (`ros2 run lapping_sim recorder`): topics into a rosbag2 MCAP bag.

Parameters (--ros-args -p NAME:=VALUE):
  topics            topics to record (default: the rig's, /clock, /diagnostics)
  output            bag directory, must not exist (default rosbag2_<date>-<time>)
  max_bag_size      split at this many bytes per file (0: never)
  max_bag_duration  split at this many seconds per file (0: never)
  compression       zstd (default) or none: MCAP chunk compression
  flush_period      s between chunk writes (1.0): a SIGKILL loses at most this much

Topics are subscribed once published, with the publishers' reliability and durability, and
written as received (log time: when taken; publish time: the source timestamp). Sequence gaps go to /diagnostics (1 Hz) and stdout at exit. SIGINT or
SIGTERM finish the bag; `lapping-bag recover` repairs the bag of a killed recorder.
"""

import argparse
import functools
import importlib
import sys
import time
from datetime import datetime

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from ..bag import BagError, BagWriter, BagWriteError
from ..bag.qos import offered, request_policies
from ..bag.schema import split_type
from ..bag.stats import Reception
from .node_parameters import RECORDER
from .parameters import NodeParameters

DEPTH = 1000            # subscription history: a burst the callbacks fall behind on is kept
DISCOVERY_PERIOD = 0.5  # s between looks for publishers of the topics not yet subscribed


class Recorder(Node):
    def __init__(self):
        super().__init__('recorder')
        self.p = p = NodeParameters(self, RECORDER)
        output = str(p['output']) or datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        self.bag = BagWriter(output, max_bag_size=int(p['max_bag_size']),
                             max_bag_duration=float(p['max_bag_duration']),
                             compression=str(p['compression'])).start()
        self.pending = set(p['topics'])
        self.reception = Reception()
        self.diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(DISCOVERY_PERIOD, self.discover)
        self.create_timer(float(p['flush_period']), self.bag.flush)
        self.create_timer(1.0, self.publish_diagnostics)
        self.discover()

    def discover(self):
        for topic in sorted(self.pending):
            infos = self.get_publishers_info_by_topic(topic)
            if infos:
                self.subscribe(topic, infos)

    def subscribe(self, topic, infos):
        self.pending.discard(topic)
        type_name, profiles, type_hash = offered(infos)
        try:
            self.bag.register(topic, type_name, qos=profiles, type_hash=type_hash)
            package, name = split_type(type_name)
            msg_class = getattr(importlib.import_module(f'{package}.msg'), name)
        except (BagError, ImportError, AttributeError, ValueError) as exc:
            if isinstance(exc, BagWriteError):
                raise
            return self.get_logger().error(f'not recording {topic}: {exc}')
        reliability, durability = request_policies(profiles)
        qos = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy[reliability.upper()],
                         durability=DurabilityPolicy[durability.upper()])
        self.reception.add_topic(topic, type_name, self.bag.topics[topic].schema_text)
        self.create_subscription(msg_class, topic, functools.partial(self.on_message, topic), qos,
                                 raw=True)
        self.get_logger().info(f'recording {topic} ({type_name}, {reliability}, {durability})')

    def on_message(self, topic, data, info):
        # log time: when the message is taken (in delivery order; the middleware's
        # received_timestamp is not: a sample repaired by a resend arrives after its successor)
        now = time.time_ns()
        self.bag.add(topic, data, now, info['source_timestamp'] or now,
                     info.get('publication_sequence_number') or 0)
        self.reception.update(topic, data)

    def rows(self):
        return self.reception.rows(self.pending, self.bag)

    def publish_diagnostics(self):
        msg = DiagnosticArray(status=[DiagnosticStatus(
            level=bytes([level]), name=name, message=text, hardware_id='lapping_sim',
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
            for name, level, text, values in self.rows()])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics.publish(msg)

    def close(self):
        """Finish the bag and print what was received and missed per topic."""
        try:
            self.bag.finish()
        finally:
            print('\n'.join(f'{name}: {text}' for name, _, text, _ in self.rows()), flush=True)


def main(args=None):
    argv = sys.argv if args is None else args
    argparse.ArgumentParser(prog='recorder', description=__doc__, usage='%(prog)s [-h] '
                            '[--ros-args -p NAME:=VALUE ...]', formatter_class=argparse.
                            RawDescriptionHelpFormatter).parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node, failure = None, None
    try:
        node = Recorder()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (BagError, ValueError, TypeError) as exc:   # output path, disk full, bad parameter
        failure = exc
    finally:
        try:
            if node is not None:
                node.close()
        except BagError as exc:
            failure = failure or exc
        rclpy.try_shutdown()
    if failure is not None:
        print(f'recorder: error: {failure}', file=sys.stderr, flush=True)
    return 0 if failure is None else 1


if __name__ == '__main__':
    sys.exit(main())
