"""Smoke tests of the built workspace: interfaces, executables and environment."""

import math
import os
import subprocess
import time

import pytest

from ros_run import find_executable, find_package_prefix

STATS = ['peak_force', 'rms_force', 'min_deflection', 'max_deflection',
         'drive_side_impacts', 'back_side_impacts']

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def fields(msg_type):
    return list(msg_type.get_fields_and_field_types())


def test_lapping_force_fields():
    from lapping_msgs.msg import LappingForce
    assert fields(LappingForce) == [
        'header', 'sequence', 'sample_period', 'ultrasonic_amplitude', 'force'] + STATS
    types = LappingForce.get_fields_and_field_types()
    assert types['header'] == 'std_msgs/Header'
    assert types['sequence'] == 'uint64'
    assert types['force'] == 'sequence<double>'
    assert types['drive_side_impacts'] == 'uint32'


def test_mesh_deflection_fields():
    from lapping_msgs.msg import MeshDeflection
    assert fields(MeshDeflection) == [
        'header', 'sequence', 'sample_period', 'ultrasonic_amplitude',
        'deflection', 'deflection_rate'] + STATS


def test_poincare_section_fields():
    from lapping_msgs.msg import PoincareSection
    assert fields(PoincareSection) == [
        'header', 'sequence', 'strobe_period', 'first_strobe_time',
        'x', 'x_dot', 'deflection', 'deflection_rate']


def test_regime_classification_constants_and_fields():
    from lapping_msgs.msg import RegimeClassification as R
    assert (R.REGIME_INSUFFICIENT_DATA, R.REGIME_NO_SEPARATION, R.REGIME_PERIODIC_IMPACTS,
            R.REGIME_QUASI_PERIODIC, R.REGIME_CHAOTIC, R.REGIME_TRANSIENT) == (0, 1, 2, 3, 4, 5)
    assert (R.CONTACT_NONE, R.CONTACT_SINGLE_SIDED, R.CONTACT_DOUBLE_SIDED) == (0, 1, 2)
    assert fields(R) == [
        'header', 'regime', 'regime_name', 'period', 'contact_type',
        'drive_side_impacts_per_mesh_cycle', 'back_side_impacts_per_mesh_cycle',
        'lyapunov_exponent', 'lyapunov_fit_quality', 'zero_one_k', 'confidence',
        'window_length', 'ultrasonic_amplitude', 'peak_force', 'rms_force',
        'crest_factor', 'spectral_entropy', 'evidence']
    m = R(zero_one_k=math.nan)
    assert math.isnan(m.zero_one_k)


def test_step_service():
    from lapping_msgs.srv import Step
    assert fields(Step.Request) == ['chunks']
    assert fields(Step.Response) == ['success', 'message', 'sim_time', 'sequence']
    assert Step.Response.get_fields_and_field_types()['sim_time'] == 'builtin_interfaces/Time'


def test_lapping_force_serialization_round_trip():
    from lapping_msgs.msg import LappingForce
    from rclpy.serialization import deserialize_message, serialize_message
    msg = LappingForce()
    msg.header.stamp.sec = 3
    msg.header.stamp.nanosec = 250_000_000
    msg.header.frame_id = 'mesh'
    msg.sequence = 2**40 + 7
    msg.sample_period = 1.0e-6
    msg.ultrasonic_amplitude = 12.5
    msg.force = [0.0, -1.5, 3.25e3, 1e-9]
    msg.peak_force = 3.25e3
    msg.rms_force = 1625.4
    msg.min_deflection = -2.0e-5
    msg.max_deflection = 4.0e-5
    msg.drive_side_impacts = 3
    msg.back_side_impacts = 1
    data = serialize_message(msg)
    assert isinstance(data, bytes) and len(data) > 4 * 8
    back = deserialize_message(data, LappingForce)
    assert back == msg
    assert list(back.force) == [0.0, -1.5, 3.25e3, 1e-9]


def test_publish_and_receive_over_loopback():
    """One process, one node: exercises the rmw type support of lapping_msgs."""
    from lapping_msgs.msg import MeshDeflection
    import rclpy
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('infra_smoke_test', context=context)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        received = []
        node.create_subscription(MeshDeflection, 'infra_smoke', received.append, 10)
        pub = node.create_publisher(MeshDeflection, 'infra_smoke', 10)
        deadline = time.monotonic() + 20.0
        while not received and time.monotonic() < deadline:
            pub.publish(MeshDeflection(sequence=42, deflection=[1e-6, 2e-6],
                                       deflection_rate=[0.1, -0.1]))
            executor.spin_once(timeout_sec=0.1)
        assert received, 'no message received within 20 s'
        assert received[0].sequence == 42
        assert list(received[0].deflection) == [1e-6, 2e-6]
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_lapping_sim_executable_found_like_ros2_run():
    from importlib.metadata import entry_points
    prefix = find_package_prefix('lapping_sim')
    exe = find_executable('lapping_sim', 'lapping-sim')
    assert exe == os.path.join(prefix, 'lib', 'lapping_sim', 'lapping-sim')
    with open(exe, encoding='utf-8') as f:
        shebang = f.readline()
    assert shebang.startswith('#!') and os.path.join(REPO_ROOT, '.venv', 'bin') in shebang
    scripts = {ep.name: ep.value for ep in entry_points(group='console_scripts')}
    assert scripts.get('lapping-sim') == 'lapping_sim.cli.sim:main'


