"""The kernel's benchmarks run as their heads say and print figures that hold together
(their speeds are measured, never asserted)."""

import os
from pathlib import Path
import re
import signal
import statistics
import subprocess
import sys

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / 'benchmarks'


def run(script, *args):
    """script's completed run; one that hangs is stopped with its workers (its own group)."""
    proc = subprocess.Popen([sys.executable, str(BENCHMARKS / script), *args], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        stdout, stderr = proc.communicate(timeout=900)   # a hang detector: compiles included
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        stdout, stderr = proc.communicate()
        pytest.fail(f'{script} {" ".join(args)} still ran after 900 s:\n{stderr[-2000:]}')
    done = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    assert done.returncode == 0, done.stderr
    return done


def last_line(stdout):
    return dict(item.split('=') for item in stdout.strip().splitlines()[-1].split())


def test_integrators_report_the_medians_of_their_rounds():
    result = run('integrators.py', '--rounds', '3')
    figures = last_line(result.stdout)
    assert set(figures) == {'kernel_ns_per_step', 'scipy_ns_per_step', 'ratio',
                            'sim_seconds_per_wall_second', 'exact_sim_seconds_per_wall_second',
                            'speedup', 'load_before', 'load_after'}
    assert float(figures['ratio']) == pytest.approx(
        float(figures['scipy_ns_per_step']) / float(figures['kernel_ns_per_step']), rel=1e-3)
    # the speed-up is the median of the rounds' ratios, the speeds the medians of the rounds'
    rounds = [tuple(map(float, m)) for m in re.findall(
        r'round \d/3: rk4 ([\d.]+) and exact ([\d.]+)', result.stderr)]
    assert len(rounds) == 3
    assert float(figures['speedup']) == pytest.approx(
        statistics.median(exact / rk4 for rk4, exact in rounds), rel=5e-3)
    assert float(figures['sim_seconds_per_wall_second']) == pytest.approx(
        statistics.median(rk4 for rk4, _ in rounds), rel=5e-3)


def test_kernel_ab_finds_a_revision_the_same_as_itself_bit_for_bit():
    """HEAD against the working tree: where the kernel's sources are HEAD's (a clean
    checkout, as in CI) the chunks must agree bit for bit (the check that a restructuring
    kept the arithmetic); while they are being edited, only the report's form is held."""
    changed = subprocess.run(['git', '-C', str(BENCHMARKS.parent), 'status', '--porcelain',
                              'src/lapping_sim/lapping_sim/core'], capture_output=True, text=True,
                             check=True).stdout.strip()
    result = run('kernel_ab.py', 'HEAD', '--amplitudes', '10', '--rounds', '1', '--seconds', '0.2')
    figures = last_line(result.stdout)
    assert float(figures['ratio_10']) > 0 and figures['identical_10'] in ('0', '1')
    assert re.search(r'T_a 10 N m: A [\d.]+, B [\d.]+ simulated s per wall s, B/A [\d.]+; '
                     r'identical chunks: (yes|no); load [\d.]+ to [\d.]+', result.stdout)
    if not changed:
        assert figures['identical_10'] == '1', result.stdout


def test_kernel_ab_refuses_an_unknown_revision_naming_it():
    done = subprocess.run([sys.executable, str(BENCHMARKS / 'kernel_ab.py'), 'no-such-revision'],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode != 0 and "no revision 'no-such-revision'" in done.stderr
    assert 'Traceback' not in done.stderr


def test_machine_state_prints_a_rate_per_wall_second_and_the_load():
    lines = run('machine_state.py', '--seconds', '2').stdout.splitlines()
    assert len(lines) == 2, lines
    rates = [float(r) for r in lines[0].split()]
    assert 1 <= len(rates) <= 3 and all(r > 0 for r in rates), lines
    assert re.fullmatch(r'load_before=[\d.]+ load_after=[\d.]+', lines[1])


@pytest.mark.parametrize('script', ['integrators.py', 'kernel_ab.py', 'machine_state.py'])
def test_each_kernel_benchmark_explains_itself(script):
    out = run(script, '--help').stdout
    assert out.startswith('usage: python benchmarks/' + script)
