"""metadata.yaml of a rosbag2 bag, version 9, laid out as rosbag2 (Jazzy and later) writes it.

::

    rosbag2_bagfile_information:
      version: 9
      storage_identifier: mcap
      duration: {nanoseconds: N}                    # last message - first message (log time)
      starting_time: {nanoseconds_since_epoch: N}
      message_count: N
      topics_with_message_count:
        - topic_metadata:
            name: /lapping/force
            type: lapping_msgs/msg/LappingForce
            serialization_format: cdr
            offered_qos_profiles: [<profile dicts, see qos.py>]
            type_description_hash: RIHS01_<64 hex digits>
          message_count: N
      compression_format: ""                        # MCAP chunk compression is inside the file
      compression_mode: ""
      relative_file_paths: [<name>_0.mcap, ...]
      files:
        - path: <name>_0.mcap
          starting_time: {nanoseconds_since_epoch: N}
          duration: {nanoseconds: N}
          message_count: N
      custom_data: ~
      ros_distro: kilted

The same mapping without the top-level key is what the MCAP storage plugin
stores in each file's ``rosbag2`` metadata record (key ``serialized_metadata``),
which is where rosbag2 reads the metadata version when it opens a file.
"""

from dataclasses import dataclass, field
import os
import tempfile

import yaml

from lapping_sim.bag.errors import BagFormatError, BagPathError
from lapping_sim.bag.qos import parse_profiles

VERSION = 9
FILENAME = 'metadata.yaml'
TOP_KEY = 'rosbag2_bagfile_information'
NO_TIME = 2**63 - 1   # rosbag2's starting time of a file without messages (time_point::max)


@dataclass
class TopicInfo:
    name: str
    type: str
    serialization_format: str = 'cdr'
    offered_qos_profiles: list = field(default_factory=list)
    type_description_hash: str = ''
    message_count: int = 0

    def to_dict(self):
        return {'topic_metadata': {
                    'name': self.name, 'type': self.type,
                    'serialization_format': self.serialization_format,
                    'offered_qos_profiles': [dict(p) for p in self.offered_qos_profiles],
                    'type_description_hash': self.type_description_hash},
                'message_count': self.message_count}


@dataclass
class FileInfo:
    path: str
    starting_time: int = NO_TIME
    duration: int = 0
    message_count: int = 0

    @property
    def end_time(self):
        return None if self.message_count == 0 else self.starting_time + self.duration

    def add(self, log_time):
        if self.message_count == 0:
            self.starting_time, self.duration = log_time, 0
        elif log_time < self.starting_time:
            self.duration += self.starting_time - log_time
            self.starting_time = log_time
        else:
            self.duration = max(self.duration, log_time - self.starting_time)
        self.message_count += 1

    def to_dict(self):
        return {'path': self.path,
                'starting_time': {'nanoseconds_since_epoch': self.starting_time},
                'duration': {'nanoseconds': self.duration},
                'message_count': self.message_count}


