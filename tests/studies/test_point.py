"""The quick evidence of a study point agrees with the analyser's full verdict; the operating
line."""

from __future__ import annotations

import subprocess
import sys

import pytest

from lapping_sim.analysis.classify import (
    REGIME_CHAOTIC,
    REGIME_NO_SEPARATION,
    REGIME_PERIODIC_IMPACTS,
    REGIME_QUASI_PERIODIC,
)
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig
from lapping_sim.studies.axes import Axis
from lapping_sim.studies.map import Study, operating_line
from lapping_sim.studies.point import evaluate


@pytest.mark.parametrize('amplitude, regime, evidence', [
    (0.0, REGIME_NO_SEPARATION, 'counts'),
    (10.0, REGIME_PERIODIC_IMPACTS, 'period+tangent'),
    (16.5, REGIME_CHAOTIC, 'tangent'),
])
def test_the_quick_evidence_gives_the_analysers_verdict_in_a_fraction_of_the_time(
        amplitude, regime, evidence):
    quick, full = LappingRig(load_preset('paper-regimes')), LappingRig(load_preset('paper-regimes'))
    quick.amplitude = full.amplitude = amplitude
    fast = evaluate(quick, 0.1, 1.7)
    slow = evaluate(full, 0.1, 1.7, quick_windows=0)
    assert slow.evidence.startswith('analyser: ')
    assert fast.regime_code == slow.regime_code == regime
    assert fast.evidence == evidence
    assert fast.contact == slow.contact
    assert fast.simulated_seconds < slow.simulated_seconds / 5
    assert fast.drive_impacts_per_mesh_cycle == pytest.approx(slow.drive_impacts_per_mesh_cycle,
                                                              rel=0.1, abs=0.01)
    assert (fast.tangent_lyapunov > 0) == (slow.tangent_lyapunov > 0) == (regime == REGIME_CHAOTIC)


def test_the_operating_line_stops_at_the_first_point_beyond_the_onset():
    x = Axis('ultrasonic_amplitude', (0.0, 1.0, 2.0, 3.0, 4.0, 5.0))
    y = Axis('mean_torque', (3.0, 4.0, 5.0))
    study = Study(load_preset('paper-regimes'), x, y, ('up', 'down'), 0.1, 1.7)
    P, C = REGIME_PERIODIC_IMPACTS, REGIME_CHAOTIC
    N, Q = REGIME_NO_SEPARATION, REGIME_QUASI_PERIODIC
    codes = {(0, 'up'): [N, P, P, C, P, P],      # periodic again above chaos: not the line
             (1, 'up'): [N, N, P, P, Q, C],      # quasi-periodic counts as beyond the onset
             (2, 'up'): [N, N, N, N, N, N],      # no periodic impacts at all
             (0, 'down'): [P] * 6, (1, 'down'): [P] * 6, (2, 'down'): [P] * 6}
    rows = [{'x_index': str(i), 'y_index': str(j), 'x': repr(x.values[i]), 'direction': d,
             'regime_code': str(code)}
            for (j, d), row in codes.items() for i, code in enumerate(row)]
    line = operating_line(rows, study)
    assert line[:2] == [(3.0, 2.0), (4.0, 3.0)]
    assert line[2][0] == 5.0 and line[2][1] != line[2][1]   # NaN


def test_a_task_imports_nothing_of_ros():
    """What a Dask worker imports to run a row: core, analysis, studies; never rclpy."""
    code = ('import sys; from lapping_sim.studies.map import compute_row; '
            'import lapping_sim.studies.sweep; '
            'bad = sorted(m for m in sys.modules '
            'if m.split(".")[0] in ("rclpy", "rosidl_runtime_py") '
            'or m.startswith(("lapping_sim.ros", "lapping_sim.control"))); print(bad); '
            'sys.exit(1 if bad else 0)')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
