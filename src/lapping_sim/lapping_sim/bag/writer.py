"""A rosbag2-compatible MCAP bag writer without ROS: a directory with metadata.yaml and
``<name>_0.mcap``, ``<name>_1.mcap``, ... (split by size or duration, as ``ros2 bag record``).

Usage, like foxglove's mcap Writer::

    bag = BagWriter('run1', max_bag_size=0, max_bag_duration=0, compression='zstd')
    bag.start()
    bag.register('/lapping/force', 'lapping_msgs/msg/LappingForce',
                 qos=[profile], type_hash='RIHS01_...')
    bag.add('/lapping/force', cdr_bytes, log_time=ns, publish_time=ns)
    bag.flush()      # closes the current chunk and hands it to the OS (crash safety)
    bag.finish()     # summary, footer, metadata.yaml

Each MCAP file is what rosbag2's MCAP storage plugin writes: profile ``ros2``,
``ros2msg`` schemas (full text, see schema.py), channels with message
encoding ``cdr`` and metadata ``offered_qos_profiles`` (YAML string) and
``topic_type_hash``, a ``rosbag2`` metadata record holding the bag metadata
(written when the file opens and again when it closes), zstd-compressed chunks
with CRCs, message indexes and a summary.

Chunks and flushing: the mcap Writer closes a chunk when it exceeds
``chunk_size`` bytes; :meth:`flush` (mcap's public ``Writer.flush``) closes it
early. The recorder calls it every ``flush_period``, so a process killed with
SIGKILL loses at most that much: every chunk already written is complete and
``lapping-bag recover`` keeps it.

Write failures (disk full, file size limit, I/O error): the file is cut back to
the end of the last complete record (chunk and message indexes are written in
whole records), so it stays a valid MCAP prefix, and :class:`BagWriteError`
says so; later calls fail fast. ``lapping-bag recover`` then rebuilds summary and
metadata.yaml from what is on disk.
"""

import errno
import os

from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, IndexType, Writer

from lapping_sim.bag import schema as schemas
from lapping_sim.bag.errors import BagConfigError, BagExistsError, BagPathError, BagWriteError
from lapping_sim.bag.metadata import BagMetadata, FileInfo, TopicInfo
from lapping_sim.bag.qos import profiles_yaml

PROFILE = 'ros2'
LIBRARY = f'lapping_sim bag; {LIBRARY_IDENTIFIER}'
MIN_SPLIT_SIZE = 1024          # bytes; what rosbag2's MCAP plugin accepts as smallest split size
DEFAULT_CHUNK_SIZE = 1 << 20   # bytes of uncompressed records per chunk
COMPRESSIONS = {'zstd': CompressionType.ZSTD, 'none': CompressionType.NONE}
DEFAULT_ROS_DISTRO = 'kilted'  # the distribution of the project's ROS 2 wheels


class FileSink:
    """Unbuffered output file for the mcap Writer that tracks where the last whole write ended.

    The mcap Writer hands its stream whole records (or whole groups of them) per write
    call, so the end of the last successful write is always a record boundary.
    """

    def __init__(self, path):
        self.path = path
        self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, 'O_CLOEXEC', 0),
                          0o644)
        self.position = 0   # bytes handed to the OS so far
        self.good = 0       # end of the last complete write

    def write(self, data):
        view = memoryview(data).cast('B')
        while view:
            n = os.write(self.fd, view)
            if n <= 0:
                raise OSError(errno.EIO, 'write returned no progress')
            self.position += n
            view = view[n:]
        self.good = self.position
        return len(data)

    def tell(self):
        return self.position

    def flush(self):
        pass   # nothing is buffered in this process

    def cut_back(self):
        """Drop a partly written record after a failed write (best effort)."""
        try:
            os.ftruncate(self.fd, self.good)
            self.position = self.good
        except OSError:
            pass

    def close(self, sync=True):
        if self.fd is None:
            return
        try:
            if sync:
                os.fsync(self.fd)
        finally:
            os.close(self.fd)
            self.fd = None


