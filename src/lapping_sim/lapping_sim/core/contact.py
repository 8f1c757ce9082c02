"""The contact rule: which flanks the teeth strike, from what the rig counts.

It lives in the core because the rig's own run summary needs it; the analysis
builds its windows' contact verdicts on it (lapping_sim.analysis.contact).
With x = delta / b, x > 1 is contact on the drive flank, x < -1 on the back
flank, -1 <= x <= 1 the gap; an impact is an entry into contact.
"""

from __future__ import annotations

# Codes of lapping_msgs/RegimeClassification.
CONTACT_NONE = 0           # no separation: one flank in contact over the whole window
CONTACT_SINGLE_SIDED = 1   # separation; impacts (contact) on one flank only
CONTACT_DOUBLE_SIDED = 2   # separation with impacts on both flanks (rattle)
CONTACT_NAMES = {CONTACT_NONE: 'none', CONTACT_SINGLE_SIDED: 'single-sided',
                 CONTACT_DOUBLE_SIDED: 'double-sided'}


def contact_type_of(separated: bool, drive_impacts: int, back_impacts: int,
                    touched_drive: bool = False, touched_back: bool = False) -> int:
    """NONE without separation, DOUBLE when both flanks are struck (or touched), else SINGLE."""
    if not separated:
        return CONTACT_NONE
    if (drive_impacts > 0 or touched_drive) and (back_impacts > 0 or touched_back):
        return CONTACT_DOUBLE_SIDED
    return CONTACT_SINGLE_SIDED


def contact_from_impacts(drive_impacts: int, back_impacts: int) -> int:
    """Contact type from impact counts alone: no impact means no separation."""
    return contact_type_of(drive_impacts + back_impacts > 0, drive_impacts, back_impacts)
