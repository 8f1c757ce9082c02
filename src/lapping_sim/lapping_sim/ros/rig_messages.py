"""The rig's ROS messages built from core chunks and node state."""

import array

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection
from std_msgs.msg import Header

from lapping_sim.analysis.published import published_chunk, stamp_parts
from lapping_sim.ros.watch import HARDWARE_ID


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


def diagnostics_message(node):
    """The simulator's /diagnostics message, named '<node>: rig' as diagnostic_updater names
    a task: health, pace, start-up, commands, counts (keys in README.md)."""
    p = node.p
    rtf, lockstep = p['real_time_factor'], p['lockstep']
    wall, achieved, total = node.pace.rates()
    level, message = DiagnosticStatus.OK, 'lockstep' if lockstep else (
        'paused' if node.paused else 'running')
    if node.failure:
        level, message = DiagnosticStatus.ERROR, node.failure
    elif not node.gate.open:
        level, message = DiagnosticStatus.OK, node.gate.state
    elif message == 'running' and wall > 0.5 * p['diagnostics_period'] and achieved < 0.9 * rtf:
        level, message = DiagnosticStatus.WARN, f'cannot keep up: {achieved:.3g}x of {rtf:g}x'
        node.get_logger().warning(message, throttle_duration_sec=10.0)
    elif node.amplitude.ramp_from is not None:
        level, message = DiagnosticStatus.WARN, 'command timeout: ramping T_a to 0'
    values = dict(sim_time=f'{node.rig.time:.9f}', real_time_factor_requested=rtf,
                  real_time_factor_window=achieved, real_time_factor_total=total,
                  sequence=node.sequence, ultrasonic_amplitude=node.rig.amplitude,
                  commanded_amplitude=node.amplitude.value, overruns=node.pace.overruns,
                  refused_parameters=p.refused, paused=node.paused, lockstep=lockstep,
                  start=node.gate.state, step_chunks_owed=node.rig_services.owed,
                  integration='failed' if node.failure else 'ok',
                  commands_taken=node.inbox.taken, commands_superseded=node.inbox.superseded,
                  chunks_taken_ahead=node.ahead.taken,
                  chunks_discarded_ahead=node.ahead.discarded,
                  **node.amplitude.counts)
    status = DiagnosticStatus(level=level, name=f'{node.get_name()}: rig', message=message,
                              hardware_id=HARDWARE_ID,
                              values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
    return DiagnosticArray(header=Header(stamp=node.get_clock().now().to_msg()), status=[status])
