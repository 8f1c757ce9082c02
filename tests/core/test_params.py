"""Derived quantities against the paper's definitions, and parameter validation."""

import math

import pytest

from lapping_sim.core.errors import ParameterError, PresetError
from lapping_sim.core.params import RigParameters, coerce, derive, parameter_info
from lapping_sim.core.presets import load_preset, preset_names


def test_table_derived_quantities(table):
    d = derive(table)
    assert d.equivalent_mass == pytest.approx(1.8352, rel=5e-5)
    assert d.natural_frequency == pytest.approx(656.24, rel=2e-5)
    assert d.frequency_ratio == pytest.approx(32.0006, rel=1e-5)
    assert d.mean_force == pytest.approx(0.06677, rel=1e-4)
    assert d.ultrasonic_force_per_torque == pytest.approx(0.009035, rel=1e-4)
    assert d.brake_torque == pytest.approx(4.0 * 0.03 / 0.0384)
    assert d.mesh_damping == pytest.approx(2 * 0.04 * math.sqrt(d.equivalent_mass * 31.2e6))
    # F_m,eq = T_m / r1 = T_l / r2
    assert d.equivalent_force == pytest.approx(d.brake_torque / table.r2)


def test_defaults_are_the_table(table):
    assert RigParameters() == table


def test_regimes_preset_puts_ultrasound_at_omega_070(regimes, table):
    d, dt = derive(regimes), derive(table)
    assert d.frequency_ratio == pytest.approx(0.70, abs=1e-4)
    assert regimes.j1 / table.j1 == pytest.approx(regimes.j2 / table.j2, rel=1e-3)
    assert d.mean_force == pytest.approx(dt.mean_force)
    assert d.ultrasonic_force_per_torque == pytest.approx(dt.ultrasonic_force_per_torque, rel=1e-3)
    # one strobe period is one mesh cycle of 32 ultrasonic cycles
    assert (d.mesh_per_strobe, d.ultrasonic_per_strobe) == (1, 32)
    assert d.strobe_period == pytest.approx(1 / 656.25)


def test_presets_are_shipped():
    assert {'paper-table', 'paper-regimes'} <= set(preset_names())
    with pytest.raises(PresetError, match='paper-regimes'):
        load_preset('no-such-preset')


@pytest.mark.parametrize('name, value, words', [
    ('mesh_stiffness', -1.0, '> 0'),
    ('backlash', 0.0, '> 0'),
    ('damping_ratio', math.nan, 'finite'),
    ('j1', math.inf, 'finite'),
    ('te_kind', 'cosine', 'one of'),
    ('steps_per_period', 2.5, 'int'),
    ('no_such_thing', 1.0, 'no such parameter'),
])
def test_bad_parameter_names_itself(name, value, words):
    with pytest.raises(ParameterError) as caught:
        RigParameters().replace(**{name: value})
    assert caught.value.name == name
    assert name in str(caught.value) and words in str(caught.value)


def test_any_mesh_frequency_is_accepted_and_the_common_section_names_itself():
    for mesh in (656.3, 1.2345, 21000 / math.pi):
        RigParameters(mesh_frequency=mesh)          # mesh section: exists for any f_e
        RigParameters(mesh_frequency=mesh, poincare_section='ultrasonic')
    with pytest.raises(ParameterError) as caught:
        RigParameters(mesh_frequency=21000 / math.pi, poincare_section='common')
    assert caught.value.name == 'poincare_section' and 'common period' in str(caught.value)


@pytest.mark.parametrize('section, period', [
    ('mesh', 1 / 656.25), ('ultrasonic', 1 / 21000), ('common', 1 / 656.25)])
def test_the_strobe_period_follows_the_section(regimes, section, period):
    assert derive(regimes.replace(poincare_section=section)).strobe_period == pytest.approx(
        period, rel=1e-12)


def test_common_section_of_a_long_common_period():
    # 21000 / 1.2345 = 14000000 / 823: the common period is 823 mesh cycles
    d = derive(RigParameters(mesh_frequency=1.2345, poincare_section='common'))
    assert (d.mesh_per_strobe, d.ultrasonic_per_strobe) == (823, 14000000)
    assert d.strobe_period == pytest.approx(823 / 1.2345)
    with pytest.raises(ParameterError, match='poincare_section'):
        RigParameters(mesh_frequency=656.3, poincare_section='common')


def test_integrator_and_section_are_parameters_with_choices():
    info = {p.name: p for p in parameter_info()}
    assert info['integrator'].choices == ('exact', 'rk4') and info['integrator'].default == 'exact'
    assert info['poincare_section'].default == 'mesh'
    with pytest.raises(ParameterError, match='integrator'):
        RigParameters(integrator='euler')


def test_strings_are_coerced_or_refused():
    assert coerce('mesh_stiffness', '3.0e7') == 3.0e7
    assert coerce('steps_per_period', '200') == 200
    with pytest.raises(ParameterError, match='backlash'):
        coerce('backlash', 'wide')


def test_every_parameter_has_unit_description_and_range():
    for info in parameter_info():
        assert info.description, info.name
        assert info.choices or info.low is not None, info.name
