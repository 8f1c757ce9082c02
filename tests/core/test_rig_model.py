"""The rig model's public values have one source each, and the kernels' compiled cache
follows their sources."""

import pytest

from lapping_sim.core import warm
from lapping_sim.core.errors import ParameterError
from lapping_sim.core.rig import LappingRig


def test_the_parameters_read_back_the_amplitude_in_force(regimes):
    """rig.params.ultrasonic_amplitude is the T_a the next chunk integrates with, however it
    was set: at construction, through rig.amplitude, and in a copy or a rebuilt rig."""
    rig = LappingRig(regimes.replace(ultrasonic_amplitude=3.0))
    assert rig.amplitude == rig.params.ultrasonic_amplitude == 3.0
    rig.amplitude = 16.5
    assert rig.params.ultrasonic_amplitude == 16.5
    assert rig.advance(10).amplitude == 16.5
    twin = rig.copy()
    twin.amplitude = 10.0
    assert (rig.params.ultrasonic_amplitude, twin.params.ultrasonic_amplitude) == (16.5, 10.0)
    rebuilt = rig.rebuilt(rig.params.replace(mean_torque=5.0))
    assert rebuilt.params.ultrasonic_amplitude == 16.5 and rebuilt.params.mean_torque == 5.0


@pytest.mark.parametrize('bad', [-1.0, float('nan'), float('inf')])
def test_a_bad_amplitude_is_refused_naming_the_parameter_and_changes_nothing(regimes, bad):
    rig = LappingRig(regimes)
    with pytest.raises(ParameterError, match='ultrasonic_amplitude'):
        rig.amplitude = bad
    assert rig.amplitude == rig.params.ultrasonic_amplitude == regimes.ultrasonic_amplitude


def test_the_kernel_cache_is_emptied_when_the_core_sources_change(tmp_path, monkeypatch):
    """numba checks only a cached function's own file; the exact kernel's driver compiles its
    phases from other files in, so warm empties a cache made from other sources."""
    cache = tmp_path / 'cache'
    assert warm.clear_stale_cache(cache)                 # no stamp: made from unknown sources
    (cache / 'kernel.nbi').write_text('compiled')
    assert not warm.clear_stale_cache(cache)             # the same sources: kept
    assert (cache / 'kernel.nbi').exists()
    monkeypatch.setattr(warm, 'sources_digest', lambda: 'other sources')
    assert warm.clear_stale_cache(cache)
    assert not (cache / 'kernel.nbi').exists()
