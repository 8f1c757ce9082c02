"""lapping-analyse on bags written by rosbags' own writer from core runs."""

import json
import math
import subprocess

import numpy as np
import pytest

from bagmaker import write_rig_bag
from ros_run import find_executable

pytestmark = pytest.mark.slow   # rig runs recorded, then analysed


def analyse(*args):
    return subprocess.run([find_executable('lapping_sim', 'lapping-analyse'), *map(str, args)],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope='module')
def scenario_bag(tmp_path_factory):
    return write_rig_bag(tmp_path_factory.mktemp('bags') / 'scenario',
                         [(0.0, 2.2), (10.0, 2.2), (16.5, 2.2)])


def test_three_regimes_in_order_from_the_data_alone(scenario_bag, tmp_path):
    result = analyse(scenario_bag, '--json', tmp_path / 'table.json', '--plots', tmp_path / 'plots')
    assert result.returncode == 0, result.stderr
    segments = json.loads((tmp_path / 'table.json').read_text())['segments']
    assert [s['amplitude'] for s in segments] == [0.0, 10.0, 16.5]
    assert [s['regime'] for s in segments] == ['no separation', 'periodic impacts', 'chaotic']
    assert [s['contact'] for s in segments] == ['none', 'single-sided', 'double-sided']
    assert segments[1]['period'] == 1
    assert segments[2]['lyapunov_exponent'] > 0 and segments[2]['zero_one_k'] > 0.7
    assert segments[2]['peak_force'] > segments[1]['peak_force'] > segments[0]['peak_force']
    assert 'chaotic' in result.stdout
    pngs = sorted(p.name for p in (tmp_path / 'plots').glob('*.png'))
    assert len(pngs) == 4 and 'regime_timeline.png' in pngs


def test_a_missing_bag_is_a_clear_error(tmp_path):
    result = analyse(tmp_path / 'nothing-here')
    assert result.returncode == 2 and 'no bag at' in result.stderr
    assert 'Traceback' not in result.stderr


def test_an_empty_bag_is_a_clear_error(tmp_path):
    result = analyse(write_rig_bag(tmp_path / 'empty', []))
    assert result.returncode == 2 and 'no lapping force samples' in result.stderr


def test_a_bag_without_rig_topics_names_what_it_has(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_KILTED)
    Float64 = store.types['std_msgs/msg/Float64']
    with Writer(tmp_path / 'other', version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection('/other', 'std_msgs/msg/Float64', typestore=store)
        writer.write(connection, 1, store.serialize_cdr(Float64(data=1.0), 'std_msgs/msg/Float64'))
    result = analyse(tmp_path / 'other')
    assert result.returncode == 2
    assert '/other' in result.stderr and '/lapping/force' in result.stderr


def test_a_truncated_bag_fails_cleanly(scenario_bag, tmp_path):
    import shutil
    damaged = tmp_path / 'damaged'
    shutil.copytree(scenario_bag, damaged)
    mcap = next(damaged.glob('*.mcap'))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    result = analyse(damaged)
    assert 'Traceback' not in result.stderr
    assert result.returncode == 2 and 'lapping-bag recover' in result.stderr


def test_nan_samples_give_insufficient_data_not_a_wrong_verdict(tmp_path):
    def spoil(kind, message):
        if kind == 'LappingForce':
            message.force = np.full_like(message.force, math.nan)
        return message
    bag = write_rig_bag(tmp_path / 'nan', [(16.5, 1.8)], corrupt=spoil)
    result = analyse(bag, '--json', tmp_path / 'nan.json')
    assert result.returncode == 0, result.stderr
    (segment,) = json.loads((tmp_path / 'nan.json').read_text())['segments']
    assert segment['regime'] == 'insufficient data'
    assert 'nan' in segment['evidence'].lower() or 'finite' in segment['evidence'].lower()


@pytest.mark.parametrize('option, value', [('--plot-samples', '0'), ('--plot-strobes', '1e99'),
                                           ('--overview-intervals', '-4'),
                                           ('--progress-interval', 'nan')])
def test_a_bound_out_of_range_is_refused_by_name(tmp_path, option, value):
    result = analyse(tmp_path / 'never-read', option, value)
    assert result.returncode == 2 and 'Traceback' not in result.stderr
    assert f'argument {option}:' in result.stderr.splitlines()[-1]
