"""Per-topic reception counts, gaps, restarts and silence, from the middleware's numbers.

Every DDS writer numbers what it publishes 1, 2, 3, ... (rclpy's MessageInfo gives it as
``publication_sequence_number``, with the writer's ``publisher_gid``), whatever the
message's type: a topic without a sequence field of its own (std_msgs/Float64 commands) is
counted as well as the rig's data. Counts are kept per publisher, so publishers that
interleave on one topic (/diagnostics) are no gaps; a consumer that sees 7 after 4 from
one publisher missed 2 (5 and 6).

A publisher's messages before the first one received are missed too, unless it predates
the consumer: a publisher it found when it began to listen (the recorder: those in the
graph when it subscribed; else the first one heard) may have published before the consumer
existed, and ``first`` tells where the consumer began (so what such a publisher sent after
the subscription but before the middleware matched it cannot be told from that: a publisher
that must lose nothing holds its first message until acknowledged, as the simulator's start
gate does). A publisher heard later (a restarted simulator) is new, and counted in
``restarts``: whatever of it did not arrive is missed.
A number at or below the publisher's previous one (its numbering started again) is a
restart, not a gap. Silence is measured on a steady clock the caller passes in (seconds),
from the last message or, before any, from when the topic was added.
"""

from dataclasses import dataclass, field
import math

OK, WARN, ERROR = 0, 1, 2   # diagnostic_msgs/DiagnosticStatus levels
# Publishers remembered per topic. Beyond it the one heard least recently is forgotten
# (counted); a forgotten one heard again is taken as predating the consumer, since a new
# one cannot be told from it.
MAX_PUBLISHERS = 256


@dataclass
class PublisherCount:
    """One publisher's numbers as this consumer received them."""

    first: int
    last: int
    received: int = 0
    missed: int = 0


@dataclass
class TopicCounter:
    received: int = 0
    missed: int = 0
    restarts: int = 0
    unnumbered: int = 0           # messages the middleware gave no publication number
    forgotten: int = 0            # publishers dropped from `publishers` (MAX_PUBLISHERS)
    since: float = math.nan       # s, steady: when the topic was added
    last_seen: float = math.nan   # s, steady: when its last message came
    # publishers that predate the consumer; None: the first one heard is taken as such
    predating: frozenset | None = None
    publishers: dict = field(default_factory=dict)   # key -> PublisherCount, last heard last
    source: object = None         # the publisher of the last numbered message

    def update(self, sequence=None, now=math.nan, source=None):
        """One message: its publication sequence number (None or 0: not given) and its
        publisher's key (publisher_key)."""
        self.received += 1
        self.last_seen = now
        if not sequence:
            self.unnumbered += 1
            return
        count = self.publishers.pop(source, None)
        if count is None:
            count = self._first_of(source, sequence)
        elif sequence <= count.last:
            self.restarts += 1
            count.first = sequence
        else:
            self._miss(count, sequence - count.last - 1)
        count.received += 1
        count.last = sequence
        self.publishers[source] = count
        self.source = source
        if len(self.publishers) > MAX_PUBLISHERS:
            del self.publishers[next(iter(self.publishers))]
            self.forgotten += 1

    def _first_of(self, source, sequence):
        """The count of a publisher heard for the first time, with what it sent before if it
        is new: heard after the consumer began listening."""
        if self.predating is None:
            self.predating = frozenset([source])
        count = PublisherCount(first=sequence, last=sequence)
        if source not in self.predating and not self.forgotten:
            self.restarts += 1
            self._miss(count, sequence - 1)
        return count

    def _miss(self, count, gap):
        count.missed += gap
        self.missed += gap

    @property
    def first(self):
        """The first number received from the latest publisher (None before any)."""
        count = self.publishers.get(self.source)
        return count.first if count else None

    @property
    def last(self):
        count = self.publishers.get(self.source)
        return count.last if count else None

    def silent_for(self, now):
        """s since the last message (since the topic was added, before any); NaN if unknown."""
        return now - (self.last_seen if self.received else self.since)

    def summary(self):
        text = f'received {self.received}'
        if self.last is not None:
            text += f', missed {self.missed} (sequence {self.first}..{self.last}'
            if len(self.publishers) > 1:
                text += f' of the latest of {len(self.publishers)} publishers'
            text += f', {self.restarts} restarts)' if self.restarts else ')'
        if self.unnumbered:
            text += f', {self.unnumbered} without a publication number'
        return text

    def values(self):
        """The counts as /diagnostics key-values."""
        values = {'received': self.received, 'missed': self.missed}
        if self.last is not None:
            values.update(first_sequence=self.first, last_sequence=self.last,
                          restarts=self.restarts, publishers=len(self.publishers))
        if self.unnumbered:
            values['unnumbered'] = self.unnumbered
        return values


