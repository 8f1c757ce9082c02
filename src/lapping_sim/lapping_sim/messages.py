"""Rig messages to analysis chunks and back, for live (rclpy) and recorded (rosbags) messages.

Both libraries give messages with the same field names, so these functions
take either: the analyser node and the offline bag analysis share them, and
only the source of the messages differs. Nothing here imports rclpy.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .analysis.classify import Verdict
from .analysis.stream import SampleChunk, StrobeChunk

# Fields of lapping_msgs/RegimeClassification filled from a Verdict.
VERDICT_FIELDS = ('regime', 'regime_name', 'period', 'contact_type',
                  'drive_side_impacts_per_mesh_cycle', 'back_side_impacts_per_mesh_cycle',
                  'lyapunov_exponent', 'lyapunov_fit_quality', 'zero_one_k', 'confidence',
                  'window_length', 'ultrasonic_amplitude', 'peak_force', 'rms_force',
                  'crest_factor', 'spectral_entropy', 'evidence')


def stamp_seconds(header: Any) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def sample_chunk(force: Any, deflection: Any) -> SampleChunk:
    """One SampleChunk from a LappingForce and the MeshDeflection of the same sequence."""
    return SampleChunk(
        sequence=int(force.sequence), stamp=stamp_seconds(force.header),
        sample_period=float(force.sample_period), amplitude=float(force.ultrasonic_amplitude),
        force=np.asarray(force.force, dtype=np.float64),
        deflection=np.asarray(deflection.deflection, dtype=np.float64),
        peak_force=float(force.peak_force), rms_force=float(force.rms_force),
        min_deflection=float(force.min_deflection), max_deflection=float(force.max_deflection),
        drive_side_impacts=int(force.drive_side_impacts),
        back_side_impacts=int(force.back_side_impacts))


def strobe_chunk(poincare: Any) -> StrobeChunk:
    return StrobeChunk(sequence=int(poincare.sequence),
                       first_strobe_time=float(poincare.first_strobe_time),
                       strobe_period=float(poincare.strobe_period),
                       x=np.asarray(poincare.x, dtype=np.float64),
                       x_dot=np.asarray(poincare.x_dot, dtype=np.float64))


def verdict_values(verdict: Verdict) -> dict[str, Any]:
    """Keyword arguments for a RegimeClassification message (without its header)."""
    values = {name: getattr(verdict, name) for name in VERDICT_FIELDS}
    values['window_length'] = float(values['window_length'])
    return values


class SequencePairer:
    """Pairs LappingForce and MeshDeflection messages by sequence number, in either order."""

    def __init__(self, capacity: int = 64) -> None:
        self.capacity = capacity
        self._force: dict[int, Any] = {}
        self._deflection: dict[int, Any] = {}

    def add_force(self, message: Any) -> SampleChunk | None:
        return self._add(message, self._force, self._deflection, first_is_force=True)

    def add_deflection(self, message: Any) -> SampleChunk | None:
        return self._add(message, self._deflection, self._force, first_is_force=False)

    def _add(self, message: Any, mine: dict, theirs: dict, first_is_force: bool) -> SampleChunk | None:
        other = theirs.pop(int(message.sequence), None)
        if other is None:
            mine[int(message.sequence)] = message
            while len(mine) > self.capacity:      # the partner was lost: forget the oldest
                mine.pop(min(mine))
            return None
        return sample_chunk(message, other) if first_is_force else sample_chunk(other, message)


class RigStream:
    """Rig messages in, a verdict out once per refresh_period slot of the data's simulated time.

    Slots follow the data, not a clock, so live and replayed data give the same
    verdicts; a slot change backwards (the rig was reset) refreshes too.
    """

    def __init__(self, analyser: Any, refresh_period: float) -> None:
        self.analyser = analyser
        self.refresh_period = refresh_period
        self.pairer = SequencePairer()
        self._slot: int | None = None

    def force(self, message: Any) -> Verdict | None:
        return self._samples(self.pairer.add_force(message))

    def deflection(self, message: Any) -> Verdict | None:
        return self._samples(self.pairer.add_deflection(message))

    def poincare(self, message: Any) -> Verdict | None:
        self.analyser.add_strobes(strobe_chunk(message))
        return self._refresh_if_due()

    def _samples(self, chunk: SampleChunk | None) -> Verdict | None:
        if chunk is None:
            return None
        self.analyser.add_samples(chunk)
        return self._refresh_if_due()

    def _refresh_if_due(self) -> Verdict | None:
        now = self.analyser.window.latest_time
        if not math.isfinite(now) or int(now // self.refresh_period) == self._slot:
            return None
        self._slot = int(now // self.refresh_period)
        return self.analyser.classify()
