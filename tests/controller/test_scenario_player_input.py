"""The scenario player on schedules it cannot or should not finish loading: a stop signal
ends it wherever the load is, and a schedule too large is one line and exit 2 in the memory
of a small refused one."""

import os
import signal
import subprocess

import pytest

from ros_run import STOP_TIMEOUT, domain_for, find_executable, node_env
from waiting import wait_until

pytestmark = pytest.mark.ros

DOMAIN_ID = domain_for('controller')


def start_player(tmp_path, schedule, name='player'):
    log = open(tmp_path / f'{name}.log', 'w')
    proc = subprocess.Popen([find_executable('lapping_sim', 'scenario_player'), '--ros-args',
                             '-p', f'schedule:={schedule}'], env=node_env(DOMAIN_ID),
                            stdout=log, stderr=subprocess.STDOUT)
    log.close()
    return proc


def output(tmp_path, name='player'):
    return (tmp_path / f'{name}.log').read_text()


def reap(proc):
    """(exit status, peak RSS in kB) of a child that exits within STOP_TIMEOUT (a hang
    detector): wait4 gives this child's own peak, not that of every child of the tests."""
    found = {}

    def exited():
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            found.update(code=os.waitstatus_to_exitcode(status), rss=usage.ru_maxrss)
        return bool(pid)
    try:
        wait_until(exited, 'the player exiting', STOP_TIMEOUT)
    except AssertionError:
        proc.kill()
        raise
    proc.returncode = found['code']   # reaped here: Popen must not wait for it again
    return found['code'], found['rss']


def test_sigint_during_a_schedule_load_ends_the_player(tmp_path):
    """The schedule is a pipe whose writer sends a beginning and never the end, so the load
    lasts until the player gives it up: SIGINT must end it there."""
    fifo = tmp_path / 'schedule.yaml'
    os.mkfifo(fifo)
    player = start_player(tmp_path, fifo)
    try:
        with open(fifo, 'w') as writer:   # opens once the player has opened it to read
            writer.write('steps:\n  - {amplitude: 1.0, duration: 1.0}\n')
            writer.flush()
            player.send_signal(signal.SIGINT)
            # the writer stays open meanwhile: a player that read on would never exit
            code, _ = reap(player)
    finally:
        if player.returncode is None:
            player.kill()
            player.wait()
    assert code == 0, output(tmp_path)
    assert 'Traceback' not in output(tmp_path)


def test_a_schedule_past_the_bound_is_refused_in_the_memory_of_a_small_one(tmp_path):
    """A million steps (37 MB), on which the player once grew to 838 MB and ignored SIGINT;
    beside it, a two-line schedule refused for its amplitude: the same start-up, so the same
    memory, give or take the one bounded read."""
    big = tmp_path / 'million.yaml'
    big.write_text('steps:\n' + '  - {amplitude: 10.5, duration: 0.001}\n' * 1_000_000)
    small = tmp_path / 'bool.yaml'
    small.write_text('steps:\n  - {amplitude: true, duration: 1.0}\n')
    results = {}
    for name, path in (('small', small), ('big', big)):
        code, rss = reap(start_player(tmp_path, path, name))
        lines = output(tmp_path, name).strip().splitlines()
        assert code == 2 and len(lines) == 1, lines
        results[name] = (lines[0], rss)
    assert 'larger than 1000000 bytes' in results['big'][0]
    assert 'amplitude must be a number, got True' in results['small'][0]
    assert results['big'][1] < results['small'][1] + 20_000, results   # kB
