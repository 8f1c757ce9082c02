"""The simulator's start: integrate only once every consumer will receive sequence 1.

The graph (count_subscribers) can list a subscription before the publisher delivers to it:
Fast DDS matches the two sides by separate discovery messages, and a lost one is repaired
only at the next heartbeat (3 s). So the gate asks the publishers themselves: first each
data topic's publisher must have matched `required` subscriptions (publisher side), then
the first chunk is published and held until every matched subscription has acknowledged
it, which a reliable subscription does only once it has matched the publisher too. The
chunk is kept in the publisher's history (depth 100) meanwhile, so nobody misses it.
"""

import time

from rclpy.duration import Duration

NOW = Duration(seconds=0)


class StartGate:
    def __init__(self, publishers, topics, required, timeout, logger):
        self.publishers, self.topics, self.required = publishers, topics, required
        self.timeout, self.logger, self.since = timeout, logger, time.monotonic()
        self.open = required == 0
        self.state = 'started' if self.open else 'waiting for subscribers'

    def allowed(self, published):
        """Chunks the rig may integrate now: None (any), 1 (the first one) or 0.

        published: how many messages each data publisher has published so far."""
        if self.open:
            return None
        counts = [p.get_subscription_count() for p in self.publishers]
        if self.timeout and time.monotonic() - self.since > self.timeout:
            short = ', '.join(f'{t} has {c}' for t, c in zip(self.topics, counts)
                              if c < self.required)
            acked = 'not all acknowledged the first chunk' if not short else short
            return self._start(f'starting after {self.timeout:g} s without every consumer '
                               f'ready (wanted {self.required} per data topic: {acked})',
                               warn=True)
        if min(counts) < self.required:
            return 0
        if min(published) == 0:
            self.state = 'handshake: first chunk sent'
            return 1
        if all(p.wait_for_all_acked(NOW) for p in self.publishers):
            return self._start(f'{", ".join(map(str, counts))} subscriptions on '
                               f'{", ".join(self.topics)} have the first chunk: starting')
        return 0

    def _start(self, message, warn=False):
        self.open, self.state = True, 'started'
        (self.logger.warning if warn else self.logger.info)(message)
        return None
