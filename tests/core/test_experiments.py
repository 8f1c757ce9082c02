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


def test_each_script_explains_itself():
    for script in ('primitives.py', 'machine_state.py'):
        out = run(script, '--help')
        assert out.startswith('usage: ') and 'python docs/experiments/' + script in out