class _Topic:
    def __init__(self, info, schema_text, schema_encoding):
        self.info = info
        self.schema_text = schema_text
        self.schema_encoding = schema_encoding
        self.channel_id = None   # in the current file


class BagWriter:
    def __init__(self, path, *, max_bag_size=0, max_bag_duration=0, compression='zstd',
                 chunk_size=DEFAULT_CHUNK_SIZE, ros_distro=None, prefixes=None):
        if compression not in COMPRESSIONS:
            raise BagConfigError(f'compression {compression!r}: must be one of '
                                 f'{", ".join(COMPRESSIONS)}')
        if max_bag_size < 0 or (0 < max_bag_size < MIN_SPLIT_SIZE):
            raise BagConfigError(f'max_bag_size {max_bag_size}: must be 0 (no split) or at least '
                                 f'{MIN_SPLIT_SIZE} bytes')
        if max_bag_duration < 0:
            raise BagConfigError(f'max_bag_duration {max_bag_duration}: must be 0 (no split) '
                                 'or positive (seconds)')
        if chunk_size < 1:
            raise BagConfigError(f'chunk_size {chunk_size}: must be positive')
        self.path = os.path.normpath(os.fspath(path))
        self.name = os.path.basename(os.path.abspath(self.path))
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(round(max_bag_duration * 1e9))
        self.compression = compression
        # With size splitting, keep chunks well below the split size so files end near it.
        self.chunk_size = min(chunk_size, max(MIN_SPLIT_SIZE, self.max_bag_size // 4)) \
            if self.max_bag_size else chunk_size
        self.prefixes = prefixes
        self.metadata = BagMetadata(ros_distro=ros_distro if ros_distro is not None
                                    else os.environ.get('ROS_DISTRO') or DEFAULT_ROS_DISTRO)
        self.topics = {}
        self.error = None        # BagWriteError once writing failed
        self.closed_bytes = 0    # sizes of the files already closed
        self._sink = self._mcap = None
        self._schema_ids = {}
        self.started = self.finished = False

    # -- public API -------------------------------------------------------------------------

    def start(self):
        if self.started:
            return self
        if os.path.lexists(self.path):
            raise BagExistsError(f'bag directory {self.path} already exists; a bag is never '
                                 'overwritten (as with ros2 bag record): choose another output '
                                 'or remove it')
        try:
            os.makedirs(self.path)
        except OSError as exc:
            raise BagPathError(f'cannot create bag directory {self.path}: '
                               f'{exc.strerror or exc}') from None
        self.started = True
        self._open_file()
        self.metadata.write(self.path)
        return self

    def register(self, topic, type_name, *, schema=None, qos=(), type_hash='',
                 serialization_format='cdr', schema_encoding=schemas.ENCODING):
        """Declare a topic; schema: full text, by default built from the installed .msg files."""
        self._check_open()
        if topic in self.topics:
            return self.topics[topic].info
        type_name = schemas.ros2_type_name(type_name)
        if schema is None:
            schema = schemas.message_definition(type_name, self.prefixes)
        info = TopicInfo(name=topic, type=type_name, serialization_format=serialization_format,
                         offered_qos_profiles=[dict(p) for p in qos],
                         type_description_hash=type_hash or '')
        entry = self.topics[topic] = _Topic(info, schema, schema_encoding)
        self.metadata.topics[topic] = info
        self._guard(self._add_channel, entry)
        return info

    def add(self, topic, data, log_time, publish_time=None, sequence=0):
        """Write one serialized message (bytes as received) with its times in ns since epoch."""
        self._check_open()
        entry = self.topics.get(topic)
        if entry is None:
            raise KeyError(f'topic {topic!r} not registered')
        current = self.metadata.files[-1]
        if current.message_count and (
                (self.max_bag_size and self._sink.position >= self.max_bag_size)
                or (self.max_bag_duration_ns
                    and log_time - current.starting_time > self.max_bag_duration_ns)):
            self.split()
            current = self.metadata.files[-1]
        self._guard(self._mcap.add_message, entry.channel_id, log_time, data,
                    log_time if publish_time is None else publish_time, sequence & 0xFFFFFFFF)
        current.add(log_time)
        entry.info.message_count += 1

    def flush(self):
        """Close the chunk in progress (if it holds messages) and hand everything to the OS."""
        self._check_open()
        self._guard(self._mcap.flush)

    def split(self):
        """Close the current file and continue in the next one (metadata.yaml rewritten)."""
        self._check_open()
        self._guard(self._close_file)
        self._open_file()
        self._guard(self.metadata.write, self.path)

    def finish(self):
        """Summary and footer of the last file, then metadata.yaml. Safe to call twice."""
        if not self.started or self.finished:
            return self.metadata
        self.finished = True
        if self.error is None:
            self._guard(self._close_file)
            self.metadata.write(self.path)
        elif self._sink is not None:
            self._sink.close(sync=False)
        return self.metadata

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.finish()

    @property
    def current_file(self):
        files = self.metadata.files
        return os.path.join(self.path, files[-1].path) if files else None

    @property
    def bytes_written(self):
        return self.closed_bytes + (self._sink.position if self._sink else 0)

    # -- internals --------------------------------------------------------------------------

    def _check_open(self):
        if self.error is not None:
            raise self.error
        if not self.started or self.finished:
            raise RuntimeError('bag writer not started or already finished')

    def _guard(self, fn, *args):
        try:
            return fn(*args)
        except BagWriteError as exc:
            self.error = exc
            raise
        except OSError as exc:
            if self._sink is not None:
                self._sink.cut_back()
            where = self.current_file or self.path
            kept = f'{self._sink.good} bytes' if self._sink else 'nothing'
            self.error = BagWriteError(
                f'cannot write {where}: {exc.strerror or exc}; recording stopped. Everything '
                f'written before is kept ({kept} of the current file, complete chunks only); '
                f'run `lapping-bag recover {self.path}` to make the bag readable')
            raise self.error from None

    def _open_file(self):
        index = len(self.metadata.files)
        relative = f'{self.name}_{index}.mcap'
        full = os.path.join(self.path, relative)
        try:
            self._sink = FileSink(full)
        except OSError as exc:
            self.error = BagPathError(f'cannot create {full}: {exc.strerror or exc}')
            raise self.error from None
        self.metadata.files.append(FileInfo(path=relative))
        self._mcap = Writer(self._sink, chunk_size=self.chunk_size,
                            compression=COMPRESSIONS[self.compression],
                            index_types=IndexType.ALL, enable_crcs=True)
        self._schema_ids = {}

        def begin():
            self._mcap.start(profile=PROFILE, library=LIBRARY)
            self._write_metadata_record()
            for entry in self.topics.values():
                self._add_channel(entry)
        self._guard(begin)

    def _close_file(self):
        self._write_metadata_record()
        self._mcap.finish()
        self._sink.close()
        self.closed_bytes += self._sink.position
        self._sink = self._mcap = None

    def _write_metadata_record(self):
        self._mcap.add_metadata('rosbag2', {'serialized_metadata': self.metadata.serialized()})

    def _add_channel(self, entry):
        info = entry.info
        schema_id = self._schema_ids.get(info.type)
        if schema_id is None:
            schema_id = self._mcap.register_schema(name=info.type, encoding=entry.schema_encoding,
                                                   data=entry.schema_text.encode())
            self._schema_ids[info.type] = schema_id
        entry.channel_id = self._mcap.register_channel(
            topic=info.name, message_encoding=info.serialization_format, schema_id=schema_id,
            metadata={'offered_qos_profiles': profiles_yaml(info.offered_qos_profiles),
                      'topic_type_hash': info.type_description_hash})
