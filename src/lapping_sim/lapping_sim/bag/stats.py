"""Per-topic reception counts, gaps, restarts and silence, found from the messages' ``sequence``.

A publisher numbers its messages 1, 2, 3, ...; a recorder that sees 7 after 4
missed 2 (5 and 6). A number at or below the previous one (publisher
restarted, duplicate, reordering), or any number from a publisher other than
the previous message's (a restarted simulator is a new publisher), is counted
in ``restarts`` and becomes the new reference: a restart is never a gap.
Messages before the first one seen are not counted as missed (the recorder may
simply have started later); ``first`` tells where it began. Silence is measured
on a steady clock the caller passes in (seconds), from the last message or,
before any, from when the topic was added.
"""

from dataclasses import dataclass
import math

from lapping_sim.bag.cdr import header_sequence
from lapping_sim.bag.errors import CdrError
from lapping_sim.bag.schema import has_header_sequence

OK, WARN, ERROR = 0, 1, 2   # diagnostic_msgs/DiagnosticStatus levels


@dataclass
class TopicCounter:
    received: int = 0
    missed: int = 0
    restarts: int = 0
    first: int | None = None
    last: int | None = None
    since: float = math.nan       # s, steady: when the topic was added
    last_seen: float = math.nan   # s, steady: when its last message came
    source: object = None         # the publisher of the last message, when known

    def update(self, sequence=None, now=math.nan, source=None):
        self.received += 1
        self.last_seen = now
        new_source = source is not None and self.source is not None and source != self.source
        if source is not None:
            self.source = source
        if sequence is None:
            return
        if self.last is None:
            self.first = sequence
        elif new_source or sequence <= self.last:
            self.restarts += 1
        elif sequence > self.last + 1:
            self.missed += sequence - self.last - 1
        self.last = sequence

    def silent_for(self, now):
        """s since the last message (since the topic was added, before any); NaN if unknown."""
        return now - (self.last_seen if self.received else self.since)

    def summary(self):
        text = f'received {self.received}'
        if self.last is not None:
            text += f', missed {self.missed} (sequence {self.first}..{self.last}'
            text += f', {self.restarts} restarts)' if self.restarts else ')'
        return text


def publisher_key(info):
    """A hashable publisher identity from rclpy's MessageInfo dict (None if not given)."""
    gid = info.get('publisher_gid') if isinstance(info, dict) else None
    if isinstance(gid, dict):
        gid = gid.get('data')
    return bytes(gid) if gid is not None else None


class Reception:
    """TopicCounters of the recorded topics; decodes the sequence of those whose schema
    starts with Header + uint64 sequence (schema.has_header_sequence).

    expected: topics that must not go silent for longer than stale_timeout s (0: never
    checked); node: the node name that prefixes every diagnostic status name."""

    def __init__(self, node='recorder', expected=(), stale_timeout=0.0, now=0.0):
        self.counters, self.types, self.with_sequence = {}, {}, set()
        self.node, self.expected, self.stale_timeout = node, set(expected), stale_timeout
        self.started = now
        self.ignored = {}   # topic -> {type name: publishers of a type the recorder does not take}

    def add_topic(self, topic, type_name, schema_text, now=math.nan):
        self.counters[topic], self.types[topic] = TopicCounter(since=now), type_name
        if has_header_sequence(schema_text):
            self.with_sequence.add(topic)

    def update(self, topic, data, now=math.nan, source=None):
        try:
            sequence = header_sequence(data) if topic in self.with_sequence else None
        except CdrError:
            sequence = None
        self.counters[topic].update(sequence, now, source)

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
        error, rows = bag.error, []
        for topic in sorted(set(self.counters) | set(pending)):
            c = self.counters.get(topic)
            values = {'type': self.types.get(topic, ''), 'received': c.received if c else 0,
                      'missed': c.missed if c else 0}
            text = c.summary() if c else 'waiting for a publisher'
            if c and c.last is not None:
                values.update(first_sequence=c.first, last_sequence=c.last, restarts=c.restarts)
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
            rows.append((f'{self.node}: {topic}', level, text, values))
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
