"""Tooth contact type and impact rates, from deflection samples or from published counts.

Convention of the paper's backlash function: with x = delta / b, x > 1 is contact
on the drive flank, x < -1 on the back flank, -1 <= x <= 1 the gap. An impact is
an entry into contact: x rising through +1 (drive side) or falling through -1
(back side), the same rule the rig applies on every integration step.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike

from lapping_sim.analysis._checks import count, positive, series
from lapping_sim.analysis.errors import AnalysisError
from lapping_sim.core.contact import (  # noqa: F401
    CONTACT_DOUBLE_SIDED,
    CONTACT_NAMES,
    CONTACT_NONE,
    CONTACT_SINGLE_SIDED,
    contact_type_of,
)


@dataclass(frozen=True)
class ContactSummary:
    """Contact over one window."""

    contact_type: int               # CONTACT_* code
    drive_side_impacts: int         # count over the window
    back_side_impacts: int          # count over the window
    mesh_cycles: float              # 1, window length in mesh cycles
    drive_side_rate: float          # 1/cycle, drive-side impacts per mesh cycle
    back_side_rate: float           # 1/cycle, back-side impacts per mesh cycle
    separated: bool                 # the teeth left contact at least once
    source: str                     # 'samples' or 'counts'
    samples: int = 0                # samples judged (0 for counts)

    @property
    def samples_per_impact(self) -> float:
        """Sampling density of the impacts (inf without impacts or for counts)."""
        impacts = self.drive_side_impacts + self.back_side_impacts
        return self.samples / impacts if self.samples and impacts else math.inf

    @property
    def name(self) -> str:
        return CONTACT_NAMES[self.contact_type]


def count_impacts(x: ArrayLike) -> tuple[int, int]:
    """(drive, back) entries into contact in the non-dimensional deflection samples x."""
    values = series('x', x)
    before, after = values[:-1], values[1:]
    drive = int(np.count_nonzero((before <= 1.0) & (after > 1.0)))
    back = int(np.count_nonzero((before >= -1.0) & (after < -1.0)))
    return drive, back


def contact_from_samples(x: ArrayLike, sample_period: float, mesh_period: float) -> ContactSummary:
    """Contact from non-dimensional deflection samples x = delta / b.

    Decimated samples can miss an excursion shorter than one sample period, so
    published per-step counts (contact_from_counts) are preferred when available.
    """
    values = series('x', x, min_length=2)
    dt = positive('sample_period', sample_period)
    t_mesh = positive('mesh_period', mesh_period)
    drive, back = count_impacts(values)
    on_drive, on_back = values > 1.0, values < -1.0
    separated = not (bool(np.all(on_drive)) or bool(np.all(on_back)))
    kind = contact_type_of(separated, drive, back, bool(np.any(on_drive)), bool(np.any(on_back)))
    cycles = values.size * dt / t_mesh
    return ContactSummary(kind, drive, back, cycles, drive / cycles, back / cycles, separated,
                          'samples', values.size)


def contact_from_deflection(deflection: ArrayLike, backlash: float, sample_period: float,
                            mesh_period: float) -> ContactSummary:
    """Contact from deflection samples delta in m, with b the half backlash in m."""
    values = series('deflection', deflection, min_length=2)
    return contact_from_samples(values / positive('backlash', backlash), sample_period,
                                mesh_period)


def contact_from_counts(drive_side_impacts: int, back_side_impacts: int, duration: float,
                        mesh_period: float, min_x: float | None = None,
                        max_x: float | None = None) -> ContactSummary:
    """Contact from impact counts summed over chunks, which the rig takes on every step.

    duration: s, simulated time the counts cover. min_x, max_x: the window's extremes
    of delta / b (the chunks' min/max deflection over b), also taken on every step;
    they settle separation exactly. Without them, no impact means no separation.
    """
    drive = count('drive_side_impacts', drive_side_impacts)
    back = count('back_side_impacts', back_side_impacts)
    cycles = positive('duration', duration) / positive('mesh_period', mesh_period)
    if (min_x is None) != (max_x is None):
        raise AnalysisError('min_x/max_x', (min_x, max_x), 'give both extremes or neither')
    if min_x is not None and max_x is not None:
        if not (np.isfinite(min_x) and np.isfinite(max_x) and min_x <= max_x):
            raise AnalysisError('min_x/max_x', (min_x, max_x), 'must be finite with min <= max')
        separated = not (min_x > 1.0 or max_x < -1.0) or (drive > 0 and back > 0)
        touched_drive, touched_back = max_x > 1.0, min_x < -1.0
    else:
        separated = drive + back > 0
        touched_drive = touched_back = False
    kind = contact_type_of(separated, drive, back, touched_drive, touched_back)
    return ContactSummary(kind, drive, back, cycles, drive / cycles, back / cycles, separated,
                          'counts')
