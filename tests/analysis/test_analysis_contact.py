"""Contact type and impact rates from samples and from published counts."""

import math

import numpy as np
import pytest

from lapping_sim.analysis.contact import (
    CONTACT_DOUBLE_SIDED,
    CONTACT_NONE,
    CONTACT_SINGLE_SIDED,
    contact_from_counts,
    contact_from_deflection,
    contact_from_samples,
    count_impacts,
)
from lapping_sim.analysis.errors import AnalysisError

MESH = 1.0 / 656.25
CYCLES = 20
PER_CYCLE = 400


def samples(amplitude, offset=0.0, cycles=CYCLES):
    """x = offset + amplitude sin(2 pi t / MESH): one oscillation per mesh cycle."""
    t = np.arange(cycles * PER_CYCLE) * (MESH / PER_CYCLE)
    return offset + amplitude * np.sin(2 * math.pi * t / MESH), MESH / PER_CYCLE


def test_no_separation_when_x_stays_on_the_drive_flank():
    x, dt = samples(0.05, offset=1.0668)
    summary = contact_from_samples(x, dt, MESH)
    assert summary.contact_type == CONTACT_NONE and not summary.separated
    assert summary.drive_side_rate == summary.back_side_rate == 0.0
    assert summary.mesh_cycles == pytest.approx(CYCLES)


def test_no_separation_on_the_back_flank_too():
    x, dt = samples(0.05, offset=-1.2)
    assert contact_from_samples(x, dt, MESH).contact_type == CONTACT_NONE


def test_single_sided_one_drive_impact_per_cycle():
    x, dt = samples(0.5, offset=1.0)   # leaves and re-enters the drive flank once a cycle
    summary = contact_from_samples(x, dt, MESH)
    assert summary.contact_type == CONTACT_SINGLE_SIDED
    assert summary.back_side_impacts == 0
    # the first sample sits on x = 1 exactly and rises: an entry in every one of the cycles
    assert summary.drive_side_rate == pytest.approx(1.0, abs=1.0 / CYCLES)


def test_double_sided_counts_each_flank_once_per_cycle():
    x, dt = samples(1.5)
    drive, back = count_impacts(x)
    assert abs(drive - CYCLES) <= 1 and abs(back - CYCLES) <= 1
    summary = contact_from_samples(x, dt, MESH)
    assert summary.contact_type == CONTACT_DOUBLE_SIDED
    assert summary.drive_side_rate == pytest.approx(drive / CYCLES)
    assert summary.back_side_rate == pytest.approx(back / CYCLES)


def test_entry_direction_defines_the_flank():
    # rising through +1 is a drive impact, falling through -1 a back impact; leaving is none
    x = np.array([0.0, 1.2, 0.5, -1.3, -0.2, 1.1, 1.3, 0.9])
    assert count_impacts(x) == (2, 1)


def test_deflection_in_metres_equals_x():
    x, dt = samples(1.5)
    b = 0.05e-3
    assert contact_from_deflection(x * b, b, dt, MESH) == contact_from_samples(x, dt, MESH)


def test_counts_give_rates_per_mesh_cycle():
    summary = contact_from_counts(640, 96, 20 * MESH, MESH)
    assert summary.contact_type == CONTACT_DOUBLE_SIDED and summary.source == 'counts'
    assert summary.drive_side_rate == pytest.approx(32.0)
    assert summary.back_side_rate == pytest.approx(4.8)


def test_counts_with_extremes_settle_separation():
    assert contact_from_counts(0, 0, 1.0, MESH, 1.06, 1.07).contact_type == CONTACT_NONE
    assert contact_from_counts(0, 0, 1.0, MESH).contact_type == CONTACT_NONE
    single = contact_from_counts(12, 0, 1.0, MESH, 0.1, 1.3)
    assert single.contact_type == CONTACT_SINGLE_SIDED and single.separated


@pytest.mark.parametrize('call, name', [
    (lambda: contact_from_samples([], 1e-6, MESH), 'x'),
    (lambda: contact_from_samples([1.1, math.nan, 1.2], 1e-6, MESH), 'x'),
    (lambda: contact_from_samples([1.1, 1.2], 0.0, MESH), 'sample_period'),
    (lambda: contact_from_deflection([1e-5, 2e-5], -1.0, 1e-6, MESH), 'backlash'),
    (lambda: contact_from_counts(-1, 0, 1.0, MESH), 'drive_side_impacts'),
    (lambda: contact_from_counts(1, 0, math.inf, MESH), 'duration'),
    (lambda: contact_from_counts(1, 0, 1.0, MESH, min_x=0.5), 'min_x/max_x'),
])
def test_bad_input_raises_analysis_error_naming_it(call, name):
    with pytest.raises(AnalysisError) as error:
        call()
    assert str(error.value).startswith(name)
