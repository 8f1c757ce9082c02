"""Offline runs of the rig: a run as arrays, with progress, and its one-line summary."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math
import time

import numpy as np

from lapping_sim.core.contact import CONTACT_NAMES, contact_from_impacts
from lapping_sim.core.rig import Chunk, LappingRig

# A long run is cut into chunks of this much simulated time, so that memory
# stays bounded and progress can be reported; chunking changes nothing.
CHUNK_SECONDS = 0.02


@dataclass(frozen=True)
class Run:
    """Samples and strobes of one run at one amplitude, after its transient."""

    amplitude: float
    arrays: dict[str, np.ndarray]
    drive_side_impacts: int
    back_side_impacts: int
    mesh_cycles: float
    peak_force: float
    rms_force: float
    lyapunov_exponent: float
    status: int

    @property
    def contact(self) -> str:
        """Contact type by the rule the analysis shares, from the counts taken on every step."""
        return CONTACT_NAMES[contact_from_impacts(self.drive_side_impacts, self.back_side_impacts)]

    def summary(self) -> str:
        cycles = self.mesh_cycles if self.mesh_cycles > 0 else math.nan
        per_cycle = (self.drive_side_impacts / cycles, self.back_side_impacts / cycles)
        stopped = (f'integration stopped after {self.mesh_cycles:g} mesh cycles: non-finite state '
                   f'(status {self.status}); ' if self.status else '')
        return (f'T_a={self.amplitude:g} N m: {stopped}contact {self.contact}, '
                f'impacts per mesh cycle drive {per_cycle[0]:.2f} back {per_cycle[1]:.2f}, '
                f'Lyapunov {self.lyapunov_exponent:+.4g} 1/s, peak force {self.peak_force:.4g} N, '
                f'RMS force {self.rms_force:.4g} N')


ARRAY_NAMES = ('time', 'deflection', 'deflection_rate', 'force', 'x', 'x_dot',
               'strobe_time', 'strobe_x', 'strobe_x_dot')


def simulate(rig: LappingRig, duration: float, sample_rate: float, transient: float = 0.0,
             progress: Callable[[float], None] | None = None) -> Run:
    """Integrate transient (discarded) then duration seconds at the rig's amplitude.

    A sample rate finer than the exact step serves is served by a copy of the rig on a
    finer step grid (the given rig is then left where it was)."""
    if rig.params.integrator == 'exact' and sample_rate * rig.grid.step_seconds > 1 + 1e-9:
        rig = rig.rebuilt(rig.params, sample_rate=sample_rate)
    decimation = rig.decimation_for(sample_rate)
    chunk_steps = max(1, rig.steps_for(CHUNK_SECONDS))
    phases = ((rig.steps_for(transient), False), (rig.steps_for(duration), True))
    total = max(1, sum(steps for steps, _ in phases))
    done, kept = 0, []
    for steps, record in phases:
        end = rig.steps + steps
        while rig.steps < end:
            chunk = rig.advance(min(chunk_steps, end - rig.steps), decimation=decimation,
                                lyapunov=record)
            done += chunk.steps
            if record:
                kept.append(chunk)
            if progress:
                progress(done / total)
            if chunk.status:
                return _run_from(rig, kept)
    return _run_from(rig, kept)


def _run_from(rig: LappingRig, chunks: list[Chunk]) -> Run:
    arrays = {}
    for name in ARRAY_NAMES:
        parts = [getattr(c, name) for c in chunks]
        arrays[name] = np.concatenate(parts) if parts else np.empty(0)
    steps = sum(c.steps for c in chunks)
    seconds = steps * rig.grid.step_seconds
    growth = sum(c.lyapunov_exponent * c.steps for c in chunks if c.steps)
    rms = math.sqrt(sum(c.rms_force ** 2 * c.steps for c in chunks) / steps) if steps else math.nan
    return Run(
        amplitude=rig.amplitude, arrays=arrays,
        drive_side_impacts=sum(c.drive_side_impacts for c in chunks),
        back_side_impacts=sum(c.back_side_impacts for c in chunks),
        mesh_cycles=seconds * rig.params.mesh_frequency,
        peak_force=max((c.peak_force for c in chunks), default=math.nan), rms_force=rms,
        lyapunov_exponent=growth / steps if steps else math.nan,
        status=max((c.status for c in chunks), default=0))


class ProgressPrinter:
    """Prints a progress line at most once per interval of wall time."""

    def __init__(self, label: str, write: Callable[[str], None], interval: float = 1.0) -> None:
        self.label, self.write, self.interval = label, write, interval
        self.start = self.last = time.monotonic()

    def __call__(self, fraction: float) -> None:
        now = time.monotonic()
        started = self.last > self.start   # short runs stay quiet
        if now - self.last >= self.interval or (fraction >= 1.0 and started):
            self.last = now
            self.write(f'{self.label}: {100 * fraction:5.1f}% ({now - self.start:.1f} s)')
