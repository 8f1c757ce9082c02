"""The bounded pieces of the offline analysis, against plain numpy and json on the same data:
the plots' Tail and Envelope, and the verdicts' JSON written item by item."""

import json
import math

import numpy as np
import pytest

from lapping_sim.cli.analyse import JsonList, write_json
from lapping_sim.cli.sampling import Envelope, Tail

pytestmark = pytest.mark.unit


@pytest.mark.parametrize('capacity', [1, 7, 100, 1000])
def test_a_tail_holds_the_newest_values_in_order(capacity):
    rng = np.random.default_rng(capacity)
    tail, everything = Tail(capacity), []
    for size in rng.integers(0, 300, 60):
        block = rng.normal(size=size)
        tail.extend(block)
        everything.append(block)
        whole = np.concatenate(everything)
        assert np.array_equal(tail.values(), whole[-capacity:])
        assert len(tail) == min(whole.size, capacity) and tail.written == whole.size


def test_a_tail_refuses_no_room():
    with pytest.raises(ValueError, match='capacity = 0'):
        Tail(0)


def reference_envelope(times, blocks, per_interval):
    """Min and max over each run of per_interval blocks, NaN left out."""
    out = []
    for i in range(0, len(blocks), per_interval):
        values = np.concatenate(blocks[i:i + per_interval])
        finite = values[~np.isnan(values)]
        out.append((times[i], finite.min() if finite.size else math.nan,
                    finite.max() if finite.size else math.nan))
    return out


@pytest.mark.parametrize('blocks', [5, 16, 17, 100, 1001])
def test_an_envelope_is_the_min_and_max_of_runs_of_blocks(blocks):
    rng = np.random.default_rng(blocks)
    envelope, capacity = Envelope(16), 16
    times = list(0.01 * np.arange(blocks))
    data = [rng.normal(size=rng.integers(1, 50)) for _ in range(blocks)]
    data[blocks // 2][0] = 1e6              # a one-sample peak
    data[blocks // 3][:] = math.nan         # a block without a value
    for t, block in zip(times, data):
        envelope.add(t, block)
    per = 1
    while math.ceil(blocks / per) > capacity:
        per *= 2
    assert envelope.blocks_per_interval == per and envelope.count <= capacity
    t, low, high = envelope.arrays()
    expected = reference_envelope(times, data, per)
    assert len(t) == len(expected)
    for got, want in zip(zip(t, low, high), expected):
        np.testing.assert_equal(got, want)
    assert np.nanmax(high) == 1e6       # the peak survives every merge


def test_the_streamed_json_is_laid_out_as_json_dumps_does(tmp_path):
    table = [{'start': 0.0, 'end': 1.5, 'regime': 'chaotic', 'peak_force': math.nan},
             {'start': 1.5, 'end': 3.0, 'regime': 'no separation', 'peak_force': 12.5}]
    for count in (0, 1, 3):
        verdicts = JsonList()
        items = [{'regime': i, 'evidence': f'line {i}\nnext', 'k': math.inf} for i in range(count)]
        for item in items:
            verdicts.append(item)
        write_json(tmp_path / 'out.json', 'the/bag', table, verdicts)
        verdicts.close()
        safe = json.loads(json.dumps({'bag': 'the/bag', 'segments': table, 'verdicts': items})
                          .replace('NaN', 'null').replace('Infinity', 'null'))
        assert (tmp_path / 'out.json').read_text() == json.dumps(safe, indent=1)
