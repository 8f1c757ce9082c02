"""Spec checks and descriptors without middleware: what every node's validation is made of."""

import math

import pytest

from lapping_sim.core.errors import ParameterError
from lapping_sim.ros.parameters import Spec, markdown_table, unknown_name

RATE = Spec('rate', 1.0, 'a rate', 'Hz', 0.0, 10.0, low_open=True)
COUNT = Spec('count', 3, 'a count', '1', 1, 5)
LIMIT = Spec('limit', 4.0, 'a limit', 'N m', 0.0, 100.0, read_only=True)
BOUNDED = Spec('bounded', 1.0, 'bounded by limit', 'N m', 0.0, 'limit')


@pytest.mark.parametrize('spec, value, words', [
    (RATE, 0.0, 'must be > 0 Hz'), (RATE, 10.5, 'must be <= 10 Hz'), (RATE, math.nan, 'finite'),
    (RATE, 'fast', 'must be a number, got str'), (RATE, True, 'must be a number, got bool'),
    (COUNT, 2.0, 'must be an integer, got float'), (COUNT, 6, 'must be <= 5'),
    (BOUNDED, 4.5, 'must be <= 4 N m'),
    (Spec('kind', 'a', 'a kind', choices=('a', 'b')), 'c', 'must be one of a, b'),
    (Spec('names', ['x'], 'names'), [1], 'must be a list of strings'),
])
def test_a_bad_value_is_refused_naming_the_parameter(spec, value, words):
    with pytest.raises(ParameterError) as error:
        spec.check(value, {'limit': 4.0})
    assert str(error.value).startswith(f"parameter '{spec.name}' = ") and words in str(error.value)


def test_good_values_pass_and_an_integer_is_taken_for_a_double():
    assert RATE.check(10, {}) == 10.0 and type(RATE.check(10, {})) is float
    assert COUNT.check(5, {}) == 5 and BOUNDED.check(4.0, {'limit': 4.0}) == 4.0


def test_the_descriptor_says_what_is_enforced():
    d = RATE.descriptor({})
    assert d.name == 'rate' and '[Hz]' in d.description and '> 0' in d.description
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.0, 10.0)
    b = BOUNDED.descriptor({'limit': 4.0})
    assert b.floating_point_range[0].to_value == 4.0 and '<= 4' in b.description
    assert LIMIT.descriptor({}).read_only
    assert COUNT.descriptor({}).integer_range[0].to_value == 5


def test_an_unknown_name_gets_the_closest_valid_one():
    error = unknown_name('damping_ratoi', 0.5, ['damping_ratio', 'backlash'], 'simulator')
    assert "did you mean 'damping_ratio'" in str(error) and "'damping_ratoi'" in str(error)
    far = unknown_name('zzz', 1, ['damping_ratio', 'backlash'], 'simulator')
    assert 'simulator has: damping_ratio, backlash' in str(far)


def test_the_markdown_row_shows_open_and_named_bounds():
    table = markdown_table([RATE, BOUNDED, LIMIT])
    assert '| `rate` | Hz | (0, 10] | 1 |' in table
    assert '[0, limit]' in table and '(read-only)' in table


def test_a_chunk_of_too_many_steps_is_refused_naming_the_parameter_changed():
    from lapping_sim.ros.node_parameters import (
        MAX_CHUNK_STEPS,
        SIMULATOR,
        check_simulator,
        rig_specs,
    )
    values = {s.name: s.default for s in SIMULATOR + rig_specs('paper-regimes')}
    check_simulator(values, set())
    values.update(real_time_factor=1000.0, chunk_period=1.0)   # 1000 s of simulated time
    with pytest.raises(ParameterError) as error:
        check_simulator(values, {'chunk_period'})
    assert error.value.name == 'chunk_period' and f'{MAX_CHUNK_STEPS:,}' in str(error.value)
    values.update(chunk_period=0.01, integrator='rk4', publish_sample_rate=5e6)
    with pytest.raises(ParameterError) as error:   # RK4's step is 0.33 us: 3.0e6 Hz at most
        check_simulator(values, {'publish_sample_rate'})
    assert error.value.name == 'publish_sample_rate' and 'integration rate' in str(error.value)
