"""The rig's ROS messages built from core chunks, and message classes found by type name."""

import array
import importlib

from builtin_interfaces.msg import Time
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection
import numpy as np
from std_msgs.msg import Header

from lapping_sim.analysis.published import published_chunk, stamp_parts
from lapping_sim.bag.schema import split_type


def to_time(seconds):
    """builtin_interfaces/Time of simulated seconds (NaN, for an empty window: time 0)."""
    sec, nanosec = stamp_parts(seconds)
    return Time(sec=sec, nanosec=nanosec)


def doubles(values):
    """array('d') is what the message setters take without a per-element check; filled
    from the numpy buffer in one copy (no Python loop, no intermediate bytes)."""
    out = array.array('d')
    out.frombytes(memoryview(np.ascontiguousarray(values, dtype=np.float64)).cast('B'))
    return out


def chunk_messages(c, sequence, sample_period, frame_id, end_time):
    """LappingForce and MeshDeflection of one core chunk, stamped at its first sample
    (at end_time, s, if it has none)."""
    p = published_chunk(c, sequence, sample_period, end_time)
    stats = dict(header=Header(stamp=Time(sec=p.sec, nanosec=p.nanosec), frame_id=frame_id),
                 **p.statistics())
    return (LappingForce(force=doubles(p.force), **stats),
            MeshDeflection(deflection=doubles(p.deflection),
                           deflection_rate=doubles(p.deflection_rate), **stats))


def poincare_message(c, sequence, rig, frame_id):
    b, rate = rig.params.backlash, rig.params.backlash * rig.derived.natural_angular_frequency
    return PoincareSection(
        header=Header(stamp=to_time(c.strobe_time[0]), frame_id=frame_id), sequence=sequence,
        strobe_period=rig.derived.strobe_period, first_strobe_time=float(c.strobe_time[0]),
        x=doubles(c.strobe_x), x_dot=doubles(c.strobe_x_dot), deflection=doubles(c.strobe_x * b),
        deflection_rate=doubles(c.strobe_x_dot * rate))


def message_class(type_name):
    """The Python class of 'pkg/msg/Type' (or 'pkg/Type'); ImportError or AttributeError."""
    package, name = split_type(type_name)
    return getattr(importlib.import_module(f'{package}.msg'), name)
