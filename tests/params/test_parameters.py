"""Every node's parameters tell the truth, asked through the standard parameter services
(list, describe, get, set) as `ros2 param` asks them; bad values are refused naming the
parameter, at start (the node exits 2 with one line) as at run time."""

import os
import subprocess
import sys

import pytest
from rclpy.parameter import Parameter, parameter_value_to_python

from lapping_sim.ros.parameters import format_bound
from ros_run import domain_for, find_executable

os.environ.setdefault('LAPPING_TEST_DOMAIN_ID', str(domain_for('params')))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..', 'node'))
from node_harness import DOMAIN_ID, NodeProcess, Ros  # noqa: E402

NODES = ('simulator', 'analyser', 'recorder', 'scenario_player', 'controller', 'live_view')
STANDARD = ('use_sim_time', 'start_type_description_service')


@pytest.fixture(scope='module')
def ros():
    helper = Ros('test_parameters')
    yield helper
    helper.close()


@pytest.fixture(scope='module')
def nodes(ros, tmp_path_factory):
    logs = tmp_path_factory.mktemp('nodes')
    extra = {'simulator': ('-p', 'lockstep:=true'),   # bounds cost no integration
             'recorder': ('-p', f'output:={logs / "bag"}'),
             'scenario_player': ('-p', 'exit_when_done:=false'),
             'live_view': ('-p', 'port:=0')}
    started = {}
    try:
        for name in NODES:
            started[name] = NodeProcess(name, logs / f'{name}.log', *extra.get(name, ()))
        yield started
    finally:
        # every node stopped before any exit status is judged
        codes = {name: process.stop() for name, process in started.items()}
    for name, code in codes.items():
        assert code == 0, f'{name} exited with {code}:\n{started[name].output()[-3000:]}'


def call(ros, future):
    assert ros.spin_until(future.done, 30.0), 'no answer'
    return future.result()


def set_one(ros, node, name, value):
    result = call(ros, ros._client(node).set_parameters([Parameter(name, value=value)]))
    return result.results[0]


def refused_naming(result, name):
    return not result.successful and f"'{name}'" in result.reason


def outside(value, direction):
    if isinstance(value, int):
        return value + direction
    return value + direction * max(abs(value) * 1e-3, 1e-9)


@pytest.mark.parametrize('name', NODES)
def test_every_parameter_is_described_and_enforced_as_described(nodes, ros, name):
    node = nodes[name].node_name
    client = ros._client(node)
    names = [n for n in call(ros, client.list_parameters([], 0)).result.names
             if n not in STANDARD and not n.startswith('qos_overrides')]
    assert len(names) >= 4, names
    descriptors = call(ros, client.describe_parameters(names)).descriptors
    values = call(ros, client.get_parameters(names)).values
    checked = 0
    for n, d, v in zip(names, descriptors, values):
        assert d.name == n, 'a descriptor shared between parameters'
        assert len(d.description) > 10, n
        current = parameter_value_to_python(v)
        if isinstance(current, (list, tuple)) or hasattr(current, 'tolist'):
            current = list(current)
        if d.read_only:
            assert refused_naming(set_one(ros, node, n, current), n), n
            continue
        wrong = 1.5 if isinstance(current, str) else 'not a value'
        assert refused_naming(set_one(ros, node, n, wrong), n), f'{n} took {wrong!r}'
        ranges = list(d.floating_point_range) or list(d.integer_range)
        if not ranges:
            continue
        low, high = ranges[0].from_value, ranges[0].to_value
        for bound, direction, sign in ((low, -1, '>'), (high, 1, '<')):
            exclusive = f'{sign} {format_bound(bound)}' in d.description
            result = set_one(ros, node, n, bound)
            if exclusive:
                assert refused_naming(result, n), f'{n} = {bound}: exclusive, yet {result}'
            elif not result.successful:   # a constraint with the others, said in describe
                assert refused_naming(result, n) and 'must be' not in result.reason, result.reason
                assert 'refused' in d.description.lower(), (n, result.reason)
            else:
                assert set_one(ros, node, n, current).successful, f'{n} not restored'
            assert refused_naming(set_one(ros, node, n, outside(bound, direction)), n), \
                f'{n} took a value beyond {bound}'
            checked += 1
        assert call(ros, client.get_parameters([n])).values[0] == v or n == 'ultrasonic_amplitude'
    typo = names[0][:-2] + names[0][-1] + names[0][-2]
    result = set_one(ros, node, typo, 1.0)
    assert refused_naming(result, typo) and f"did you mean '{names[0]}'" in result.reason, result
    assert nodes[name].alive()
    if name in ('simulator', 'controller'):
        assert checked >= 3


