"""node_main's teardown guard: once a node's work is closed, a middleware teardown that
hangs (Fast DDS's has, after SIGSTOP and SIGCONT) ends the process with the node's exit
code instead of holding it forever. Run in child processes, since the guard exits one."""

import subprocess
import sys

GUARDED = '''
import sys, time
from lapping_sim.ros.node_main import exit_if_stuck
with exit_if_stuck(0.5, 3, 'node: stuck'):
    time.sleep(float(sys.argv[1]))
time.sleep(1.0)   # past the deadline: a guard left running would fire here
print('after the guard', flush=True)
'''


def run_guarded(body_seconds):
    return subprocess.run([sys.executable, '-c', GUARDED, str(body_seconds)],
                          capture_output=True, text=True, timeout=60)


def test_a_body_that_hangs_ends_the_process_with_the_given_code_and_message():
    done = run_guarded(120.0)
    assert done.returncode == 3, done.stderr
    assert done.stderr.strip().endswith('node: stuck')
    assert 'after the guard' not in done.stdout


def test_a_body_that_ends_in_time_leaves_the_process_alone():
    done = run_guarded(0.0)
    assert done.returncode == 0, done.stderr
    assert 'after the guard' in done.stdout and 'stuck' not in done.stderr
