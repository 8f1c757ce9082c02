"""Operating maps and sweeps on the Dask engine, with real processes on 127.0.0.1.

One small map (6 T_a x 3 T_m, short settle and window) is computed in this
process as the reference; a LocalCluster of 1 and 2 workers, and a `dask
scheduler` with two `dask worker` processes started here, must give the same
table byte for byte, also when a worker is SIGKILLed mid-task, and so must an
interrupted map finished by a rerun, which computes only the missing rows.
"""

from __future__ import annotations

import os
from pathlib import Path
import signal
import socket
import subprocess
import sys

import pytest

from lapping_sim.cli.sim import main
from lapping_sim.core.presets import load_preset
from lapping_sim.studies.axes import parse_axis
from lapping_sim.studies.map import Study
from lapping_sim.studies.table import check_manifest
from ros_run import find_executable, stop_process
from waiting import wait_until

pytestmark = pytest.mark.slow   # maps on clusters of worker processes

MAP = ['map', '--preset', 'paper-regimes', '--x', 'ultrasonic_amplitude=0:20:6',
       '--y', 'mean_torque=3:5:3', '--direction', 'both', '--settle', '0.05', '--window', '0.3']
ROWS, WIDTH = 6, 6     # 3 T_m values x 2 directions; 6 T_a values per row
DASK = Path(sys.executable).with_name('dask')