@pytest.mark.parametrize('executable, args, words', [
    ('simulator', ['-p', 'damping_ratoi:=0.5'],
     ["'damping_ratoi'", "did you mean 'damping_ratio'"]),
    ('simulator', ['-p', 'publish_sample_rate:=1e9'],
     ["'publish_sample_rate'", 'must be <= 1e+07 Hz']),
    ('simulator', ['-p', 'real_time_factor:=fast'], ["'real_time_factor'", 'must be a number']),
    ('simulator', ['-p', 'backlash:=1e-300'], ["'backlash'", 'not well scaled']),
    ('simulator', ['-p', 'mesh_stiffness:=0.0'], ["'mesh_stiffness'", 'must be > 0']),
    # the inertia that makes the step grid too fine is named, with the numbers
    ('simulator', ['-p', 'j1:=1e-30'], ["'j1' = 1e-30", 'steps per simulated second',
                                        'j1 = 1e-30 and j2 = ', 'f_n = ']),
    ('analyser', ['-p', 'window_strobs:=100'],
     ["'window_strobs'", "did you mean 'window_strobes'"]),
    ('analyser', ['-p', 'zero_one_regular_below:=0.9'], ["'zero_one_regular_below'"]),
    ('recorder', ['-p', 'flush_period:=0.0'], ["'flush_period'", 'must be > 0']),
    ('scenario_player', ['-p', 'step_duraton:=1.0'], ["did you mean 'step_duration'"]),
    ('controller', ['-p', 'tolerance:=0.0'], ["'tolerance'", 'must be > 0']),
])
def test_a_bad_start_up_parameter_stops_the_node_naming_it(tmp_path, executable, args, words):
    result = subprocess.run([find_executable('lapping_sim', executable), '--ros-args', *args],
                            capture_output=True, text=True, timeout=120,
                            env=dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID)), cwd=tmp_path)
    output = result.stdout + result.stderr
    assert result.returncode == 2, output
    for word in words:
        assert word in output, output
    assert 'Traceback' not in output


PARAMS_FILES = {   # a bad params file, and words of the one line that refuses it
    'missing': (lambda tmp: tmp / 'absent.yaml', ['absent.yaml', 'No such file']),
    'directory': (lambda tmp: tmp, ['Is a directory']),
    'malformed': (lambda tmp: write(tmp / 'bad.yaml', 'a: [\n'), ['bad.yaml', 'params file']),
    'not a mapping': (lambda tmp: write(tmp / 'list.yaml', '- 1\n- 2\n'), ['list.yaml']),
}


def write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize('executable, kind', [
    *((name, kind) for name in NODES for kind in ('missing', 'malformed')),
    ('scenario_player', 'directory'), ('recorder', 'not a mapping')])
def test_a_bad_params_file_is_one_line_and_exit_2(tmp_path, executable, kind):
    make, words = PARAMS_FILES[kind]
    result = subprocess.run([find_executable('lapping_sim', executable), '--ros-args',
                             '--params-file', str(make(tmp_path))], capture_output=True,
                            text=True, timeout=120,
                            env=dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID)), cwd=tmp_path)
    lines = (result.stdout + result.stderr).strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, lines
    assert lines[0].startswith(f'{executable}: '), lines
    for word in words:
        assert word in lines[0], lines


def test_a_typo_in_a_params_file_is_refused_like_one_on_the_command_line(tmp_path):
    params = tmp_path / 'params.yaml'
    params.write_text('simulator:\n  ros__parameters:\n    damping_ratoi: 0.5\n')
    result = subprocess.run([find_executable('lapping_sim', 'simulator'), '--ros-args',
                             '--params-file', str(params)], capture_output=True, text=True,
                            timeout=120, env=dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID)))
    assert result.returncode == 2
    assert "did you mean 'damping_ratio'" in result.stderr, result.stderr


def test_the_reference_tables_are_the_specs():
    from pathlib import Path

    from lapping_sim.ros.node_parameters import markdown
    reference = (Path(__file__).resolve().parents[2] / 'docs' / 'reference.md').read_text()
    start = reference.index(
        '<!-- parameter tables: generated by python -m lapping_sim.ros.node_parameters -->')
    end = reference.index('<!-- end of parameter tables -->')
    assert reference[start:end].split('-->', 1)[1].strip() == markdown().strip(), \
        'docs/reference.md out of date: python -m lapping_sim.ros.node_parameters'


def test_the_controller_knows_the_simulators_step_bound():
    from lapping_sim.ros.node_parameters import CONTROLLER, MAX_STEP_CHUNKS
    batch = next(s for s in CONTROLLER if s.name == 'max_chunks_per_step')
    assert batch.high == MAX_STEP_CHUNKS
