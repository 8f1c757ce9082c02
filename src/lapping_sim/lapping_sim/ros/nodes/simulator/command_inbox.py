"""The simulator's amplitude commands, taken at the chunk boundary instead of one callback each.

A command takes effect at the next chunk anyway, so the node takes what the subscription's
keep-last queue holds once per chunk (at most its depth) and the executor never runs a
callback per message: a flood costs the middleware's queue, not the node's loop. What the
queue overwrote before it was taken shows as a gap in the publisher's sequence numbers and
is counted as superseded; a command published before the subscription matched its
publisher, or by a publisher whose first message was itself overwritten, cannot be counted.
"""

from rclpy.callback_groups import CallbackGroup
from std_msgs.msg import Float64


class NeverExecuted(CallbackGroup):
    """A callback group the executor never waits on: its entities are taken by hand."""

    def can_execute(self, entity):
        return False

    def beginning_execution(self, entity):
        return False

    def ending_execution(self, entity):
        pass


class CommandInbox:
    def __init__(self, node, topic, qos):
        self.subscription = node.create_subscription(Float64, topic, lambda _: None, qos,
                                                     callback_group=NeverExecuted())
        self.taken = self.superseded = 0
        self.last_sequence = {}   # publisher gid -> its last publication sequence number

    def take(self):
        """The values waiting in the queue, oldest first."""
        values, sub = [], self.subscription
        with sub.handle:
            while (taken := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                message, info = taken
                values.append(message.data)
                self._count(info)
        self.taken += len(values)
        return values

    def _count(self, info):
        gid, sequence = info.get('publisher_gid'), info.get('publication_sequence_number')
        if gid is None or not sequence:
            return
        key = bytes(gid['data']) if isinstance(gid, dict) else bytes(gid)
        last = self.last_sequence.get(key)
        if last is not None and sequence > last + 1:
            self.superseded += sequence - last - 1
        self.last_sequence[key] = sequence
