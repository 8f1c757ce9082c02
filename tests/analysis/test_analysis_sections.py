"""The analysis follows the rig's Poincare section; a quasi-periodically forced rig is
classified as what it is."""

import numpy as np
import pytest

from lapping_sim.analysis.classify import (
    REGIME_PERIODIC_IMPACTS,
    REGIME_QUASI_PERIODIC,
    ChunkStats,
    classify,
)
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig


def verdict(amplitude, **changes):
    """1.7 s after a 0.1 s transient, classified as the analyser would (decimated samples)."""
    rig = LappingRig(load_preset('paper-regimes').replace(**changes))
    rig.amplitude = amplitude
    rig.advance(rig.steps_for(0.1))
    chunks = [rig.advance(rig.steps_for(0.02), decimation=10) for _ in range(85)]
    joined = {name: np.concatenate([getattr(c, name) for c in chunks])
              for name in ('x', 'force', 'strobe_x', 'strobe_x_dot')}
    stats = [ChunkStats(c.steps * rig.grid.step_seconds, c.drive_side_impacts,
                        c.back_side_impacts, c.peak_force, c.rms_force, c.min_deflection,
                        c.max_deflection) for c in chunks]
    return classify(joined['x'], joined['force'], 10 * rig.grid.step_seconds,
                    joined['strobe_x'], joined['strobe_x_dot'], 1 / rig.params.mesh_frequency,
                    rig.derived.strobe_period, amplitude, chunk_stats=stats)


def test_the_default_mesh_section_keeps_the_period_one_verdict_at_10():
    v = verdict(10.0)
    assert (v.regime, v.period) == (REGIME_PERIODIC_IMPACTS, 1)


@pytest.mark.parametrize('section', ['mesh', 'ultrasonic'])
def test_incommensurate_mesh_and_ultrasonic_forcing_is_quasi_periodic(section):
    """At f_e = 656.3 Hz, 21 kHz / f_e = 31.9976: no common period; the impacting motion
    (one impact per ultrasonic cycle) sampled once per mesh (or ultrasonic) cycle drifts
    round an invariant curve: no period, 0-1 test K near 0."""
    v = verdict(10.0, mesh_frequency=656.3, poincare_section=section)
    assert v.regime == REGIME_QUASI_PERIODIC, v.evidence
    assert v.zero_one_k < 0.2 and v.drive_side_impacts_per_mesh_cycle == pytest.approx(32, abs=1)
