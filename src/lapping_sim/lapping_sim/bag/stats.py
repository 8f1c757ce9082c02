"""Per-topic reception counts and gaps found from the messages' ``sequence`` field.

A publisher numbers its messages 1, 2, 3, ...; a recorder that sees 7 after 4
missed 2 (5 and 6). A number at or below the previous one (publisher
restarted, duplicate, reordering) is counted in ``restarts`` and becomes the
new reference. Messages before the first one seen are not counted as missed
(the recorder may simply have started later); ``first`` tells where it began.
"""

from dataclasses import dataclass

from .cdr import header_sequence
from .errors import CdrError
from .schema import has_header_sequence

OK, WARN, ERROR = 0, 1, 2   # diagnostic_msgs/DiagnosticStatus levels


@dataclass
class TopicCounter:
    received: int = 0
    missed: int = 0
    restarts: int = 0
    first: int = None
    last: int = None

    def update(self, sequence=None):
        self.received += 1
        if sequence is None:
            return
        if self.last is None:
            self.first = sequence
        elif sequence > self.last + 1:
            self.missed += sequence - self.last - 1
        elif sequence <= self.last:
            self.restarts += 1
        self.last = sequence

    def summary(self):
        text = f'received {self.received}'
        if self.last is not None:
            text += f', missed {self.missed} (sequence {self.first}..{self.last}'
            text += f', {self.restarts} restarts)' if self.restarts else ')'
        return text


class Reception:
    """TopicCounters of the recorded topics; decodes the sequence of those whose schema
    starts with Header + uint64 sequence (schema.has_header_sequence)."""

    def __init__(self):
        self.counters, self.types, self.with_sequence = {}, {}, set()

    def add_topic(self, topic, type_name, schema_text):
        self.counters[topic], self.types[topic] = TopicCounter(), type_name
        if has_header_sequence(schema_text):
            self.with_sequence.add(topic)

    def update(self, topic, data):
        try:
            sequence = header_sequence(data) if topic in self.with_sequence else None
        except CdrError:
            sequence = None
        self.counters[topic].update(sequence)

    def rows(self, pending, bag):
        """diagnostic_rows of these counters and a BagWriter."""
        done = None
        if bag.finished and bag.error is None:
            meta = bag.metadata
            done = (f'wrote {meta.message_count} messages to {bag.path} ({len(meta.files)} '
                    f'file(s), {bag.bytes_written} bytes)')
        return diagnostic_rows(self.counters, self.types, pending, bag.path, bag.current_file,
                               bag.bytes_written, bag.error, done)


def diagnostic_rows(counters, types, pending, bag_path, current_file, bytes_written, error=None,
                    finished=None):
    """(name, level, message, {key: value}) rows for /diagnostics: one per topic and one for
    the bag. counters: topic -> TopicCounter (subscribed topics); pending: topics without
    a publisher yet; finished: the bag row's text once the bag is closed."""
    rows = []
    for topic in sorted(counters):
        c = counters[topic]
        level = ERROR if error else (WARN if c.missed else OK)
        values = {'type': types.get(topic, ''), 'received': c.received, 'missed': c.missed}
        if c.last is not None:
            values.update(first_sequence=c.first, last_sequence=c.last, restarts=c.restarts)
        rows.append((f'recorder: {topic}', level, c.summary(), values))
    for topic in sorted(pending):
        rows.append((f'recorder: {topic}', OK, 'waiting for a publisher',
                     {'received': 0, 'missed': 0}))
    bag_values = {'path': bag_path, 'current_file': current_file or '',
                  'bytes_written': bytes_written}
    text = str(error) if error else finished or f'recording, {bytes_written} bytes written'
    rows.append(('recorder: bag', ERROR if error else OK, text, bag_values))
    return rows
