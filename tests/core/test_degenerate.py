"""A degenerate rig is refused before it runs, offline and (tests/params) on the node alike."""

import math
import subprocess

import pytest

from lapping_sim.core.errors import ParameterError
from lapping_sim.core.params import MAX_SCALE, derive
from lapping_sim.core.presets import load_preset
from lapping_sim.core.simulate import Run
from ros_run import find_executable


@pytest.mark.parametrize('changes, named, words', [
    ({'backlash': 1e-300}, 'backlash', 'not well scaled'),
    ({'backlash': 1e-14}, 'backlash', 'not well scaled'),     # Fm = 3.3e8 backlashes
    # the step grid: the parameter whose table value would bring it down the most is named
    ({'j1': 1e-300, 'integrator': 'rk4'}, 'j1', '100 (steps_per_period) steps per period'),
    ({'j1': 1e-300}, 'j1', '2 steps per period'),                        # exact: 2 per period
    ({'mesh_stiffness': 1e12, 'integrator': 'rk4', 'steps_per_period': 100000},
     'steps_per_period', 'steps per simulated second'),
    ({'ultrasonic_frequency': 1e6, 'poincare_section': 'ultrasonic', 'integrator': 'rk4',
      'steps_per_period': 100000}, 'steps_per_period', 'ultrasonic_frequency = 1e+06 Hz'),
    ({'j1': 1e-300, 'j2': 1e-300}, 'j1', 'equivalent mass'),   # m_eq underflows to 0
    ({'backlash': 1e-300, 'mesh_stiffness': 1e-300}, 'backlash', 'force scale'),
])
def test_derive_refuses_a_degenerate_rig_naming_what_to_change(changes, named, words):
    with pytest.raises(ParameterError) as error:
        derive(load_preset('paper-regimes').replace(**changes))
    assert error.value.name == named and words in str(error.value)


def test_the_bound_sits_between_the_ranges_and_round_off():
    ok = derive(load_preset('paper-regimes').replace(backlash=1e-12))   # Fm about 3.3e6
    assert 1e6 < ok.mean_force < MAX_SCALE
    for preset in ('paper-regimes', 'paper-table'):   # every range end alone is runnable
        for name, value in (('backlash', 0.1), ('mesh_stiffness', 1e12), ('te_amplitude', 1e-2),
                            ('mean_torque', 1e5), ('steps_per_period', 100000), ('j1', 1e4)):
            derive(load_preset(preset).replace(**{name: value}))


def test_the_summary_of_a_run_that_stopped_at_once_says_so():
    run = Run(amplitude=1.0, arrays={}, drive_side_impacts=0, back_side_impacts=0, mesh_cycles=0.0,
              peak_force=math.nan, rms_force=math.nan, lyapunov_exponent=math.nan, status=1)
    assert 'integration stopped' in run.summary() and 'non-finite' in run.summary()


@pytest.mark.parametrize('command', [['simulate', '--amplitude', '1', '--duration', '0.01'],
                                     ['demo', '--duration', '0.01']])
def test_offline_commands_exit_non_zero_with_the_reason(command):
    result = subprocess.run([find_executable('lapping_sim', 'lapping-sim'), *command,
                             '--set', 'backlash=1e-300'], text=True, capture_output=True,
                            timeout=120)
    assert result.returncode == 2, result.stdout + result.stderr
    assert "'backlash' = 1e-300" in result.stderr and 'not well scaled' in result.stderr
    assert 'Traceback' not in result.stderr