def test_lapping_sim_executable_starts():
    exe = find_executable('lapping_sim', 'lapping-sim')
    result = subprocess.run([exe, '--help'], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr


def test_find_executable_errors():
    with pytest.raises(LookupError):
        find_package_prefix('no_such_package_xyz')
    with pytest.raises(LookupError):
        find_executable('lapping_sim', 'no-such-executable')


RUN = os.path.join(REPO_ROOT, 'launch_scripts', 'run')


def test_run_script_reports_unknown_package_and_executable():
    result = subprocess.run([RUN, 'no_such_package_xyz', 'x'], capture_output=True, text=True)
    assert result.returncode != 0
    assert "package 'no_such_package_xyz' not found" in result.stderr
    result = subprocess.run([RUN, 'lapping_sim', 'no-such-exe'], capture_output=True, text=True)
    assert result.returncode != 0
    assert "no executable 'no-such-exe'" in result.stderr


def test_run_script_execs_from_first_prefix_with_args(tmp_path):
    # two prefixes providing the same package: like `ros2 run`, the first one wins
    for name in ('first', 'second'):
        prefix = tmp_path / name
        index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
        index.mkdir(parents=True)
        (index / 'fake_pkg').write_text('')
        libdir = prefix / 'lib' / 'fake_pkg'
        libdir.mkdir(parents=True)
        exe = libdir / 'hello'
        exe.write_text(f'#!/bin/sh\necho {name} "$@"\n')
        exe.chmod(0o755)
    env = dict(os.environ)
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(
        [str(tmp_path / 'first'), str(tmp_path / 'second'), env.get('AMENT_PREFIX_PATH', '')])
    result = subprocess.run([RUN, 'fake_pkg', 'hello', 'a b', 'c'], env=env,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout == 'first a b c\n'


def sourced_env(*extra):
    """Environment after `source launch_scripts/env.sh` in a bare shell under `set -u`."""
    bare = {'HOME': os.environ.get('HOME', '/root'), 'PATH': '/usr/bin:/bin'}
    script = 'set -eu; source launch_scripts/env.sh; ' + ' '.join(extra) + ' env -0'
    result = subprocess.run(['bash', '-c', script], cwd=REPO_ROOT, env=bare,
                            capture_output=True, timeout=60)
    assert result.returncode == 0, result.stderr.decode()
    return dict(item.split('=', 1) for item in result.stdout.decode().split('\0') if '=' in item)


def test_env_sh_keeps_dds_on_loopback():
    env = sourced_env()
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert env['ROS_STATIC_PEERS'] == '127.0.0.1'
    assert env['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp'


def test_env_sh_sets_up_venv_and_overlay():
    env = sourced_env()
    venv = os.path.join(REPO_ROOT, '.venv')
    assert env['_ROS_WHEELS_BOOTSTRAP_COMPLETE'] == '1'
    assert env['VIRTUAL_ENV'] == venv
    assert venv in env['AMENT_PREFIX_PATH'].split(':')
    assert venv in env['CMAKE_PREFIX_PATH'].split(':')
    ld = env['LD_LIBRARY_PATH'].split(':')
    assert os.path.join(venv, 'lib') in ld
    assert any(os.path.basename(p).startswith('ros_') and p.endswith('.libs') for p in ld)
    install = os.path.join(REPO_ROOT, 'ros2_ws', 'install')
    assert os.path.join(install, 'lapping_msgs') in env['AMENT_PREFIX_PATH'].split(':')
    assert os.path.join(install, 'lapping_sim', 'lib', 'lapping_sim') in env['PATH'].split(':')
    assert env['NUMBA_CACHE_DIR'] == os.path.join(REPO_ROOT, 'ros2_ws', 'build', 'numba_cache')


def test_env_sh_is_idempotent_and_works_from_any_cwd():
    once = sourced_env()
    twice = sourced_env('cd /; source "$OLDPWD/launch_scripts/env.sh";')
    for key in ('PATH', 'LD_LIBRARY_PATH', 'AMENT_PREFIX_PATH', 'CMAKE_PREFIX_PATH',
                'PYTHONPATH'):
        assert once.get(key) == twice.get(key), key
