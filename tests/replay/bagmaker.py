"""Rig bags written by rosbags' own writer from core runs: analysis input independent of the
recorder."""

from rosbags.rosbag2 import StoragePlugin, Writer

from lapping_sim.bag.replay import typestore
from lapping_sim.core.params import DEFAULT_PUBLISH_SAMPLE_RATE
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig

CHUNK_SECONDS = 0.01


def write_rig_bag(path, schedule, preset='paper-regimes', corrupt=None):
    """schedule: [(T_a in N m, simulated seconds)]; corrupt(kind, message) may spoil messages."""
    store = typestore()
    m = {name: store.types[f'lapping_msgs/msg/{name}']
         for name in ('LappingForce', 'MeshDeflection', 'PoincareSection')}
    header_t = store.types['std_msgs/msg/Header']
    time_t = store.types['builtin_interfaces/msg/Time']
    rig = LappingRig(load_preset(preset))
    decimation = rig.decimation_for(DEFAULT_PUBLISH_SAMPLE_RATE)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {name: writer.add_connection(topic, f'lapping_msgs/msg/{name}', typestore=store)
                 for name, topic in (('LappingForce', '/lapping/force'),
                                     ('MeshDeflection', '/lapping/deflection'),
                                     ('PoincareSection', '/lapping/poincare'))}
        sequence = strobe_sequence = 0
        for amplitude, seconds in schedule:
            rig.amplitude = amplitude
            for _ in range(round(seconds / CHUNK_SECONDS)):
                c = rig.advance(rig.steps_for(CHUNK_SECONDS), decimation=decimation)
                sequence += 1
                stamp = float(c.time[0])
                header = header_t(stamp=time_t(sec=int(stamp), nanosec=int(stamp % 1 * 1e9)),
                                  frame_id='mesh')
                stats = dict(sequence=sequence, sample_period=decimation * rig.grid.step_seconds,
                             ultrasonic_amplitude=amplitude, peak_force=c.peak_force,
                             rms_force=c.rms_force, min_deflection=c.min_deflection,
                             max_deflection=c.max_deflection,
                             drive_side_impacts=c.drive_side_impacts,
                             back_side_impacts=c.back_side_impacts)
                messages = [('LappingForce', m['LappingForce'](header=header, force=c.force,
                                                                **stats)),
                            ('MeshDeflection', m['MeshDeflection'](
                                header=header, deflection=c.deflection,
                                deflection_rate=c.deflection_rate, **stats))]
                if len(c.strobe_time):
                    strobe_sequence += 1
                    messages.append(('PoincareSection', m['PoincareSection'](
                        header=header, sequence=strobe_sequence,
                        strobe_period=rig.derived.strobe_period,
                        first_strobe_time=float(c.strobe_time[0]), x=c.strobe_x,
                        x_dot=c.strobe_x_dot,
                        deflection=c.strobe_x * rig.params.backlash,
                        deflection_rate=c.strobe_x_dot * rig.params.backlash
                        * rig.derived.natural_angular_frequency)))
                log_time = int(rig.time * 1e9)
                for name, message in messages:
                    if corrupt:
                        message = corrupt(name, message)
                    writer.write(conns[name], log_time,
                                 store.serialize_cdr(message, message.__msgtype__))
    return path
