"""The simulator node (`ros2 run lapping_sim simulator`): the lapping rig in scaled real time.

Every chunk_period of wall time (steady clock) the node integrates
real_time_factor x chunk_period of simulated time with the core (whole steps,
the remainder carried to the next chunk so time does not drift), carrying the
state, and publishes the chunk. A tick that comes late by whole periods (rcl
skips the periods a late timer missed) integrates them too, up to
MAX_CATCH_UP, while a chunk takes less than a period to compute; beyond that
simulated time falls behind, and /diagnostics says so (WARN, achieved
real-time factor, overruns), as does a throttled log warning. Choices, so
that consumers can rely on them:

* header.stamp of force / deflection: simulated time of the chunk's first
  sample (sample k at stamp + k sample_period; samples sit on global step
  indices divisible by the decimation, so chunking never moves them); a chunk
  with no sample is stamped with its end time. PoincareSection: time of its
  first strobe; it is published only for chunks that hold strobes, with its
  own consecutive sequence. /clock: simulated time after the last chunk.
* An amplitude command (topic or the ultrasonic_amplitude parameter) takes
  effect at the next chunk. Non-finite or negative: rejected; above
  max_amplitude: clamped; both counted and warned about (throttled).
* A valid run-time change of a rig parameter rebuilds the rig at the current
  physical state (delta, d delta/dt) and simulated time (rounded up to the
  new step grid); ultrasonic_amplitude alone only commands T_a.
* reset: t = 0, static equilibrium, T_a = the ultrasonic_amplitude parameter;
  sequence numbers go on. A non-finite state stops the integration (ERROR in
  /diagnostics) until reset. In lockstep leave command_timeout at 0 for
  bit-exact runs (the dead-man switch runs on the wall clock).
"""

import argparse
import array
import math
import sys
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection
from lapping_msgs.srv import Step
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64, Header
from std_srvs.srv import Trigger

from . import qos as profiles
from . import sim_params
from .core.errors import ParameterError, PresetError
from .core.rig import LappingRig


MAX_CATCH_UP = 10  # chunk periods one chunk may integrate after the timer missed some


def to_time(seconds):
    sec, nanosec = divmod(round(seconds * 1e9), 10**9)
    return Time(sec=sec, nanosec=nanosec)


def doubles(values):
    """array('d') is what the message setters take without a per-element check."""
    return array.array('d', values.tobytes())


def chunk_messages(c, sequence, sample_period, header):
    """LappingForce and MeshDeflection of one core chunk."""
    stats = dict(header=header, sequence=sequence, sample_period=sample_period,
                 ultrasonic_amplitude=c.amplitude, peak_force=c.peak_force,
                 rms_force=c.rms_force, min_deflection=c.min_deflection,
                 max_deflection=c.max_deflection, drive_side_impacts=c.drive_side_impacts,
                 back_side_impacts=c.back_side_impacts)
    return (LappingForce(force=doubles(c.force), **stats),
            MeshDeflection(deflection=doubles(c.deflection),
                           deflection_rate=doubles(c.deflection_rate), **stats))


def poincare_message(c, sequence, rig, frame_id):
    b, rate = rig.params.backlash, rig.params.backlash * rig.derived.natural_angular_frequency
    return PoincareSection(
        header=Header(stamp=to_time(c.strobe_time[0]), frame_id=frame_id), sequence=sequence,
        strobe_period=rig.derived.strobe_period, first_strobe_time=float(c.strobe_time[0]),
        x=doubles(c.strobe_x), x_dot=doubles(c.strobe_x_dot), deflection=doubles(c.strobe_x * b),
        deflection_rate=doubles(c.strobe_x_dot * rate))