@dataclass
class BagMetadata:
    files: list = field(default_factory=list)          # FileInfo
    topics: dict = field(default_factory=dict)          # name -> TopicInfo, in creation order
    ros_distro: str = ''
    version: int = VERSION
    storage_identifier: str = 'mcap'
    compression_format: str = ''
    compression_mode: str = ''
    custom_data: dict | None = None

    @property
    def message_count(self):
        return sum(t.message_count for t in self.topics.values())

    @property
    def starting_time(self):
        starts = [f.starting_time for f in self.files if f.message_count]
        return min(starts) if starts else NO_TIME

    @property
    def duration(self):
        ends = [f.end_time for f in self.files if f.message_count]
        return max(ends) - self.starting_time if ends else 0

    @property
    def relative_file_paths(self):
        return [f.path for f in self.files]

    def to_dict(self):
        """The mapping under rosbag2_bagfile_information, in rosbag2's key order."""
        return {
            'version': self.version,
            'storage_identifier': self.storage_identifier,
            'duration': {'nanoseconds': self.duration},
            'starting_time': {'nanoseconds_since_epoch': self.starting_time},
            'message_count': self.message_count,
            'topics_with_message_count': [t.to_dict() for t in self.topics.values()],
            'compression_format': self.compression_format,
            'compression_mode': self.compression_mode,
            'relative_file_paths': self.relative_file_paths,
            'files': [f.to_dict() for f in self.files],
            'custom_data': self.custom_data,
            'ros_distro': self.ros_distro,
        }

    def serialized(self):
        """YAML of to_dict(): the MCAP 'rosbag2' metadata record's serialized_metadata."""
        return dump_yaml(self.to_dict())

    def to_yaml(self):
        return dump_yaml({TOP_KEY: self.to_dict()})

    def write(self, directory):
        """Write <directory>/metadata.yaml atomically (a crash leaves the old or the new one)."""
        write_atomic(os.path.join(directory, FILENAME), self.to_yaml().encode())

    @classmethod
    def from_dict(cls, info):
        def ns(node, key):
            return int((node or {}).get(key, 0))

        topics = {}
        for item in info.get('topics_with_message_count') or []:
            t = item['topic_metadata']
            topics[t['name']] = TopicInfo(
                name=t['name'], type=t['type'],
                serialization_format=t.get('serialization_format', 'cdr'),
                offered_qos_profiles=parse_profiles(t.get('offered_qos_profiles')),
                type_description_hash=t.get('type_description_hash', ''),
                message_count=int(item.get('message_count', 0)))
        files = [FileInfo(path=f['path'], starting_time=ns(f.get('starting_time'),
                                                           'nanoseconds_since_epoch'),
                          duration=ns(f.get('duration'), 'nanoseconds'),
                          message_count=int(f.get('message_count', 0)))
                 for f in info.get('files') or []]
        if not files:   # metadata older than version 5 lists paths only
            files = [FileInfo(path=p) for p in info.get('relative_file_paths') or []]
        return cls(files=files, topics=topics, ros_distro=info.get('ros_distro') or '',
                   version=int(info.get('version', VERSION)),
                   storage_identifier=info.get('storage_identifier', 'mcap'),
                   compression_format=info.get('compression_format') or '',
                   compression_mode=info.get('compression_mode') or '',
                   custom_data=info.get('custom_data'))

    @classmethod
    def load(cls, directory):
        path = os.path.join(directory, FILENAME)
        try:
            with open(path, encoding='utf-8') as f:
                doc = yaml.safe_load(f)
        except FileNotFoundError:
            raise BagFormatError(f'{directory}: not a bag directory (no {FILENAME})') from None
        except (OSError, yaml.YAMLError) as exc:
            raise BagFormatError(f'cannot read {path}: {exc}') from None
        if not isinstance(doc, dict) or not isinstance(doc.get(TOP_KEY), dict):
            raise BagFormatError(f'{path}: no {TOP_KEY} mapping; not a rosbag2 metadata file')
        try:
            return cls.from_dict(doc[TOP_KEY])
        except (KeyError, TypeError, ValueError) as exc:
            raise BagFormatError(f'{path}: malformed ({type(exc).__name__}: {exc})') from None


class _Dumper(yaml.SafeDumper):
    """Block style with sequences indented under their key and null as '~', as yaml-cpp writes."""

    def increase_indent(self, flow=False, indentless=False):
        return super().increase_indent(flow, False)


_Dumper.add_representer(type(None),
                        lambda dumper, _: dumper.represent_scalar('tag:yaml.org,2002:null', '~'))


def dump_yaml(data):
    return yaml.dump(data, Dumper=_Dumper, default_flow_style=False, sort_keys=False,
                     allow_unicode=True, width=1000)


def write_atomic(path, data):
    """Write bytes to path through a temporary file in the same directory and a rename."""
    directory = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix='.' + os.path.basename(path) + '.', dir=directory)
    except OSError as exc:
        raise BagPathError(f'cannot write {path}: {exc.strerror or exc}') from None
    try:
        with os.fdopen(fd, 'wb') as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise BagPathError(f'cannot write {path}: {exc.strerror or exc}') from None
