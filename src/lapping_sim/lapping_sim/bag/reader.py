"""Reading back what the writer produced: the bag's files, MCAP summaries, `lapping-bag info`."""

import datetime
import os
import re

from mcap.exceptions import McapError
from mcap.reader import make_reader

from lapping_sim.bag.errors import BagFormatError
from lapping_sim.bag.metadata import FILENAME, NO_TIME, BagMetadata
from lapping_sim.bag.qos import parse_profiles


def _split_index(name):
    match = re.search(r'_(\d+)\.mcap$', name)
    return int(match.group(1)) if match else -1


def bag_files(directory, metadata=None):
    """Relative paths of the bag's MCAP files: those metadata.yaml lists, in its order, then
    any other <name>_<N>.mcap in the directory (a file a dead recorder opened), by N."""
    listed = list(metadata.relative_file_paths) if metadata else []
    name = os.path.basename(os.path.abspath(directory))
    extra = sorted((f for f in os.listdir(directory)
                    if f.startswith(name + '_') and f.endswith('.mcap') and f not in listed
                    and _split_index(f) >= 0), key=_split_index)
    return listed + extra


def read_summary(path):
    """The MCAP file's summary section, or None when the file has no (readable) summary,
    as after a crash. Never raises for a damaged file."""
    try:
        with open(path, 'rb') as f:
            return make_reader(f).get_summary()
    except (McapError, OSError, ValueError, EOFError, StopIteration, IndexError, KeyError):
        return None
    except Exception:   # noqa: BLE001 - struct.error and friends from a truncated file
        return None


def summary_topics(summary):
    """topic -> (type, serialization_format, qos list, type hash, message count) of a summary."""
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    topics = {}
    for channel_id, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        topics[ch.topic] = (schema.name if schema else '', ch.message_encoding,
                            parse_profiles(ch.metadata.get('offered_qos_profiles', '')),
                            ch.metadata.get('topic_type_hash', ''), counts.get(channel_id, 0))
    return topics


def open_bag(path):
    """(directory, BagMetadata) of a bag directory; BagFormatError with advice otherwise."""
    if not os.path.exists(path):
        raise BagFormatError(f'{path}: no such bag directory')
    if not os.path.isdir(path):
        raise BagFormatError(f'{path}: not a directory; a rosbag2 bag is a directory holding '
                             f'{FILENAME} and the .mcap files')
    try:
        return path, BagMetadata.load(path)
    except BagFormatError as exc:
        if not os.path.exists(os.path.join(path, FILENAME)) and bag_files(path):
            raise BagFormatError(f'{exc}; it holds MCAP files, so a recorder may have died: '
                                 f'run `lapping-bag recover {path}`') from None
        raise


def format_size(n):
    for unit in ('B', 'KiB', 'MiB', 'GiB', 'TiB'):
        if n < 1024 or unit == 'TiB':
            return f'{n:.0f} {unit}' if unit == 'B' else f'{n:.1f} {unit}'
        n /= 1024


def format_time(ns):
    if ns == NO_TIME:
        return 'none'
    t = datetime.datetime.fromtimestamp(ns // 10**9)
    return f'{t:%b %d %Y %H:%M:%S}.{ns % 10**9:09d} ({ns // 10**9}.{ns % 10**9:09d})'


def info_text(path):
    """A summary of the bag in the layout of `ros2 bag info`, plus per-file lines and warnings."""
    directory, meta = open_bag(path)
    files = bag_files(directory, meta)
    size = sum(os.path.getsize(os.path.join(directory, f))
               for f in files if os.path.exists(os.path.join(directory, f)))
    pad = ' ' * 19
    start, duration = meta.starting_time, meta.duration
    lines = ['', 'Files:             ' + f'\n{pad}'.join(files or ['(none)']),
             f'Bag size:          {format_size(size)}',
             f'Storage id:        {meta.storage_identifier}',
             f'ROS Distro:        {meta.ros_distro or "unknown"}',
             f'Duration:          {duration // 10**9}.{duration % 10**9:09d}s',
             f'Start:             {format_time(start)}',
             f'End:               {format_time(NO_TIME if start == NO_TIME else start + duration)}',
             f'Messages:          {meta.message_count}']
    topics = [f'Topic: {t.name} | Type: {t.type} | Count: {t.message_count} | '
              f'Serialization Format: {t.serialization_format}' for t in meta.topics.values()]
    lines.append('Topic information: ' + f'\n{pad}'.join(topics or ['(none)']))
    lines += ['Services:          0', 'Service information: ', '']
    by_path = {f.path: f for f in meta.files}
    lines.append('Per file:')
    unfinished = []
    for name in files:
        full = os.path.join(directory, name)
        entry = by_path.get(name)
        counted = (f'{entry.message_count} messages, {entry.duration / 1e9:.3f} s' if entry
                   else 'not in metadata.yaml')
        if not os.path.exists(full):
            state = 'MISSING'
        else:
            closed = read_summary(full) is not None
            state = format_size(os.path.getsize(full)) + (
                ', complete' if closed else ', NO SUMMARY (recording unfinished)')
        if state == 'MISSING' or not closed:
            unfinished.append(name)
        lines.append(f'  {name}: {counted}, {state}')
    if unfinished or len(files) != len(meta.files):
        what = ', '.join(unfinished) or 'files on disk differ from metadata.yaml'
        lines += ['', f'Warning: the bag was not closed cleanly ({what}); metadata.yaml may be '
                      f'out of date: run `lapping-bag recover {path}`']
    return '\n'.join(lines)
