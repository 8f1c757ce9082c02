"""Read the ``sequence`` field of a serialized message without decoding the rest.

The rig's data messages start with ``std_msgs/Header header`` then ``uint64
sequence``. Serialized as ROS 2 does it (a 4-byte encapsulation header, then
the CDR body, alignment counted from the start of the body):

=======  =====================================  =========================
offset   field                                   notes
=======  =====================================  =========================
0        header.stamp.sec (int32)
4        header.stamp.nanosec (uint32)
8        header.frame_id length n (uint32)       n counts the trailing NUL
12       frame_id bytes, NUL                     n bytes
12 + n   padding to 8 (classic CDR / XCDR1)      to 4 in XCDR2
         sequence (uint64)
=======  =====================================  =========================

ROS 2 middlewares (Fast DDS, Cyclone, Connext) publish classic CDR
(encapsulation 0x0000 big-endian / 0x0001 little-endian); XCDR2 plain
encapsulations (0x0006 / 0x0007) cap alignment at 4 bytes and are read too.
"""

import struct

from lapping_sim.bag.errors import CdrError

ENCAPSULATION_HEADER = 4
# encapsulation id -> (byte order, largest alignment)
_ENCAPSULATIONS = {
    0x0000: ('>', 8), 0x0001: ('<', 8),   # CDR_BE, CDR_LE (XCDR1)
    0x0006: ('>', 4), 0x0007: ('<', 4),   # CDR2_BE, CDR2_LE (plain XCDR2)
}


def align(offset, size, max_alignment=8):
    """offset rounded up to a multiple of min(size, max_alignment)."""
    a = min(size, max_alignment)
    return (offset + a - 1) // a * a


def header_sequence_offset(data):
    """(byte offset of ``sequence`` in data, byte order) for a Header-first message."""
    if len(data) < ENCAPSULATION_HEADER + 12:
        raise CdrError(f'serialized message too short for a std_msgs/Header ({len(data)} bytes)')
    kind = (data[0] << 8) | data[1]
    if kind not in _ENCAPSULATIONS:
        raise CdrError(f'unsupported CDR encapsulation 0x{kind:04x}')
    order, max_alignment = _ENCAPSULATIONS[kind]
    (length,) = struct.unpack_from(order + 'I', data, ENCAPSULATION_HEADER + 8)
    body_offset = align(12 + length, 8, max_alignment)
    offset = ENCAPSULATION_HEADER + body_offset
    if offset + 8 > len(data):
        raise CdrError(f'serialized message too short: sequence at byte {offset}, '
                       f'{len(data)} bytes (frame_id length {length})')
    return offset, order


def header_sequence(data):
    """The uint64 following the std_msgs/Header of a serialized message."""
    offset, order = header_sequence_offset(data)
    return struct.unpack_from(order + 'Q', data, offset)[0]
