"""Rebuild a bag whose recorder died: `lapping-bag recover BAG`.

Each MCAP file of the bag that has a summary is kept as it is. A file without
one (the recorder was killed, or the disk filled up) is read record by record
with mcap's StreamReader up to the first record that is incomplete or damaged
(chunk CRC); everything before it - schemas, channels, every complete chunk's
messages, attachments, metadata - is written to a new file with the same name
(through a temporary file and a rename), which gets a summary, a footer and a
fresh ``rosbag2`` metadata record. metadata.yaml is then rewritten from the files.
"""

import dataclasses
from dataclasses import dataclass, field
import os

from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer
import yaml

from lapping_sim.bag.errors import BagError, BagFormatError, BagPathError
from lapping_sim.bag.metadata import BagMetadata, FileInfo, TopicInfo
from lapping_sim.bag.qos import parse_profiles
from lapping_sim.bag.reader import bag_files, read_summary, summary_topics
from lapping_sim.bag.writer import DEFAULT_ROS_DISTRO, LIBRARY, PROFILE, FileSink


@dataclass
class FileReport:
    path: str
    state: str                     # 'complete' (kept), 'recovered' (rewritten)
    messages: int = 0
    chunks: int = 0
    dropped_bytes: int = 0
    stopped_at: str = ''           # why reading stopped, for a rewritten file
    topics: dict = field(default_factory=dict)

    def line(self):
        if self.state == 'complete':
            return f'{self.path}: complete, kept as is ({self.messages} messages)'
        text = (f'{self.path}: rewritten with {self.messages} messages from {self.chunks} '
                'complete chunks')
        if self.dropped_bytes:
            text += f'; dropped the last {self.dropped_bytes} bytes ({self.stopped_at})'
        return text


class _Salvage:
    """Copy the readable prefix of a damaged MCAP file into a new, complete one."""

    def __init__(self, src, dst):
        self.src, self.dst = src, dst
        self.schemas, self.channels = {}, {}      # old id -> new id
        self.channel_topics = {}                  # old channel id -> Channel
        self.schema_records = {}
        self.file = FileInfo(path=os.path.basename(src))
        self.report = FileReport(path=os.path.basename(src), state='recovered')
        self.writer = None
        self.sink = None
        self.ros_distro = ''   # from the file's own rosbag2 metadata record

    def run(self, bag_metadata_for):
        size = os.path.getsize(self.src)
        pending_metadata = []
        with open(self.src, 'rb') as f:
            records = StreamReader(f, emit_chunks=True).records
            good = 0
            while True:
                try:
                    record = next(records)
                except StopIteration:
                    break
                except (McapError, EOFError, ValueError, OverflowError, MemoryError) as exc:
                    self.report.stopped_at = _why(exc)
                    break
                except Exception as exc:   # noqa: BLE001 - struct.error etc. from garbage
                    self.report.stopped_at = _why(exc)
                    break
                if isinstance(record, Chunk):
                    try:
                        inner = breakup_chunk(record, validate_crc=True)
                    except Exception as exc:   # noqa: BLE001 - CRC or decompression failure
                        self.report.stopped_at = f'damaged chunk: {_why(exc)}'
                        break
                    self._start(record.compression)
                    for r in inner:
                        self._record(r)
                    self.report.chunks += 1
                elif isinstance(record, (Schema, Channel, Message)):
                    self._start('')
                    self._record(record)
                elif isinstance(record, Metadata):
                    if record.name == 'rosbag2':
                        self.ros_distro = _distro(record) or self.ros_distro
                    else:
                        pending_metadata.append(record)
                elif isinstance(record, Attachment):
                    pending_metadata.append(record)
                elif isinstance(record, (DataEnd, Footer)):
                    break
                good = f.tell()
        self.report.dropped_bytes = max(0, size - good) if self.report.stopped_at else 0
        self._start('zstd')
        for r in pending_metadata:
            if isinstance(r, Metadata):
                self.writer.add_metadata(r.name, r.metadata)
            else:
                self.writer.add_attachment(r.create_time, r.log_time, r.name, r.media_type, r.data)
        self.report.messages = self.file.message_count
        self.writer.add_metadata('rosbag2', {
            'serialized_metadata': bag_metadata_for(self.file, self.report.topics).serialized()})
        self.writer.finish()
        self.sink.close()

    def _start(self, compression):
        if self.writer is not None:
            return
        self.sink = FileSink(self.dst)
        self.writer = Writer(self.sink, compression=CompressionType.ZSTD if compression == 'zstd'
                             else CompressionType.NONE)
        self.writer.start(profile=PROFILE, library=LIBRARY)

    def _record(self, r):
        if isinstance(r, Schema):
            if r.id not in self.schemas:
                self.schemas[r.id] = self.writer.register_schema(r.name, r.encoding, r.data)
                self.schema_records[r.id] = r
        elif isinstance(r, Channel):
            if r.id not in self.channels:
                self.channels[r.id] = self.writer.register_channel(
                    r.topic, r.message_encoding, self.schemas.get(r.schema_id, 0), r.metadata)
                self.channel_topics[r.id] = r
                schema = self.schema_records.get(r.schema_id)
                self.report.topics[r.topic] = [
                    schema.name if schema else '', r.message_encoding,
                    parse_profiles(r.metadata.get('offered_qos_profiles', '')),
                    r.metadata.get('topic_type_hash', ''), 0]
        elif isinstance(r, Message) and r.channel_id in self.channels:
            self.writer.add_message(self.channels[r.channel_id], r.log_time, r.data,
                                    r.publish_time, r.sequence)
            self.file.add(r.log_time)
            self.report.topics[self.channel_topics[r.channel_id].topic][4] += 1