def lapping_sim(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run([find_executable('lapping_sim', 'lapping-sim'), *args], text=True,
                          capture_output=True, timeout=600, check=check)


def table(out: Path) -> bytes:
    return (out / 'points.csv').read_bytes()


def small_study() -> Study:
    """MAP as a Study."""
    return Study(load_preset('paper-regimes'), parse_axis('ultrasonic_amplitude=0:20:6'),
                 parse_axis('mean_torque=3:5:3'), ('up', 'down'), 0.05, 0.3)


def rows_done(out: Path) -> int:
    path = out / 'points.csv'
    return max(0, len(path.read_text().splitlines()) - 1) if path.exists() else 0


@pytest.fixture(scope='module')
def reference(tmp_path_factory) -> bytes:
    out = tmp_path_factory.mktemp('reference')
    result = lapping_sim(*MAP, '--workers', '0', '--out', str(out))
    assert f'({ROWS} rows computed, 0 reused)' in result.stdout
    data = table(out)
    lines = data.decode().splitlines()
    assert len(lines) == 1 + ROWS * WIDTH
    regimes = {line.split(',')[5] for line in lines[1:]}
    assert {'no separation', 'periodic impacts', 'chaotic'} <= regimes   # a map worth comparing
    assert (out / 'map.png').stat().st_size > 20_000
    line = (out / 'operating_line.csv').read_text().splitlines()
    assert line[0] == 'mean_torque,ultrasonic_amplitude' and len(line) == 4
    return data


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def wait_for_workers(address: str, count: int, timeout: float = 60.0) -> None:
    from distributed import Client
    with Client(address, timeout='20s') as client:
        client.wait_for_workers(count, timeout=timeout)


@pytest.fixture(scope='module')
def cluster(tmp_path_factory):
    """A `dask scheduler` and two `dask worker` processes (no nanny: a kill is a real death).
    Shared by the tests below in file order; the last one kills a worker."""
    port = free_port()
    address = f'tcp://127.0.0.1:{port}'
    logs = [open(tmp_path_factory.mktemp('cluster') / f'{name}.log', 'w')
            for name in ('scheduler', 'worker0', 'worker1')]
    procs = [subprocess.Popen([str(DASK), 'scheduler', '--host', '127.0.0.1', '--port', str(port),
                               '--no-dashboard'], stdout=logs[0], stderr=subprocess.STDOUT)]
    for log in logs[1:]:
        procs.append(subprocess.Popen([str(DASK), 'worker', address, '--host', '127.0.0.1',
                                       '--nthreads', '1', '--no-nanny', '--no-dashboard'],
                                      stdout=log, stderr=subprocess.STDOUT))
    try:
        wait_for_workers(address, 2)
        yield address, procs[1:]
    finally:
        for proc in reversed(procs):
            if proc.poll() is None:
                proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        for log in logs:
            log.close()


@pytest.mark.parametrize('workers', ['1', '2'])
def test_a_local_cluster_gives_the_in_process_table(reference, tmp_path, workers):
    result = lapping_sim(*MAP, '--workers', workers, '--out', str(tmp_path))
    assert f'LocalCluster of {workers} worker processes on 127.0.0.1, dashboard http://127.0.0.1:' \
        in result.stderr
    assert f'/{ROWS * WIDTH} points (100.0%)' in result.stderr and 'points/s, ETA' in result.stderr
    assert table(tmp_path) == reference


def test_an_external_scheduler_gives_the_in_process_table(reference, tmp_path, cluster):
    address, _ = cluster
    result = lapping_sim(*MAP, '--scheduler', address, '--out', str(tmp_path))
    assert f'scheduler {address}, 2 workers' in result.stderr
    assert table(tmp_path) == reference


def test_a_worker_killed_mid_task_loses_nothing(reference, tmp_path, cluster):
    from distributed import Client
    address, workers = cluster
    out = tmp_path / 'killed'
    run = subprocess.Popen([find_executable('lapping_sim', 'lapping-sim'), *MAP, '--scheduler',
                            address, '--out', str(out)], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        with Client(address, timeout='20s') as client:
            pid_of = client.run(os.getpid)              # worker address -> its process
            assert sorted(pid_of.values()) == sorted(w.pid for w in workers)

            def busy():   # the workers running a row (the scheduler's processing set)
                return [addr for addr, keys in client.processing().items()
                        if any(str(k).startswith('map-') for k in keys)]
            wait_until(busy, 'a worker seen running a row', timeout=120, period=0.01)
            victim = pid_of[busy()[0]]
            done_before = rows_done(out)
            os.kill(victim, signal.SIGKILL)
        stdout, stderr = run.communicate(timeout=300)
    finally:
        stop_process(run)
    assert run.returncode == 0, stderr
    assert done_before < ROWS * WIDTH
    assert f'({ROWS} rows computed, 0 reused)' in stdout
    assert table(out) == reference


def test_an_interrupted_map_is_finished_by_a_rerun_computing_only_what_is_missing(reference,
                                                                                  tmp_path):
    command = [find_executable('lapping_sim', 'lapping-sim'), *MAP, '--workers', '0',
               '--out', str(tmp_path)]
    run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_until(lambda: rows_done(tmp_path) >= 2 * WIDTH, 'two rows of the map written',
                   timeout=120, period=0.01)
    finally:
        stop_process(run)   # SIGINT
    _, stderr = run.communicate()
    assert run.returncode == 130, stderr
    assert 'rerun the same command' in stderr
    kept = rows_done(tmp_path) // WIDTH
    assert 2 <= kept < ROWS, 'the interrupt came too late to leave rows missing'
    result = lapping_sim(*MAP, '--workers', '0', '--out', str(tmp_path))
    assert f'({ROWS - kept} rows computed, {kept} reused)' in result.stdout
    assert f'{kept} of {ROWS} rows already in' in result.stderr
    assert table(tmp_path) == reference


def test_a_finished_map_rerun_computes_nothing(reference, tmp_path, capsys):
    check_manifest(tmp_path, small_study().manifest())
    (tmp_path / 'points.csv').write_bytes(reference)
    assert main([*MAP, '--workers', '0', '--out', str(tmp_path)]) == 0
    assert f'(0 rows computed, {ROWS} reused)' in capsys.readouterr().out
    assert table(tmp_path) == reference


def test_a_torn_last_line_and_an_unfinished_row_are_recomputed(reference, tmp_path, capsys):
    lines = reference.decode().splitlines(keepends=True)
    torn = lines[1 + 2 * WIDTH + 3][:9]     # a write cut short
    (tmp_path / 'points.csv').write_text(''.join(lines[:1 + 2 * WIDTH + 3]) + torn)
    check_manifest(tmp_path, small_study().manifest())
    assert main([*MAP, '--workers', '0', '--out', str(tmp_path)]) == 0
    assert f'({ROWS - 2} rows computed, 2 reused)' in capsys.readouterr().out
    assert table(tmp_path) == reference


def test_a_different_study_in_the_output_directory_is_refused(reference, tmp_path, capsys):
    check_manifest(tmp_path, small_study().manifest())
    (tmp_path / 'points.csv').write_bytes(reference)
    other = [a if a != '0.3' else '0.4' for a in MAP]
    assert main([*other, '--workers', '0', '--out', str(tmp_path)]) == 2
    assert 'holds a different study (it differs in window)' in capsys.readouterr().err
    assert table(tmp_path) == reference


def test_a_map_row_equals_the_sweep_at_the_same_points(reference, tmp_path):
    sweep = tmp_path / 'sweep'
    lapping_sim('sweep', '--preset', 'paper-regimes', '--amplitude', '0:20:4',
                '--transient', '0.05', '--window', '0.3', '--workers', '0', '--out', str(sweep))
    header, *rows = reference.decode().splitlines()
    columns = header.split(',')
    at_4 = [r.split(',') for r in rows if r.split(',')[columns.index('y')] == '4.0']
    swept = [r.split(',') for r in table(sweep).decode().splitlines()[1:]]
    assert len(at_4) == len(swept) == 2 * WIDTH
    for ours, theirs in zip(at_4, swept):
        assert theirs[columns.index('y')] == ''
        for name in columns:
            if name not in ('y', 'y_index'):
                assert ours[columns.index(name)] == theirs[columns.index(name)], name
    assert (sweep / 'sweep.png').stat().st_size > 20_000


@pytest.mark.parametrize('axis, words', [
    (['--x', 'ultrasonic_amplitud=0:20:6'], ["'ultrasonic_amplitud'", 'no such rig parameter',
                                              'ultrasonic_amplitude']),
    (['--x', 'ultrasonic_amplitude=-1:20:6'], ["'ultrasonic_amplitude'",
                                               '0 <= ultrasonic_amplitude <= 100000 N m']),
    (['--y', 'backlash=0:1e-4:3'], ["'backlash'", '0 < backlash <= 0.1 m']),
    (['--y', 'mean_torque=3:5:0'], ["'mean_torque'", 'empty axis']),
    (['--y', 'te_kind=0:1:2'], ["'te_kind'", 'not a numeric parameter']),
    (['--y', 'teeth_1=10:11:3'], ["'teeth_1'", 'integers', '1 <= teeth_1 <= 500']),
    (['--y', 'ultrasonic_amplitude=0:1:2'], ["'ultrasonic_amplitude'", 'must be different']),
])
def test_bad_axes_are_refused_by_name_and_range_before_any_work(tmp_path, capsys, axis, words):
    args = list(MAP)
    flag = axis[0]
    args[args.index(flag) + 1] = axis[1]
    out = tmp_path / 'out'
    assert main([*args, '--workers', '0', '--out', str(out)]) == 2
    error = capsys.readouterr().err
    for word in words:
        assert word in error
    assert not out.exists()
