"""Message definitions (MCAP schemas) in the form rosbag2 writes them.

For a ``ros2msg`` schema rosbag2 stores the root type's .msg file as it is on
disk, followed by every type it depends on, depth first, each dependency once,
the dependencies of one type in sorted order, each introduced by::

    <empty line: the "\\n" rosbag2 appends to the text before>
    ================================================================================
    MSG: std_msgs/Header
    <that type's .msg text>

A dependency is named the way the field type is written in the .msg
(``std_msgs/Header``), or ``<package of the referring type>/<Type>`` for a bare
type name. The .msg files come from ``<prefix>/share/<pkg>/msg/<Type>.msg`` on
AMENT_PREFIX_PATH, where a ROS 2 install (and this workspace) installs them.

Everything here is pure except :func:`share_dir_loader`, which reads files.
"""

import os
import re

from lapping_sim.bag.errors import DefinitionNotFoundError

DELIMITER = '=' * 80
ENCODING = 'ros2msg'

# Field types that are not messages (rosidl's primitive types, strings included).
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})

_CONSTANT = re.compile(r'^[A-Za-z0-9_]+\s*=')  # 'NAME=value' after the type: a constant
_TYPE_NAME = re.compile(r'^([A-Za-z0-9_]+)/(?:msg/)?([A-Za-z0-9_]+)$')


def split_type(type_name):
    """'pkg/msg/Type' or 'pkg/Type' -> ('pkg', 'Type'); ValueError for anything else."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise ValueError(f'not a message type name: {type_name!r} (expected pkg/msg/Type)')
    return match.group(1), match.group(2)


def ros2_type_name(type_name):
    """The name rosbag2 and a ROS 2 install use for a topic type: 'pkg/msg/Type'."""
    package, name = split_type(type_name)
    return f'{package}/msg/{name}'


def _field_lines(text):
    """(type token, rest of line) of every field or constant line of a .msg text."""
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if line:
            token, _, rest = line.partition(' ')
            yield token, rest.strip()


def _base_type(token):
    """'pkg/T[3]' -> 'pkg/T', 'string<=8' -> 'string', 'float64[<=4]' -> 'float64'."""
    return token.split('[', 1)[0].split('<=', 1)[0]


def msg_dependencies(text, package):
    """Sorted message types a .msg text refers to (field types that are not primitive)."""
    deps = set()
    for token, _ in _field_lines(text):
        base = _base_type(token)
        if base in PRIMITIVE_TYPES:
            continue
        deps.add(base if '/' in base else f'{package}/{base}')
    return sorted(deps)


def full_text(root_type, load):
    """rosbag2's full ``ros2msg`` text of root_type.

    load(package, name) returns the .msg text of package/name or raises
    DefinitionNotFoundError. Dependency cycles cannot occur in .msg files;
    a depth limit guards against a broken loader anyway.
    """
    seen = set()

    def append(type_name, depth):
        if depth <= 0:
            raise DefinitionNotFoundError(
                f'message definition of {root_type} nests too deeply (at {type_name})')
        package, name = split_type(type_name)
        text = load(package, name)
        for dep in msg_dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                text += f'\n{DELIMITER}\nMSG: {dep}\n' + append(dep, depth - 1)
        return text

    return append(root_type, 50)


def ament_prefixes(environ=None):
    value = (os.environ if environ is None else environ).get('AMENT_PREFIX_PATH', '')
    return [p for p in value.split(os.pathsep) if p]


def share_dir_loader(prefixes=None):
    """A load(package, name) reading <prefix>/share/<package>/msg/<name>.msg (first prefix
    that has it)."""
    prefixes = ament_prefixes() if prefixes is None else list(prefixes)

    def load(package, name):
        for prefix in prefixes:
            path = os.path.join(prefix, 'share', package, 'msg', name + '.msg')
            if os.path.isfile(path):
                with open(path, encoding='utf-8') as f:
                    return f.read()
        raise DefinitionNotFoundError(
            f'no definition of {package}/msg/{name}: {package}/msg/{name}.msg is in no share '
            f'directory of AMENT_PREFIX_PATH ({os.pathsep.join(prefixes) or "empty"}); '
            'source the workspace (launch_scripts/env.sh) that provides it')

    return load


def message_definition(type_name, prefixes=None):
    """Full ros2msg schema text of type_name from the installed .msg files."""
    return full_text(type_name, share_dir_loader(prefixes))


def root_text(schema_text):
    """The root type's own .msg text: the part of a full text before the first delimiter."""
    return schema_text.split('\n' + DELIMITER + '\n', 1)[0]


def has_header_sequence(schema_text):
    """True when the type's first two fields are ``std_msgs/Header header`` and ``uint64 sequence``
    (constants aside): the layout :func:`lapping_sim.bag.cdr.header_sequence` decodes."""
    fields = [(token, rest.split()[0]) for token, rest in _field_lines(root_text(schema_text))
              if rest and not _CONSTANT.match(rest)]
    return fields[:2] == [('std_msgs/Header', 'header'), ('uint64', 'sequence')]
