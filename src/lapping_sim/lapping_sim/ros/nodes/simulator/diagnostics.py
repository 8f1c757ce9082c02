"""The simulator's /diagnostics status, named '<node>: rig' as diagnostic_updater names a
task: health, pace, start-up, commands, counts (keys in docs/reference.md)."""

from lapping_sim.bag.stats import ERROR, OK, WARN
from lapping_sim.ros.diagnostics import diagnostic_array


def diagnostics_message(node):
    """The simulator node's DiagnosticArray, from its state."""
    p = node.p
    rtf, lockstep = p['real_time_factor'], p['lockstep']
    wall, achieved, total = node.pace.rates()
    level, message = OK, 'lockstep' if lockstep else ('paused' if node.paused else 'running')
    if node.failure:
        level, message = ERROR, node.failure
    elif not node.gate.open:
        level, message = OK, node.gate.state
    elif message == 'running' and wall > 0.5 * p['diagnostics_period'] and achieved < 0.9 * rtf:
        level, message = WARN, f'cannot keep up: {achieved:.3g}x of {rtf:g}x'
        node.get_logger().warning(message, throttle_duration_sec=10.0)
    elif node.amplitude.ramp_from is not None:
        level, message = WARN, 'command timeout: ramping T_a to 0'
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
    return diagnostic_array([(f'{node.get_name()}: rig', level, message, values)],
                            node.get_clock().now().to_msg())
