"""A study's inputs are refused before any work, each in one line naming what is wrong: axes
too long or running downward, grids too large, sweeps of too many amplitudes, scheduler
addresses that are no address. Nothing is computed and no output directory is made."""

import pytest

from lapping_sim.cli.sim import main
from lapping_sim.core.errors import ParameterError
from lapping_sim.studies.axes import MAX_AXIS_VALUES, MAX_GRID_POINTS, parse_axis
from lapping_sim.studies.engine import check_scheduler_address
from lapping_sim.studies.errors import StudyError
from lapping_sim.studies.sweep import parse_range

pytestmark = pytest.mark.unit   # refusals before any cluster or process

MAP = ['map', '--x', 'ultrasonic_amplitude=0:20:6', '--y', 'mean_torque=3:5:3',
       '--workers', '0']


def refused(tmp_path, capsys, *args):
    """main()'s exit status and its one line, which must not have made the output."""
    out = tmp_path / 'out'
    code = main([*args, '--out', str(out)])
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert not out.exists()
    return code, lines[0]


@pytest.mark.parametrize('flag, axis, words', [
    ('--x', 'ultrasonic_amplitude=0:20:1000000000', ['COUNT = 1000000000 values',
                                                     f'at most {MAX_AXIS_VALUES}']),
    ('--x', 'ultrasonic_amplitude=20:0:5', ["'ultrasonic_amplitude'", 'START 20 > STOP 0',
                                            '--direction down']),
    ('--y', 'mean_torque=5:3:3', ["'mean_torque'", 'START 5 > STOP 3']),
    ('--x', 'ultrasonic_amplitude=0:20:10000', [f'a grid of 110000 points, at most '
                                                f'{MAX_GRID_POINTS}']),
])
def test_a_bad_map_axis_is_one_line_and_exit_2(tmp_path, capsys, flag, axis, words):
    args = list(MAP)
    args[args.index(flag) + 1] = axis
    if flag == '--x' and axis.endswith(':10000'):
        args[args.index('--y') + 1] = 'mean_torque=1:8:11'   # 10,000 x 11 points
    code, line = refused(tmp_path, capsys, *args)
    assert code == 2 and line.startswith('lapping-sim: error: '), line
    for word in words:
        assert word in line, line


def test_an_axis_at_its_bound_is_taken():
    axis = parse_axis(f'ultrasonic_amplitude=0:20:{MAX_AXIS_VALUES}')
    assert len(axis.values) == MAX_AXIS_VALUES and axis.values == tuple(sorted(axis.values))
    with pytest.raises(ParameterError, match='COUNT'):
        parse_axis(f'ultrasonic_amplitude=0:20:{MAX_AXIS_VALUES + 1}')


def test_sweep_and_map_agree_on_axis_order(tmp_path, capsys):
    """Both run their range upward and refuse one given downward."""
    code, line = refused(tmp_path, capsys, 'sweep', '--amplitude', '20:0:1', '--workers', '0')
    assert code == 2 and 'start <= stop' in line, line
    code, line = refused(tmp_path, capsys, *MAP[:2], 'ultrasonic_amplitude=20:0:21',
                         *MAP[3:])
    assert code == 2 and 'runs upward' in line, line
    assert list(parse_range('0:20:1')) == list(parse_axis('ultrasonic_amplitude=0:20:21').values)


def test_a_sweep_of_too_many_amplitudes_is_refused(tmp_path, capsys):
    code, line = refused(tmp_path, capsys, 'sweep', '--amplitude', '0:20:1e-9', '--workers', '0')
    assert code == 2 and '20000000001 amplitudes' in line and f'at most {MAX_AXIS_VALUES}' in line
    assert len(parse_range(f'0:{MAX_AXIS_VALUES - 1}:1')) == MAX_AXIS_VALUES


@pytest.mark.parametrize('address', ['not-an-address', 'tcp://', 'tcp://host', 'host:port',
                                     'tcp://host:0', 'tcp://host:70000', 'udp://host:8786',
                                     'tcp://:8786', ''])
def test_a_malformed_scheduler_address_is_one_line_and_exit_2(tmp_path, capsys, address):
    with pytest.raises(StudyError, match='expected PROTOCOL://HOST:PORT'):
        check_scheduler_address(address)
    code, line = refused(tmp_path, capsys, *MAP, '--scheduler', address)
    assert code == 2 and f'--scheduler {address!r}' in line, line


@pytest.mark.parametrize('address', ['tcp://127.0.0.1:8786', '127.0.0.1:8786',
                                     'tls://scheduler.lab:8786', 'tcp://[::1]:8786'])
def test_scheduler_addresses_dask_prints_are_taken(address):
    check_scheduler_address(address)
