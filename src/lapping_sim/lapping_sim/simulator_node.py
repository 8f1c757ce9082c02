"""The simulator node (`ros2 run lapping_sim simulator`): the lapping rig in scaled real time.

Every chunk_period of wall time (steady clock) the node integrates
real_time_factor x chunk_period of simulated time with the core (whole steps,
the remainder carried to the next chunk so time does not drift), carrying the
state, and publishes the chunk. A tick that comes late by whole periods (rcl
skips the periods a late timer missed) integrates them too, up to
MAX_CATCH_UP; beyond that simulated time falls behind, and /diagnostics says
so (WARN, achieved real-time factor, overruns). Choices, so that consumers
can rely on them:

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
    return array.array('d', values.tobytes())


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
        self.create_subscription(Float64, 'lapping/ultrasonic_amplitude', self.on_command, qos.COMMAND)
        for name, callback in (('pause', self.on_pause), ('resume', self.on_resume), ('reset', self.on_reset)):
            self.create_service(Trigger, f'lapping/{name}', callback)
        self.create_service(Step, 'lapping/step', self.on_step)
        self.count = dict.fromkeys(('commands', 'rejected', 'clamped', 'overruns', 'refused_parameters'), 0)
        self.sequence = self.strobe_sequence = 0
        self.paused = self.failed = self.ran_last_tick = False
        self.ran = [0.0, 0.0]  # simulated and wall seconds of timer-driven running
        self.window = (0.0, 0.0)
        self.reset_state()
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(self.settings['chunk_period'], self.on_tick, clock=self.steady)
        self.create_timer(self.settings['diagnostics_period'], self.on_diagnostics, clock=self.steady)
        self.add_on_set_parameters_callback(self.on_parameters)

    def reset_state(self):
        self.commanded, self.ramp_from, self.carry = self.params.ultrasonic_amplitude, None, 0.0
        self.last_command = self.last_tick = time.monotonic()
        self.decimation = max(1, round(1 / (self.settings['publish_sample_rate'] * self.rig.grid.step_seconds)))

    def on_tick(self):
        now, period = time.monotonic(), self.settings['chunk_period']
        # rcl skips the periods a late timer missed: make them up (up to MAX_CATCH_UP) in this chunk
        periods = min(MAX_CATCH_UP, max(1, round((now - self.last_tick) / period))) if self.ran_last_tick else 1
        self.count['overruns'] += max(0, round((now - self.last_tick) / period) - 1)
        timeout = self.settings['command_timeout']
        if timeout > 0 and now - self.last_command > timeout and self.commanded > 0:
            if self.ramp_from is None:
                self.ramp_from = self.commanded
                self.get_logger().warning(f'no amplitude command for {timeout:g} s: ramping T_a to 0')
            ramp = self.settings['timeout_ramp_time']
            self.commanded = max(0.0, self.commanded - (self.ramp_from * (now - self.last_tick) / ramp
                                                        if ramp > 0 else math.inf))
        running = not (self.paused or self.settings['lockstep'] or self.failed)
        if running:
            self.ran[0] += self.advance_chunk(periods).steps * self.rig.grid.step_seconds
            self.ran[1] += (now - self.last_tick) if self.ran_last_tick else 0.0
        self.ran_last_tick, self.last_tick = running, now
        self.clock_pub.publish(ClockMsg(clock=to_time(self.rig.time)))

    def advance_chunk(self, periods=1):
        self.carry += periods * self.settings['real_time_factor'] * self.settings['chunk_period'] / self.rig.grid.step_seconds
        n = round(self.carry)
        self.carry -= n
        self.rig.amplitude = self.commanded
        c = self.rig.advance(n, self.decimation)
        self.sequence += 1
        stats = dict(sequence=self.sequence, sample_period=self.decimation * self.rig.grid.step_seconds,
                     ultrasonic_amplitude=c.amplitude, peak_force=c.peak_force, rms_force=c.rms_force,
                     min_deflection=c.min_deflection, max_deflection=c.max_deflection,
                     drive_side_impacts=c.drive_side_impacts, back_side_impacts=c.back_side_impacts)
        header = Header(stamp=to_time(c.time[0] if len(c.time) else self.rig.time),
                        frame_id=self.settings['frame_id'])
        self.pubs[0].publish(LappingForce(header=header, force=doubles(c.force), **stats))
        self.pubs[1].publish(MeshDeflection(header=header, deflection=doubles(c.deflection),
                                            deflection_rate=doubles(c.deflection_rate), **stats))
        if len(c.strobe_time):
            self.strobe_sequence += 1
            b, rate = self.params.backlash, self.params.backlash * self.rig.derived.natural_angular_frequency
            self.pubs[2].publish(PoincareSection(
                header=Header(stamp=to_time(c.strobe_time[0]), frame_id=self.settings['frame_id']),
                sequence=self.strobe_sequence, strobe_period=self.rig.derived.strobe_period,
                first_strobe_time=float(c.strobe_time[0]), x=doubles(c.strobe_x), x_dot=doubles(c.strobe_x_dot),
                deflection=doubles(c.strobe_x * b), deflection_rate=doubles(c.strobe_x_dot * rate)))
        if c.status != 0:
            self.failed = True
            self.get_logger().error(f'integration stopped at t = {self.rig.time:.9g} s: non-finite '
                                    f'state (status {c.status}); call reset')
        return c

    def on_command(self, msg):
        self.count['commands'] += 1
        value, limit = msg.data, self.settings['max_amplitude']
        if not (math.isfinite(value) and value >= 0.0):
            self.count['rejected'] += 1
            self.get_logger().warning(f'rejected amplitude command {value!r} N m: must be finite and >= 0',
                                      throttle_duration_sec=1.0)
            return
        if value > limit:
            self.count['clamped'] += 1
            self.get_logger().warning(f'amplitude command {value!r} N m clamped to max_amplitude = {limit:g}',
                                      throttle_duration_sec=1.0)
        self.commanded, self.ramp_from, self.last_command = min(value, limit), None, time.monotonic()

    def on_pause(self, request, response):
        self.paused, response.success = True, True
        response.message = f'paused at t = {self.rig.time:.9f} s'
        return response

    def on_resume(self, request, response):
        self.paused, response.success = False, True
        response.message = 'lockstep: advances only through step' if self.settings['lockstep'] else 'running'
        return response

    def on_reset(self, request, response):
        self.rig.reset()
        self.failed, self.ran_last_tick, response.success = False, False, True
        self.reset_state()
        self.clock_pub.publish(ClockMsg(clock=to_time(self.rig.time)))
        response.message = f'reset to t = 0, T_a = {self.commanded:g} N m'
        return response

    def on_step(self, request, response):
        response.success = (self.paused or self.settings['lockstep']) and not self.failed
        if response.success:
            for _ in range(request.chunks):
                self.advance_chunk()
            self.clock_pub.publish(ClockMsg(clock=to_time(self.rig.time)))
        response.message = 'ok' if response.success else (
            'integration failed: reset first' if self.failed else 'step needs pause or lockstep')
        response.sim_time, response.sequence = to_time(self.rig.time), self.sequence
        return response

    def on_parameters(self, parameters):
        try:
            settings, params = sim_params.split_changes(parameters, self.params, self.rig.grid.step_seconds)
            limit = settings.get('max_amplitude', self.settings['max_amplitude'])
            if params.ultrasonic_amplitude != self.params.ultrasonic_amplitude and params.ultrasonic_amplitude > limit:
                raise ParameterError('ultrasonic_amplitude', params.ultrasonic_amplitude,
                                     f'above max_amplitude = {limit:g} N m')
        except ParameterError as error:
            self.count['refused_parameters'] += 1
            self.get_logger().warning(f'refused parameter change: {error}')
            return SetParametersResult(successful=False, reason=str(error))
        old, self.params = self.params, params
        self.settings.update(settings)
        if params.ultrasonic_amplitude != old.ultrasonic_amplitude:
            self.commanded, self.ramp_from = params.ultrasonic_amplitude, None
        if params.replace(ultrasonic_amplitude=0.0) != old.replace(ultrasonic_amplitude=0.0):
            self.rebuild(params)
        self.decimation = max(1, round(1 / (self.settings['publish_sample_rate'] * self.rig.grid.step_seconds)))
        if 'chunk_period' in settings:
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(settings['chunk_period'], self.on_tick, clock=self.steady)
        return SetParametersResult(successful=True)

    def rebuild(self, params):
        old, (x, x_dot) = self.rig, self.rig.state()
        self.rig = LappingRig(params)
        wn_ratio = old.derived.natural_angular_frequency / self.rig.derived.natural_angular_frequency
        scale = old.params.backlash / params.backlash
        self.rig.set_state(x * scale, x_dot * scale * wn_ratio,
                           step=math.ceil(old.time / self.rig.grid.step_seconds - 1e-9))
        self.get_logger().info(f'rig rebuilt at t = {self.rig.time:.9g} s')

    def on_diagnostics(self):
        rtf = self.settings['real_time_factor']
        sim, wall = self.ran[0] - self.window[0], self.ran[1] - self.window[1]
        achieved, self.window = (sim / wall if wall > 0 else math.nan), tuple(self.ran)
        level, message = DiagnosticStatus.OK, 'running'
        if self.failed:
            level, message = DiagnosticStatus.ERROR, 'integration stopped: non-finite state; call reset'
        elif self.paused or self.settings['lockstep']:
            message = 'lockstep' if self.settings['lockstep'] else 'paused'
        elif wall > 0.5 * self.settings['diagnostics_period'] and achieved < 0.9 * rtf:
            level, message = DiagnosticStatus.WARN, f'cannot keep up: real-time factor {achieved:.3g} of {rtf:g}'
            self.get_logger().warning(message, throttle_duration_sec=10.0)
        elif self.ramp_from is not None:
            level, message = DiagnosticStatus.WARN, 'command timeout: ramping T_a to 0'
        values = dict(sim_time=f'{self.rig.time:.9f}', real_time_factor_requested=rtf,
                      real_time_factor_window=achieved,
                      real_time_factor_total=self.ran[0] / self.ran[1] if self.ran[1] > 0 else math.nan,
                      sequence=self.sequence, ultrasonic_amplitude=self.rig.amplitude,
                      commanded_amplitude=self.commanded, paused=self.paused, **self.count,
                      lockstep=self.settings['lockstep'], integration='failed' if self.failed else 'ok')
        status = DiagnosticStatus(level=level, name=f'{self.get_name()}: rig', message=message,
                                  hardware_id='lapping_sim', values=[KeyValue(key=k, value=str(v))
                                                                     for k, v in values.items()])
        self.diag_pub.publish(DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()),
                                              status=[status]))


def main(args=None):
    argv = sys.argv if args is None else args
    parser = argparse.ArgumentParser(prog='simulator', formatter_class=argparse.RawDescriptionHelpFormatter,
                                     description=sim_params.help_text())
    parser.parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = None
    try:
        node = SimulatorNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ParameterError, PresetError, InvalidParameterValueException, InvalidParameterTypeException) as error:
        print(f'simulator: {error}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