def publisher_key(info):
    """A hashable publisher identity from rclpy's MessageInfo dict or a graph endpoint's
    gid (None if not given): the same bytes for the same DDS writer either way."""
    gid = info.get('publisher_gid') if isinstance(info, dict) else info
    if isinstance(gid, dict):
        gid = gid.get('data')
    return bytes(gid) if gid is not None else None


def publication_sequence(info):
    """The middleware's number of a message, from rclpy's MessageInfo (None if not given)."""
    if not isinstance(info, dict):
        return None
    return info.get('publication_sequence_number') or None


class Reception:
    """TopicCounters of the recorded topics, from the middleware's publication numbers.

    expected: topics that must not go silent for longer than stale_timeout s (0: never
    checked); node: the node name that prefixes every diagnostic status name."""

    def __init__(self, node='recorder', expected=(), stale_timeout=0.0, now=0.0):
        self.counters, self.types = {}, {}
        self.node, self.expected, self.stale_timeout = node, set(expected), stale_timeout
        self.started = now
        self.ignored = {}   # topic -> {type name: publishers of a type the recorder does not take}

    def add_topic(self, topic, type_name, now=math.nan, predating=()):
        """A topic subscribed now; predating: the keys of the publishers found then."""
        self.counters[topic] = TopicCounter(since=now, predating=frozenset(predating))
        self.types[topic] = type_name

    def update(self, topic, info, now=math.nan):
        """One message of topic, with its rclpy MessageInfo."""
        self.counters[topic].update(publication_sequence(info), now, publisher_key(info))

    def ignore(self, topic, type_name, publishers):
        """Note publishers of another type; True the first time this topic and type is seen."""
        seen = self.ignored.setdefault(topic, {})
        first = type_name not in seen
        seen[type_name] = publishers
        return first

    def stale(self, topic, now):
        """s the topic has been silent, if it is expected and over the timeout; else None."""
        if not (self.stale_timeout > 0 and topic in self.expected):
            return None
        counter = self.counters.get(topic)
        silent = counter.silent_for(now) if counter else now - self.started
        return silent if silent > self.stale_timeout else None

    def rows(self, pending, bag, now):
        """(name, level, message, {key: value}) rows for /diagnostics: one per topic, one for
        the bag. pending: topics without a publisher (of the expected type) yet."""
        error = bag.error
        rows = [self._topic_row(topic, error, now)
                for topic in sorted(set(self.counters) | set(pending))]
        bag_values = {'path': bag.path, 'current_file': bag.current_file or '',
                      'bytes_written': bag.bytes_written}
        text = f'recording, {bag.bytes_written} bytes written'
        if bag.finished and error is None:
            meta = bag.metadata
            text = (f'wrote {meta.message_count} messages to {bag.path} ({len(meta.files)} '
                    f'file(s), {bag.bytes_written} bytes)')
        rows.append((f'{self.node}: bag', ERROR if error else OK, str(error) if error else text,
                     bag_values))
        return rows

    def _topic_row(self, topic, error, now):
        c = self.counters.get(topic)
        values = {'type': self.types.get(topic, ''),
                  **(c.values() if c else {'received': 0, 'missed': 0})}
        text = c.summary() if c else 'waiting for a publisher'
        level = ERROR if error else (WARN if values['missed'] else OK)
        ignored = self.ignored.get(topic, {})
        if ignored:
            values['ignored_publishers'] = sum(ignored.values())
            values['ignored_types'] = ' '.join(sorted(ignored))
            text += f'; ignoring {values["ignored_publishers"]} publisher(s) of ' + \
                ', '.join(sorted(ignored))
            level = max(level, WARN)
        silent = self.stale(topic, now)
        if silent is not None:
            values['silent_s'] = f'{silent:.1f}'
            text = f'stale: silent for {silent:.1f} s (limit {self.stale_timeout:g} s); {text}'
            level = max(level, WARN)
        return f'{self.node}: {topic}', level, text, values