def _distro(record):
    try:
        doc = yaml.safe_load(record.metadata.get('serialized_metadata', ''))
        return str(doc.get('ros_distro') or '')
    except Exception:   # noqa: BLE001 - a damaged record only loses the distro name
        return ''


def _why(exc):
    text = str(exc) or type(exc).__name__
    return f'incomplete or damaged record ({text})'


def _merge(infos, topics):
    """Add per-file topic tuples (type, format, qos, hash, count) to name -> TopicInfo."""
    for name, (type_name, fmt, qos, type_hash, count) in topics.items():
        info = infos.get(name)
        if info is None:
            info = infos[name] = TopicInfo(name=name, type=type_name, serialization_format=fmt,
                                           offered_qos_profiles=list(qos),
                                           type_description_hash=type_hash)
        info.message_count += count


def recover(path, log=print):
    """Recover the bag directory at path; returns (BagMetadata, [FileReport])."""
    if not os.path.isdir(path):
        raise BagFormatError(f'{path}: no such bag directory')
    try:
        old = BagMetadata.load(path)
    except BagError:
        old = None
    files = bag_files(path, old)
    if not files:
        raise BagFormatError(f'{path}: no MCAP file to recover (expected '
                             f'{os.path.basename(os.path.abspath(path))}_0.mcap)')
    meta = BagMetadata(ros_distro=old.ros_distro if old else '')
    if old and old.custom_data:
        meta.custom_data = old.custom_data
    reports = []

    for name in files:
        full = os.path.join(path, name)
        if not os.path.exists(full):
            log(f'{name}: listed in metadata.yaml but missing; left out')
            continue
        summary = read_summary(full)
        if summary is not None and summary.statistics is not None:
            st = summary.statistics
            info = FileInfo(path=name, message_count=st.message_count)
            if st.message_count:
                info.starting_time = st.message_start_time
                info.duration = st.message_end_time - st.message_start_time
            meta.files.append(info)
            topics = summary_topics(summary)
            _merge(meta.topics, topics)
            report = FileReport(path=name, state='complete', messages=st.message_count)
        else:
            tmp = os.path.join(path, f'.{name}.recover')
            if os.path.exists(tmp):
                os.unlink(tmp)
            salvage = _Salvage(full, tmp)

            def bag_metadata_for(file_info, topics, salvage=salvage):   # called in this pass
                merged = {k: dataclasses.replace(v) for k, v in meta.topics.items()}
                _merge(merged, topics)
                return BagMetadata(files=list(meta.files) + [file_info], topics=merged,
                                   ros_distro=meta.ros_distro or salvage.ros_distro
                                   or DEFAULT_ROS_DISTRO)

            try:
                salvage.run(bag_metadata_for)
                os.replace(tmp, full)
            except OSError as exc:
                if salvage.sink is not None:
                    salvage.sink.close(sync=False)
                if os.path.exists(tmp):
                    os.unlink(tmp)
                raise BagPathError(f'cannot rewrite {full}: {exc.strerror or exc} (the original '
                                   'file is unchanged)') from None
            salvage.file.path = name
            meta.ros_distro = meta.ros_distro or salvage.ros_distro
            meta.files.append(salvage.file)
            _merge(meta.topics, salvage.report.topics)
            report = salvage.report
        reports.append(report)
        log(report.line())
    meta.ros_distro = meta.ros_distro or DEFAULT_ROS_DISTRO
    meta.write(path)
    log(f'{path}: metadata.yaml rewritten: {len(meta.files)} files, '
        f'{meta.message_count} messages, {len(meta.topics)} topics')
    return meta, reports
