"""The reset's trial run: None when a fresh rig runs as long as the failed one did, else
where and how it stopped."""

from types import SimpleNamespace

from lapping_sim.core import trial
from lapping_sim.core.presets import load_preset


def test_a_healthy_rig_passes_the_trial():
    assert trial.trial_failure(load_preset(), 10.0, 0.01, 10_000_000) is None


def test_a_rig_that_fails_again_says_where(monkeypatch):
    class Failing:
        def __init__(self, params):
            self.time, self.amplitude, self.asked = 0.0, None, None

        def steps_for(self, seconds):
            return round(seconds * 1e6)

        def advance(self, steps, decimation):
            self.asked, self.time = (steps, decimation), 0.25
            return SimpleNamespace(status=3)

    rig = Failing(load_preset())
    monkeypatch.setattr(trial, 'LappingRig', lambda params: rig)
    failure = trial.trial_failure(load_preset(), 12.0, 0.5, 1000)
    assert failure == trial.TrialFailure(time=0.25, status=3)
    assert rig.amplitude == 12.0 and rig.asked == (1000, 1000)   # max_steps caps the steps
