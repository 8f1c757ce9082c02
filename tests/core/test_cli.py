"""The lapping-sim command, run as an installed executable."""

import subprocess
import sys

import numpy as np
import pytest

from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from lapping_sim.core.simulate import ARRAY_NAMES
from ros_run import find_executable


def lapping_sim(*args, check=True):
    return subprocess.run([find_executable('lapping_sim', 'lapping-sim'), *args], text=True,
                          capture_output=True, timeout=300, check=check)


def test_simulate_writes_the_named_arrays_and_a_summary(tmp_path):
    out, png = tmp_path / 'run.npz', tmp_path / 'run.png'
    result = lapping_sim('simulate', '--preset', 'paper-regimes', '--amplitude', '10',
                         '--duration', '0.01', '--transient', '0.05', '--out', str(out),
                         '--plot', str(png))
    assert 'contact single-sided' in result.stdout and 'drive 32.0' in result.stdout
    assert png.stat().st_size > 10_000
    arrays = np.load(out)
    assert set(arrays.files) == set(ARRAY_NAMES)
    # the saved run is what the core computes for the same settings
    rig = LappingRig(load_preset('paper-regimes'), sample_rate=1e6)   # the step serves 1 MHz
    rig.amplitude = 10.0
    rig.advance(rig.steps_for(0.05))
    decimation = rig.decimation_for(1e6)
    chunk = rig.advance(rig.steps_for(0.01), decimation=decimation)
    np.testing.assert_array_equal(arrays['force'], chunk.force)
    np.testing.assert_allclose(arrays['deflection'], arrays['x'] * 0.05e-3, rtol=1e-15)


@pytest.mark.parametrize('args, words', [
    (['--set', 'mesh_stiffness=-5'], "'mesh_stiffness'"),
    (['--set', 'backlash=0'], "'backlash'"),
    (['--set', 'damping_ratio=nan'], "'damping_ratio'"),
    (['--amplitude', '-3'], "'ultrasonic_amplitude'"),
])
def test_bad_input_is_a_clear_error(args, words):
    base = ['simulate', '--amplitude', '1', '--duration', '0.001']
    result = lapping_sim(*base, *args, check=False)
    assert result.returncode == 2
    assert words in result.stderr and 'Traceback' not in result.stderr


def test_every_subcommand_has_help():
    for sub in ([], ['simulate'], ['demo'], ['sweep'], ['map']):
        assert 'usage: lapping-sim' in lapping_sim(*sub, '--help').stdout


def test_sweep_writes_diagram_and_data_with_regimes_from_the_data(tmp_path):
    result = lapping_sim('sweep', '--amplitude', '10:16:3', '--out', str(tmp_path))
    assert (tmp_path / 'sweep.png').stat().st_size > 20_000
    data = np.load(tmp_path / 'sweep.npz', allow_pickle=True)
    assert sorted(set(data['direction'])) == ['down', 'up']
    verdict = {(d, a): r for d, a, r in zip(data['direction'], data['amplitude'], data['regime'])}
    for direction in ('up', 'down'):
        assert verdict[direction, 10.0] == 2 and verdict[direction, 16.0] == 4   # periodic, chaotic
    chaotic = data['regime'] == 4
    assert np.all((data['tangent_lyapunov'] > 0) == chaotic)
    assert 'sweep: 6/6 points' in result.stderr


def test_warm_loads_every_kernel_from_the_cache_setup_filled():
    """launch_scripts/setup ran it: a second run only loads (a cold compile takes ~80 s)."""
    def run(*args):
        return subprocess.run([sys.executable, '-m', 'lapping_sim.core.warm', *args],
                              text=True, capture_output=True, timeout=300)
    result = run()
    assert result.returncode == 0, result.stderr
    assert ' loaded from the cache, 0 compiled' in result.stdout, result.stdout
    assert int(result.stdout.split(': ')[1].split()[0]) >= 3, result.stdout  # advance, exact, ...
    assert run('--help').returncode == 0
    assert run('--bogus').returncode == 2


def test_a_reader_that_stops_reading_ends_a_command_quietly():
    # `lapping-bag info | head`: more than a pipe holds, then the reader goes
    writer = ('from lapping_sim.cli.command import run_command\n'
              'def command():\n'
              '    for i in range(100_000):\n'
              '        print("line", i)\n'
              '    return 0\n'
              'raise SystemExit(run_command("tool", command, ()))\n')
    proc = subprocess.Popen([sys.executable, '-c', writer], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    assert proc.stdout.readline() == b'line 0\n'
    proc.stdout.close()
    stderr = proc.stderr.read().decode()
    assert proc.wait(60) == 141, stderr
    assert stderr == ''


@pytest.mark.parametrize('args, words', [
    (['map', '--x', 'ultrasonic_amplitude=0:20:1000000000'], ['COUNT = 1000000000 values']),
    (['map', '--x', 'ultrasonic_amplitude=20:0:5'], ['START 20 > STOP 0', 'runs upward']),
    (['map', '--scheduler', 'not-an-address'], ["--scheduler 'not-an-address'"]),
    (['sweep', '--scheduler', 'tcp://host'], ["--scheduler 'tcp://host'"]),
    (['sweep', '--amplitude', '0:20:1e-12'], ['amplitudes, at most']),
    # the parameter that makes the step grid too fine, with the numbers it comes from
    (['simulate', '--amplitude', '1', '--duration', '0.001', '--set', 'j1=1e-30'],
     ["parameter 'j1' = 1e-30", 'steps per simulated second (at most 1e+10)',
      'f_n = ', 'j1 = 1e-30 and j2 = ']),
    (['simulate', '--amplitude', '1', '--duration', '0.001', '--set', 'mesh_stiffness=1e12',
      '--set', 'integrator=rk4', '--set', 'steps_per_period=100000'],
     ["parameter 'steps_per_period' = 100000"]),
])
def test_impossible_studies_and_rigs_are_one_line_and_exit_2(tmp_path, args, words):
    result = subprocess.run([find_executable('lapping_sim', 'lapping-sim'), *args, *(
        ['--out', str(tmp_path / 'out')] if args[0] in ('map', 'sweep') else [])],
        text=True, capture_output=True, timeout=300)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr
    assert lines[0].startswith('lapping-sim: error: ') and '{' not in lines[0], lines
    for word in words:
        assert word in lines[0], lines
    assert not (tmp_path / 'out').exists()
