"""The live view node (`ros2 run lapping_sim live_view`): the rig in the Foxglove app, live.

It serves every rig topic of its namespace (the data topics, lapping/regime, the command,
/clock, /diagnostics) over the Foxglove WebSocket protocol (the foxglove-sdk's server), one
channel per topic named as resolved in the namespace (/lapping/force), in ROS 2 CDR encoding
with the ros2msg schema the recorder writes: the bytes as received, so a client decodes what
the simulator published. Force and deflection chunks are also offered decimated, on
<topic>/decimated (same message type: each interval of 1/decimated_rate simulated seconds
becomes its minimum and maximum, in the order they came; sample_period is half the
interval), for a browser that cannot take 100 kHz. Log times and the server's time are the
rig's simulated time (header stamps, /clock). The server binds 127.0.0.1 unless `host` says
otherwise. The data topics are subscribed once the rig's /clock has moved, so the live view
is never one of the subscriptions a simulator's start gate (wait_for_subscribers) waits for.
Cost: the subscription callbacks only queue the bytes (queue_depth, the oldest dropped and
counted); a thread feeds the server, and each client has its own outgoing queue
(client_backlog), so a slow or stalled client loses only its own messages. /diagnostics:
the address, the clients, what was relayed, dropped and offered to each client.
"""

import functools
import sys

from diagnostic_msgs.msg import DiagnosticArray
import foxglove
from foxglove.websocket import Capability
from lapping_msgs.msg import LappingForce, MeshDeflection
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from lapping_sim.bag.schema import ENCODING, message_definition
from lapping_sim.bag.stats import OK, WARN
from lapping_sim.core.errors import ParameterError
from lapping_sim.ros import topics
from lapping_sim.ros.diagnostics import diagnostic_array
from lapping_sim.ros.messages import doubles, message_class
from lapping_sim.ros.node_main import run
from lapping_sim.ros.node_parameters import LIVE_VIEW
from lapping_sim.ros.nodes.live_view.clients import ClientLedger
from lapping_sim.ros.nodes.live_view.decimate import min_max, samples_per_interval
from lapping_sim.ros.nodes.live_view.relay import Relay, Route, header_stamp_ns
from lapping_sim.ros.parameters import NodeParameters, help_lines

HELP = '\n\nParameters (name, default, description):\n' + '\n'.join(help_lines(LIVE_VIEW))
MESSAGE_ENCODING = 'cdr'           # ROS 2 CDR, as the middleware serializes it
DECIMATED_SUFFIX = '/decimated'    # WebSocket channel of a decimated chunk, not a ROS topic
# topic -> (QoS, header stamp is simulated time); the data topics wait for the rig's start
RIG_TOPICS = {
    topics.FORCE_TOPIC: (topics.DATA_QOS, True),
    topics.DEFLECTION_TOPIC: (topics.DATA_QOS, True),
    topics.POINCARE_TOPIC: (topics.DATA_QOS, True),
    topics.REGIME_TOPIC: (topics.REGIME_QOS, True),
    topics.COMMAND_TOPIC: (topics.COMMAND_QOS, False),
    topics.CLOCK_TOPIC: (topics.CLOCK_QOS, False),
    topics.DIAGNOSTICS_TOPIC: (topics.DIAGNOSTICS_QOS, False),
}


def _interval(rate, sample_period):
    if not sample_period > 0:
        raise ValueError(f'sample_period {sample_period!r} is not positive')
    return samples_per_interval(rate, sample_period)


def decimate_force(rate, data):
    msg = deserialize_message(data, LappingForce)
    per = _interval(rate, msg.sample_period)
    msg.force = doubles(min_max(np.frombuffer(msg.force, dtype=np.float64), per))
    msg.sample_period *= per / 2
    return serialize_message(msg)


def decimate_deflection(rate, data):
    msg = deserialize_message(data, MeshDeflection)
    per = _interval(rate, msg.sample_period)
    msg.deflection = doubles(min_max(np.frombuffer(msg.deflection, dtype=np.float64), per))
    msg.deflection_rate = doubles(min_max(np.frombuffer(msg.deflection_rate, dtype=np.float64),
                                          per))
    msg.sample_period *= per / 2
    return serialize_message(msg)


DECIMATORS = {topics.FORCE_TOPIC: decimate_force, topics.DEFLECTION_TOPIC: decimate_deflection}


