"""Helpers of the controller tests: the core's own judgement of an amplitude, and the live rig
(simulator, analyser and controller processes on a private ROS domain)."""

from dataclasses import dataclass
import os
import re
import subprocess
import time

from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from ros_run import domain_for, find_executable, node_env, start_node, stop_process

DOMAIN_ID = int(os.environ.get('LAPPING_CONTROLLER_TEST_DOMAIN_ID', 0)) or domain_for('controller')
LINE = re.compile(r'^controller: settled amplitude=(\S+) regime=(\S+) probes=(\d+): (.*)$', re.M)
PROBES = re.compile(r'\[controller\]: probes: (.*)$', re.M)


@dataclass(frozen=True)
class CorePoint:
    amplitude: float      # N m
    lyapunov: float       # 1/s, the kernel's tangent (finite-time) exponent
    impacts: int          # drive- and back-side, over the window


def core_ramp(amplitudes, settle=0.3, window=1.0, rig=None):
    """A rig (default: a fresh one of the default preset) taken through amplitudes in order,
    continuing its state, each judged by the kernel's tangent dynamics over window s after
    settle s."""
    rig, points = rig or LappingRig(load_preset()), []
    for amplitude in amplitudes:
        rig.amplitude = amplitude
        rig.advance(rig.steps_for(settle))
        growth = steps = impacts = 0
        for _ in range(round(window / 0.01)):
            c = rig.advance(rig.steps_for(0.01), 1000, lyapunov=True)
            growth += c.lyapunov_exponent * c.steps
            steps += c.steps
            impacts += c.drive_side_impacts + c.back_side_impacts
        points.append(CorePoint(amplitude, growth / steps, impacts))
    return points


@dataclass
class ControllerRun:
    returncode: int
    stdout: str
    log: str              # the controller's stderr (its ROS log)
    wall: float           # s, from the controller's start to its exit

    @property
    def line(self):
        found = LINE.findall(self.stdout)
        assert len(found) == 1, f'expected one settled line in:\n{self.stdout}\n{self.log[-3000:]}'
        return LINE.search(self.stdout).group(0)

    @property
    def amplitude(self):
        return float(LINE.search(self.stdout).group(1))

    @property
    def probes(self):
        found = PROBES.findall(self.log)
        assert len(found) == 1, self.log[-3000:]
        return found[0]


class LiveRig:
    """Simulator and analyser processes (as `ros2 run` starts them) on DOMAIN_ID."""

    def __init__(self, tmp_path, *simulator_args):
        self.tmp_path = tmp_path
        self.procs = [self._start('simulator', *simulator_args), self._start('analyser')]

    def _start(self, exe, *args):
        with open(self.tmp_path / f'{exe}.log', 'w') as log:
            return start_node(exe, log, *args, domain_id=DOMAIN_ID)

    def run_controller(self, *args, timeout=120.0):
        start = time.monotonic()
        proc = subprocess.Popen([find_executable('lapping_sim', 'controller'), '--ros-args', *args],
                                env=node_env(DOMAIN_ID), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
            raise AssertionError(f'controller did not settle in {timeout} s:\n{err[-3000:]}') \
                from None
        for p in self.procs:
            assert p.poll() is None, f'{p.args[0]} died:\n{self.output(p)[-3000:]}'
        return ControllerRun(proc.returncode, out, err, time.monotonic() - start)

    def output(self, proc):
        return (self.tmp_path / f'{os.path.basename(proc.args[0])}.log').read_text()

    def stop(self):
        """SIGINT each (the analyser first), by its pid; kill one that does not exit (Fast DDS
        may spin in participant teardown)."""
        for proc in reversed(self.procs):
            stop_process(proc)
