"""A trial run on a fresh rig: does a rig with these parameters run as long as one that
failed did? The simulator's reset after a failure succeeds only if it does."""

from __future__ import annotations

from dataclasses import dataclass

from lapping_sim.core.params import RigParameters
from lapping_sim.core.rig import LappingRig


@dataclass(frozen=True)
class TrialFailure:
    """Where and how a trial rig stopped."""

    time: float    # s, simulated time it reached
    status: int    # the kernel's non-zero status


def trial_failure(params: RigParameters, amplitude: float, seconds: float,
                  max_steps: int) -> TrialFailure | None:
    """None if a fresh rig at amplitude runs for seconds (at most max_steps steps) with a
    finite state, else where it stopped."""
    trial = LappingRig(params)
    trial.amplitude = amplitude
    n = min(trial.steps_for(seconds) + 1, max_steps)
    status = trial.advance(n, decimation=n).status
    return TrialFailure(trial.time, status) if status else None
