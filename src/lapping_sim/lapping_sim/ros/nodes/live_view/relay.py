"""The relay between the live view's subscriptions and its Foxglove WebSocket server.

The executor only appends a message's serialized bytes to a bounded queue (`queue_depth`;
when full the oldest goes, counted in `dropped`), so what the server and its clients cost
never reaches a subscription callback. One thread takes the queue: it logs each message on
its channel as received (the same CDR bytes), stamped with the rig's simulated time (the
message's header stamp, else the latest /clock), makes the decimated message of a sample
chunk when someone subscribes to its channel, and sends /clock to the clients as the
server's time. Logging never waits for a client: the foxglove-sdk queues per client. A
latched topic's latest message (the verdict) is logged again when a client subscribes to its
channel, since the server keeps nothing for a late joiner (a client subscribed before gets it
twice, as a late joiner of a latched ROS topic would).
"""

from collections import deque
import struct
import threading

STOP_JOIN_SECONDS = 5.0   # s the thread gets to finish the message in hand at close


def header_stamp_ns(data):
    """builtin_interfaces/Time at the start of a CDR body (a Header's stamp, a Clock's clock),
    in ns; the encapsulation's second byte says the byte order."""
    sec, nanosec = struct.unpack_from('<iI' if data[1] & 1 else '>iI', data, 4)
    return sec * 1_000_000_000 + nanosec


class Route:
    """Where a topic's messages go: its channel; stamped: its header stamp is the log time;
    latched: its latest message is logged again for a new subscriber; decimate (bytes ->
    bytes) and the decimated channel for a sample chunk."""

    def __init__(self, channel, stamped, latched=False, decimated=None, decimate=None):
        self.channel, self.stamped, self.latched = channel, stamped, latched
        self.decimated, self.decimate = decimated, decimate
        self.latest = None


class Relay:
    def __init__(self, routes, clock_topic, ledger, depth):
        self.routes, self.clock_topic, self.ledger, self.depth = routes, clock_topic, ledger, depth
        self.queue = deque()
        self.ready = threading.Condition()
        self.stopping = False
        self.server = None
        self.sim_time_ns = 0
        self.dropped = 0      # queue overflow: oldest messages the server never saw
        self.relayed = {topic: 0 for topic in routes}
        self.decimated = 0
        self.errors = 0       # messages that could not be decimated (logged once)
        self.first_error = None
        self.thread = threading.Thread(target=self._run, name='live_view relay', daemon=True)

    def start(self, server):
        self.server = server
        self.thread.start()

    def put(self, topic, data, again=False):
        """Executor side (and the server's, again=True: a latched message for a new
        subscriber): O(1), never blocks on a client."""
        with self.ready:
            if len(self.queue) >= self.depth:
                self.queue.popleft()
                self.dropped += 1
            self.queue.append((topic, data, again))
            self.ready.notify()

    def on_new_subscriber(self, channel_id):
        """A client subscribed to a channel: a latched topic's latest message goes again."""
        for topic, route in self.routes.items():
            if route.latched and route.channel.id() == channel_id and route.latest is not None:
                self.put(topic, route.latest, again=True)

    def waiting(self):
        return len(self.queue)

    def _take(self):
        with self.ready:
            while not self.queue and not self.stopping:
                self.ready.wait()
            return self.queue.popleft() if self.queue else None

    def _run(self):
        while (item := self._take()) is not None:
            self._relay(*item)

    def _relay(self, topic, data, again):
        route = self.routes[topic]
        if again:
            route.channel.log(bytes(data), log_time=header_stamp_ns(data) if route.stamped
                              else self.sim_time_ns)
            self.ledger.count(route.channel.id())
            return
        if route.latched:
            route.latest = data
        if topic == self.clock_topic:
            self.sim_time_ns = header_stamp_ns(data)
            self.server.broadcast_time(self.sim_time_ns)
        log_time = header_stamp_ns(data) if route.stamped else self.sim_time_ns
        route.channel.log(bytes(data), log_time=log_time)
        self.ledger.count(route.channel.id())
        self.relayed[topic] += 1
        if route.decimate is not None and route.decimated.has_sinks():
            try:
                reduced = route.decimate(data)
            except (ValueError, TypeError) as error:   # a message not of the rig's layout
                self.errors += 1
                self.first_error = self.first_error or f'{topic}: {error}'
                return
            route.decimated.log(reduced, log_time=log_time)
            self.ledger.count(route.decimated.id())
            self.decimated += 1

    def stop(self):
        with self.ready:
            self.stopping = True
            self.queue.clear()
            self.ready.notify()
        if self.thread.is_alive():
            self.thread.join(STOP_JOIN_SECONDS)