def make_channel(context, name, type_name):
    schema = foxglove.Schema(name=type_name, encoding=ENCODING,
                             data=message_definition(type_name).encode())
    return foxglove.Channel(name, schema=schema, message_encoding=MESSAGE_ENCODING,
                            context=context)


class LiveView(Node):
    def __init__(self):
        super().__init__('live_view')
        self.p = p = NodeParameters(self, LIVE_VIEW)
        self.sdk_context = foxglove.Context()
        self.ledger = ClientLedger(lambda channel_id: self.relay.on_new_subscriber(channel_id))
        self.relay = Relay(self.routes(p['decimated_rate']), topics.CLOCK_TOPIC, self.ledger,
                           p['queue_depth'])
        self.server = self.start_server()
        self.relay.start(self.server)
        self.url = f'ws://{p["host"]}:{self.server.port}'
        self.reported_drops = 0
        self.waiting_for_rig = set(topics.DATA_TOPICS)
        for topic in RIG_TOPICS:
            if topic not in self.waiting_for_rig:
                self.subscribe(topic)
        self.diagnostics = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS_TOPIC,
                                                 topics.DIAGNOSTICS_QOS)
        self.create_timer(p['diagnostics_period'], self.report,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'serving {len(self.relay.routes)} topics '
                               f'({len(DECIMATORS)} also decimated) on {self.url}')

    def routes(self, rate):
        routes = {}
        for topic, (qos, stamped) in RIG_TOPICS.items():
            name, type_name = self.resolve_topic_name(topic), topics.TOPIC_TYPES[topic]
            route = Route(make_channel(self.sdk_context, name, type_name), stamped,
                          latched=qos.durability == DurabilityPolicy.TRANSIENT_LOCAL)
            if topic in DECIMATORS:
                route.decimated = make_channel(self.sdk_context, name + DECIMATED_SUFFIX, type_name)
                route.decimate = functools.partial(DECIMATORS[topic], rate)
            routes[topic] = route
        return routes

    def start_server(self):
        p = self.p
        try:
            return foxglove.start_server(
                name=f'lapping_sim live view {self.get_namespace()}', host=p['host'],
                port=p['port'], capabilities=[Capability.Time], server_listener=self.ledger,
                supported_encodings=[MESSAGE_ENCODING], context=self.sdk_context,
                message_backlog_size=p['client_backlog'])
        except Exception as error:   # the sdk raises its own error type for a bind failure
            raise ParameterError('port', p['port'], f'cannot serve on {p["host"]}:{p["port"]}: '
                                 f'{error}') from None

    def subscribe(self, topic):
        qos, _ = RIG_TOPICS[topic]
        self.create_subscription(message_class(topics.TOPIC_TYPES[topic]), topic,
                                 functools.partial(self.on_message, topic), qos, raw=True)

    def on_message(self, topic, data):
        self.relay.put(topic, data)
        if topic == topics.CLOCK_TOPIC and self.waiting_for_rig and header_stamp_ns(data) > 0:
            self.start_watching_the_rig()

    def start_watching_the_rig(self):
        """The rig's time moved: its start gate is passed, the data topics may be subscribed."""
        for topic in sorted(self.waiting_for_rig):
            self.subscribe(topic)
        self.waiting_for_rig.clear()

    def rows(self):
        r = self.relay
        values = {'url': self.url, 'clients': self.ledger.subscribed(),
                  'clients_seen': self.ledger.seen, 'queue_waiting': r.waiting(),
                  'queue_dropped': r.dropped, 'decimated': r.decimated,
                  'decimation_errors': r.errors, 'sim_time_ns': r.sim_time_ns}
        values.update({f'relayed {self.resolve_topic_name(t)}': n for t, n in r.relayed.items()})
        values.update({f'client {c} offered': n for c, n in sorted(self.ledger.offered().items())})
        new_drops, self.reported_drops = r.dropped - self.reported_drops, r.dropped
        level = WARN if new_drops or r.errors else OK
        text = (f'{new_drops} messages dropped from a full queue' if new_drops
                else r.first_error if r.errors else f'serving {self.url}')
        return [(f'{self.get_name()}: server', level, text, values)]

    def report(self):
        self.diagnostics.publish(diagnostic_array(self.rows(), self.get_clock().now().to_msg()))

    def close(self):
        """Stop the relay, then the server (its clients are told the connection closes)."""
        self.relay.stop()
        self.server.stop()


def main(args=None):
    return run(LiveView, 'ros2 run lapping_sim live_view', __doc__ + HELP, args)


if __name__ == '__main__':
    sys.exit(main())
