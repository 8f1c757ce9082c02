"""Recorded rig data: read a rosbag2 bag with rosbags, no ROS installation needed.

The project's message types are registered from their .msg files, found in
the built workspace (AMENT_PREFIX_PATH) or, failing that, in the source tree.
Every failure is a BagError (bag.errors) whose message says which bag and why.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
import os
from pathlib import Path
from typing import Any

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from lapping_sim.bag.errors import (
    BagContentError,
    BagError,
    BagFormatError,
    BagPathError,
    DefinitionNotFoundError,
)
from lapping_sim.interface import RIG_DATA_TOPICS

PACKAGE = 'lapping_msgs'
# The rig's data topics as a bag holds them, and RigStream's method for each.
RIG_TOPICS = dict(zip(RIG_DATA_TOPICS, ('force', 'deflection', 'poincare')))


def message_dir() -> Path:
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        candidate = Path(prefix) / 'share' / PACKAGE / 'msg'
        if prefix and candidate.is_dir():
            return candidate
    source = Path(__file__).resolve().parents[3] / PACKAGE / 'msg'
    if source.is_dir():
        return source
    raise DefinitionNotFoundError(f'cannot find the {PACKAGE} .msg files (build the workspace '
                                  'or source env.sh)')


def typestore() -> Any:
    store = get_typestore(Stores.ROS2_KILTED)
    types: dict[str, Any] = {}
    for path in sorted(message_dir().glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'{PACKAGE}/msg/{path.stem}'))
    store.register(types)
    return store


@contextmanager
def _reader(path: Path) -> Iterator[Any]:
    """A rosbags Reader open on the bag; every failure a BagError naming the bag."""
    if not path.exists():
        raise BagPathError(f'no bag at {str(path)!r}')
    try:
        with Reader(path) as reader:
            yield reader
    except BagError:
        raise
    except Exception as error:   # rosbags raises many kinds for damaged or foreign files
        raise BagFormatError(f'cannot read bag {str(path)!r}: {type(error).__name__}: {error} '
                             '(a bag whose recorder died can be repaired with lapping-bag '
                             'recover)') from None


def bag_span(bag: str | Path) -> tuple[int, int]:
    """(first, last) log time of the bag's messages, ns (from its metadata and summaries)."""
    with _reader(Path(bag)) as reader:
        return int(reader.start_time), int(reader.end_time)


def read_messages(bag: str | Path, topics: set[str]) -> Iterator[tuple[str, int, Any]]:
    """(topic, log time in ns, decoded message) of the given topics, in log-time order,
    one at a time: what is held is bounded by the bag's chunk size, not its length."""
    path = Path(bag)
    store = typestore()
    with _reader(path) as reader:
        connections = [c for c in reader.connections if c.topic in topics]
        if not connections:
            present = sorted({c.topic for c in reader.connections}) or ['none']
            raise BagContentError(f'bag {str(path)!r} has none of the topics {sorted(topics)}; '
                                  f'it has: {", ".join(present)}')
        for connection, timestamp, raw in reader.messages(connections=connections):
            yield connection.topic, timestamp, store.deserialize_cdr(raw, connection.msgtype)
