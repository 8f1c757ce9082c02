"""The experiment scripts in docs/experiments run as their heads say and print what the
README cites (their figures are timed by hand, never asserted)."""

import re
import subprocess
import sys
from pathlib import Path

EXPERIMENTS = Path(__file__).resolve().parents[2] / 'docs' / 'experiments'


def run(script: str, *args: str) -> str:
    done = subprocess.run([sys.executable, str(EXPERIMENTS / script), *args],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_primitives_times_each_primitive_on_the_case_the_kernel_takes():
    out = run('primitives.py', '--calls', '20000', '--rounds', '1')
    for name in ('closed-form evaluation', 'Taylor root', 'whole step map'):
        assert re.search(rf'^{name}: [0-9.]+ ns per call, -?[0-9.]+ ns beyond the chain$', out,
                         re.MULTILINE), out
    # the timed Taylor root is one the kernel accepts (else it would time its refusal)
    assert '(the Taylor root settled in 1000 of 1000 calls)' in out
    assert re.search(r'^load [0-9.]+ to [0-9.]+$', out, re.MULTILINE)


def test_machine_state_prints_a_rate_per_wall_second_and_the_load():
    lines = run('machine_state.py', '--seconds', '2').splitlines()
    assert len(lines) == 2, lines
    rates = [float(r) for r in lines[0].split()]
    assert 1 <= len(rates) <= 3 and all(r > 0 for r in rates), lines
    assert re.fullmatch(r'load [0-9.]+ to [0-9.]+', lines[1])


def test_polynomial_steps_follow_the_tree_kernel_to_round_off_at_10_n_m():
    # periodic impacts: a lead is only timed if it integrates the same motion, to round-off
    out = run('polynomial_steps.py', '--amplitude', '10', '--seconds', '0.03', '--rounds', '1')
    agreement = re.search(r'x against the tree kernel: (\S+) b over the first 3 ms, within '
                          r'1e-10 b for ([0-9.]+) ms; impacts \(drive, back\): tree (\d+), (\d+), '
                          r'polynomial (\d+), (\d+)', out)
    assert agreement, out
    assert float(agreement[1]) < 1e-12 and float(agreement[2]) >= 30.0, out
    tree, poly = agreement.groups()[2:4], agreement.groups()[4:6]
    assert tree == poly and int(tree[0]) > 0, out
    assert re.search(r'simulated s per wall s: tree [0-9.]+, free extremes [0-9.]+, '
                     r'polynomial [0-9.]+', out), out
    assert '0 undecided pieces' in out, out


def test_each_script_explains_itself():
    for script in ('primitives.py', 'machine_state.py', 'polynomial_steps.py'):
        out = run(script, '--help')
        assert out.startswith('usage: ') and 'python docs/experiments/' + script in out