def diagnostics(node):
    """The node's /diagnostics message: health, pace, commands, counts."""
    rtf, lockstep = node.settings['real_time_factor'], node.settings['lockstep']
    wall, achieved, total = node.pace.rates()
    level, message = DiagnosticStatus.OK, 'lockstep' if lockstep else (
        'paused' if node.paused else 'running')
    if node.failed:
        level, message = DiagnosticStatus.ERROR, 'integration stopped: non-finite state'
    elif message == 'running' and wall > 0.5 * node.settings['diagnostics_period'] \
            and achieved < 0.9 * rtf:
        level, message = DiagnosticStatus.WARN, f'cannot keep up: {achieved:.3g}x of {rtf:g}x'
        node.get_logger().warning(message, throttle_duration_sec=10.0)
    elif node.amplitude.ramp_from is not None:
        level, message = DiagnosticStatus.WARN, 'command timeout: ramping T_a to 0'
    values = dict(sim_time=f'{node.rig.time:.9f}', real_time_factor_requested=rtf,
                  real_time_factor_window=achieved, real_time_factor_total=total,
                  sequence=node.sequence, ultrasonic_amplitude=node.rig.amplitude,
                  commanded_amplitude=node.amplitude.value, overruns=node.pace.overruns,
                  refused_parameters=node.refused, paused=node.paused, lockstep=lockstep,
                  integration='failed' if node.failed else 'ok', **node.amplitude.counts)
    status = DiagnosticStatus(level=level, name=f'{node.get_name()}: rig', message=message,
                              hardware_id='lapping_sim',
                              values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
    return DiagnosticArray(header=Header(stamp=node.get_clock().now().to_msg()), status=[status])


def rebuilt(rig, params):
    """A rig of new parameters at the physical state (delta, d delta/dt) of rig, its time
    rounded up to the new step grid (so time and, if the grid is unchanged, phases go on)."""
    x, x_dot = rig.state()
    new = LappingRig(params)
    scale = rig.params.backlash / params.backlash
    wn = rig.derived.natural_angular_frequency / new.derived.natural_angular_frequency
    new.set_state(x * scale, x_dot * scale * wn,
                  step=math.ceil(rig.time / new.grid.step_seconds - 1e-9))
    return new


class Amplitude:
    """T_a for the next chunk: commands checked, clamped and counted; dead-man ramp to 0."""

    def __init__(self, logger, value):
        self.logger, self.counts = logger, dict(commands=0, rejected=0, clamped=0)
        self.set(value)

    def set(self, value):
        self.value, self.ramp_from, self.last = value, None, time.monotonic()

    def command(self, value, limit):
        self.counts['commands'] += 1
        if not (math.isfinite(value) and value >= 0.0):
            self.counts['rejected'] += 1
            self.logger.warning(f'rejected amplitude command {value!r} N m: must be finite '
                                'and >= 0', throttle_duration_sec=1.0)
            return
        if value > limit:
            self.counts['clamped'] += 1
            self.logger.warning(f'amplitude command {value!r} N m clamped to max_amplitude '
                                f'= {limit:g}', throttle_duration_sec=1.0)
        self.set(min(value, limit))

    def watchdog(self, now, elapsed, timeout, ramp_time):
        """With no valid command for timeout s (steady clock), ramp to 0 over ramp_time s."""
        if timeout > 0 and now - self.last > timeout and self.value > 0:
            if self.ramp_from is None:
                self.ramp_from = self.value
                self.logger.warning(f'no amplitude command for {timeout:g} s: ramping T_a to 0')
            drop = self.ramp_from * elapsed / ramp_time if ramp_time > 0 else math.inf
            self.value = max(0.0, self.value - drop)


class Pace:
    """Wall-clock bookkeeping of the timer: missed periods, achieved real-time factor."""

    def __init__(self):
        self.sim = self.wall = 0.0   # simulated and wall seconds of timer-driven running
        self.window, self.overruns = (0.0, 0.0), 0
        self.restart()

    def restart(self):
        self.last, self.running, self.owed, self.busy = time.monotonic(), False, 0.0, 0.0

    def periods(self, now, period):
        """Chunk periods this tick stands for: rcl skips the periods a late timer missed, so
        wall time owed to the simulation is carried (capped at MAX_CATCH_UP periods)."""
        elapsed = (now - self.last) / period
        self.overruns += max(0, round(elapsed) - 1)
        if not self.running:
            self.owed = 0.0
            return 1
        self.owed = min(self.owed + elapsed, MAX_CATCH_UP)
        # a chunk that took longer than a period leaves no headroom: catch up later, if ever
        periods = 1 if self.busy > period else max(1, round(self.owed))
        self.owed -= periods
        return periods

    def ran(self, now, running, sim_seconds):
        """Record a tick that started at now (steady clock)."""
        if running:
            self.sim += sim_seconds
            self.wall += (now - self.last) if self.running else 0.0
        self.running, self.last, self.busy = running, now, time.monotonic() - now

    def rates(self):
        """(wall s of the window, real-time factor over the window, over the whole run)."""
        sim, wall = self.sim - self.window[0], self.wall - self.window[1]
        self.window = (self.sim, self.wall)
        return (wall, sim / wall if wall > 0 else math.nan,
                self.sim / self.wall if self.wall > 0 else math.nan)


class SimulatorNode(Node):
    def __init__(self, qos=profiles):
        super().__init__('simulator')
        self.settings, self.params = sim_params.declare(self)
        self.rig = LappingRig(self.params)
        self.rig.advance(0)  # load the compiled kernel now, not in the first chunk
        self.rig.state()
        pub = self.create_publisher
        self.pubs = (pub(LappingForce, 'lapping/force', qos.DATA),
                     pub(MeshDeflection, 'lapping/deflection', qos.DATA),
                     pub(PoincareSection, 'lapping/poincare', qos.DATA))
        self.clock_pub = pub(ClockMsg, '/clock', qos.CLOCK)
        self.diag_pub = pub(DiagnosticArray, '/diagnostics', qos.DIAGNOSTICS)
        self.amplitude = Amplitude(self.get_logger(), self.params.ultrasonic_amplitude)
        self.create_subscription(Float64, 'lapping/ultrasonic_amplitude', lambda m: self.amplitude
                                 .command(m.data, self.settings['max_amplitude']), qos.COMMAND)
        for name in ('pause', 'resume', 'reset'):
            self.create_service(Trigger, f'lapping/{name}', getattr(self, f'on_{name}'))
        self.create_service(Step, 'lapping/step', self.on_step)
        self.sequence = self.strobe_sequence = self.refused = 0
        self.paused = self.failed = False
        self.pace, self.carry = Pace(), 0.0
        self.set_decimation()
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(self.settings['chunk_period'], self.on_tick,
                                       clock=self.steady)
        self.create_timer(self.settings['diagnostics_period'], self.on_diagnostics,
                          clock=self.steady)
        self.add_on_set_parameters_callback(self.on_parameters)

    def set_decimation(self):
        rate = self.settings['publish_sample_rate']
        self.decimation = max(1, round(1 / (rate * self.rig.grid.step_seconds)))

    def publish_clock(self):
        self.clock_pub.publish(ClockMsg(clock=to_time(self.rig.time)))

    def on_tick(self):
        now, s = time.monotonic(), self.settings
        periods = self.pace.periods(now, s['chunk_period'])
        self.amplitude.watchdog(now, now - self.pace.last, s['command_timeout'],
                                s['timeout_ramp_time'])
        running = not (self.paused or s['lockstep'] or self.failed)
        steps = self.advance_chunk(periods).steps if running else 0
        self.pace.ran(now, running, steps * self.rig.grid.step_seconds)
        self.publish_clock()

    def advance_chunk(self, periods=1):
        rtf, period = self.settings['real_time_factor'], self.settings['chunk_period']
        self.carry += periods * rtf * period / self.rig.grid.step_seconds
        n = round(self.carry)
        self.carry -= n
        self.rig.amplitude = self.amplitude.value
        c = self.rig.advance(n, self.decimation)
        self.sequence += 1
        frame = self.settings['frame_id']
        header = Header(stamp=to_time(c.time[0] if len(c.time) else self.rig.time), frame_id=frame)
        for publisher, message in zip(self.pubs, chunk_messages(
                c, self.sequence, self.decimation * self.rig.grid.step_seconds, header)):
            publisher.publish(message)
        if len(c.strobe_time):
            self.strobe_sequence += 1
            self.pubs[2].publish(poincare_message(c, self.strobe_sequence, self.rig, frame))
        if c.status != 0:
            self.failed = True
            self.get_logger().error(f'integration stopped at t = {self.rig.time:.9g} s: '
                                    f'non-finite state (status {c.status}); call reset')
        return c

    def on_pause(self, request, response):
        self.paused, response.success = True, True
        response.message = f'paused at t = {self.rig.time:.9f} s'
        return response

    def on_resume(self, request, response):
        self.paused, response.success = False, True
        response.message = 'lockstep: only step advances' if self.settings['lockstep'] else 'ok'
        return response

    def on_reset(self, request, response):
        self.rig.reset()
        self.failed, self.carry = False, 0.0
        self.amplitude.set(self.params.ultrasonic_amplitude)
        self.pace.restart()
        self.publish_clock()
        response.success, response.message = True, f'reset: t = 0, T_a = {self.amplitude.value:g}'
        return response

    def on_step(self, request, response):
        response.success = (self.paused or self.settings['lockstep']) and not self.failed
        for _ in range(request.chunks if response.success else 0):
            response.success = self.advance_chunk().status == 0
            if not response.success:
                break
        self.publish_clock()
        response.message = 'ok' if response.success else (
            'integration failed: reset first' if self.failed else 'step needs pause or lockstep')
        response.sim_time, response.sequence = to_time(self.rig.time), self.sequence
        return response

    def on_parameters(self, parameters):
        """Validate a change as a whole (refused: the core's reason), then apply it."""
        try:
            settings, params = sim_params.split_changes(
                parameters, self.params, self.rig.grid.step_seconds, self.settings)
        except ParameterError as error:
            self.refused += 1
            self.get_logger().warning(f'refused parameter change: {error}')
            return SetParametersResult(successful=False, reason=str(error))
        old, self.params = self.params, params
        self.settings.update(settings)
        if any(p.name == 'ultrasonic_amplitude' for p in parameters):
            self.amplitude.set(params.ultrasonic_amplitude)
        if params.replace(ultrasonic_amplitude=0.0) != old.replace(ultrasonic_amplitude=0.0):
            self.rig = rebuilt(self.rig, params)
            self.get_logger().info(f'rig rebuilt at t = {self.rig.time:.9g} s')
        self.set_decimation()
        if 'chunk_period' in settings:
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(settings['chunk_period'], self.on_tick,
                                           clock=self.steady)
        return SetParametersResult(successful=True)

    def on_diagnostics(self):
        self.diag_pub.publish(diagnostics(self))


def main(args=None):
    """`ros2 run lapping_sim simulator [--help] [--ros-args ...]`."""
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(
        prog='ros2 run lapping_sim simulator', description=sim_params.help_text(),
        usage='%(prog)s [-h] [--ros-args -p NAME:=VALUE ... --params-file FILE]',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = None
    try:
        node = SimulatorNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ParameterError, PresetError, InvalidParameterValueException,
            InvalidParameterTypeException) as error:
        print(f'simulator: {error}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
