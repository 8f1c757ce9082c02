"""Schedules from YAML: bounded in size, so a load takes bounded time and memory; every step
a pair of numbers (not a bool, not a string); each refusal one line naming the step."""

import tracemalloc

import pytest

from lapping_sim.control import scenario
from lapping_sim.control.scenario import (
    DEFAULT_SCENARIO,
    MAX_SCHEDULE_BYTES,
    MAX_STEPS,
    ScenarioError,
    load_schedule,
    schedule_of,
)


def write_steps(path, count, amplitude='1.5', duration='0.25'):
    path.write_text('steps:\n' + f'  - {{amplitude: {amplitude}, duration: {duration}}}\n'
                    * count)
    return path


def refusal(path):
    with pytest.raises(ScenarioError) as caught:
        load_schedule(path)
    message = str(caught.value)
    assert '\n' not in message, message
    return message


@pytest.mark.parametrize('amplitude, duration, words', [
    ('true', '1', 'amplitude must be a number, got True'),
    ('"10"', '1', "amplitude must be a number, got '10'"),
    ('10', 'soon', "duration must be a number, got 'soon'"),
    ('[1]', '1', 'amplitude must be a number, got [1]'),
    ('.inf', '1', 'must be finite'),
    ('-1', '1', 'must be finite and >= 0'),
    ('1.0e+999999', '1', 'must be finite'),
    ('9' * 4000, '1', 'must be finite'),
    ('1', '0', 'duration 0.0 must be > 0 s'),
])
def test_a_step_must_be_numbers(tmp_path, amplitude, duration, words):
    path = tmp_path / 's.yaml'
    path.write_text('steps:\n  - {amplitude: 2, duration: 1}\n'
                    f'  - {{amplitude: {amplitude}, duration: {duration}}}\n')
    message = refusal(path)
    assert 'step 2' in message and words in message, message


def test_integers_are_numbers():
    steps = load_schedule(DEFAULT_SCENARIO).steps
    assert steps and all(isinstance(s.amplitude, float) for s in steps)
    assert schedule_of([0, 10, 16.5], 3).steps[1].amplitude == 10.0


def test_a_schedule_at_the_bound_loads_and_finds_its_steps(tmp_path):
    path = tmp_path / 'full.yaml'
    path.write_text('steps:\n' + ''.join(f'- {{amplitude: {i % 20}, duration: {1 + i % 3}}}\n'
                                         for i in range(MAX_STEPS)))
    assert path.stat().st_size <= MAX_SCHEDULE_BYTES
    schedule = load_schedule(path)
    assert len(schedule.steps) == MAX_STEPS
    starts = schedule.starts()
    assert schedule.duration == sum(1 + i % 3 for i in range(MAX_STEPS))
    for time in (-1.0, 0.0, 0.5, 1.0, starts[777], starts[777] - 1e-9, 12345.6, 1e9):
        expected = max(i for i, start in enumerate(starts) if start <= max(time, 0.0))
        assert schedule.index_at(time) == expected, time


def test_too_many_steps_are_refused(tmp_path):
    path = write_steps(tmp_path / 'many.yaml', MAX_STEPS + 1, '1', '1')
    assert path.stat().st_size <= MAX_SCHEDULE_BYTES    # refused by its count, once parsed
    assert f'{MAX_STEPS + 1} steps, at most {MAX_STEPS}' in refusal(path)


def test_a_large_file_is_refused_by_its_size_without_reading_it_whole(tmp_path):
    """The schedule the player once grew to 838 MB on: a million steps, 37 MB."""
    path = write_steps(tmp_path / 'million.yaml', 1_000_000)
    assert path.stat().st_size > 30 * MAX_SCHEDULE_BYTES
    tracemalloc.start()
    try:
        message = refusal(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert f'larger than {MAX_SCHEDULE_BYTES} bytes' in message
    assert peak < 3 * MAX_SCHEDULE_BYTES, peak


def test_a_stream_that_never_ends_is_refused_at_the_bound():
    assert f'larger than {MAX_SCHEDULE_BYTES} bytes' in refusal('/dev/zero')


@pytest.mark.parametrize('text, words', [
    ('[' * 200_000 + ']' * 200_000, 'cannot read scenario'),           # nesting past recursion
    ('steps: [' + '[' * 100 + ']' * 100 + ']', 'expected {amplitude: N m, duration: s}'),
    ('steps:\n  - {amplitude: ' + '9' * 10_000 + ', duration: 1}\n', 'cannot read scenario'),
    ('steps: [{amplitude: 1, duration: 1}', 'cannot read scenario'),
    ('\xff\xfe', 'cannot read scenario'),
    ('steps: 3', 'expected a non-empty list under "steps"'),
])
def test_malformed_files_are_one_line_refusals(tmp_path, text, words):
    path = tmp_path / 'bad.yaml'
    path.write_bytes(text.encode('latin-1'))
    assert words in refusal(path)


def test_missing_file_and_directory(tmp_path):
    assert 'cannot read scenario' in refusal(tmp_path / 'absent.yaml')
    assert 'cannot read scenario' in refusal(tmp_path)


def test_the_pure_python_parser_gives_the_same_schedule(tmp_path, monkeypatch):
    path = write_steps(tmp_path / 's.yaml', 50)
    fast = load_schedule(path)
    monkeypatch.setattr(scenario, 'SAFE_LOADER', scenario.yaml.SafeLoader)
    assert load_schedule(path) == fast
