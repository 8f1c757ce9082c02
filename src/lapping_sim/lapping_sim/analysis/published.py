"""The rig's data as the simulator publishes it, in plain Python: a core chunk's message
fields, and published messages (live rclpy ones or recorded rosbags ones) as analysis chunks.

Both message libraries give messages with the same field names, so the functions that
read messages take either. Stamps are whole nanoseconds (builtin_interfaces/Time), and
whatever predicts the published data (control.offline) rounds them here, as the node does.
Nothing here imports rclpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lapping_sim.analysis.classify import Verdict
from lapping_sim.analysis.stream import SampleChunk, StrobeChunk

# Fields of lapping_msgs/RegimeClassification filled from a Verdict.
VERDICT_FIELDS = ('regime', 'regime_name', 'period', 'contact_type',
                  'drive_side_impacts_per_mesh_cycle', 'back_side_impacts_per_mesh_cycle',
                  'lyapunov_exponent', 'lyapunov_fit_quality', 'zero_one_k', 'confidence',
                  'window_length', 'ultrasonic_amplitude', 'peak_force', 'rms_force',
                  'crest_factor', 'spectral_entropy', 'evidence')


def stamp_parts(seconds: float) -> tuple[int, int]:
    """(sec, nanosec) of a stamp at simulated seconds, rounded to whole nanoseconds; NaN or
    infinite (an empty window): time 0."""
    if not math.isfinite(seconds):
        return 0, 0
    sec, nanosec = divmod(round(seconds * 1e9), 10**9)
    return sec, nanosec


def published_stamp(seconds: float) -> float:
    """s, a stamp at simulated seconds as a subscriber reads it back (stamp_seconds)."""
    sec, nanosec = stamp_parts(seconds)
    return sec + nanosec * 1e-9


def stamp_seconds(header: Any) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


@dataclass(frozen=True)
class PublishedChunk:
    """One core chunk as LappingForce and MeshDeflection carry it: the stamp's parts and the
    fields both messages share (named as in the messages); the sample arrays are the core
    chunk's, made on each access as it makes them (a consumer holds one at a time)."""

    sec: int
    nanosec: int
    sequence: int
    sample_period: float            # s
    ultrasonic_amplitude: float     # N m
    peak_force: float               # N
    rms_force: float                # N
    min_deflection: float           # m
    max_deflection: float           # m
    drive_side_impacts: int
    back_side_impacts: int
    chunk: Any = field(repr=False)   # the core Chunk

    @property
    def force(self) -> NDArray[np.float64]:
        """N."""
        return self.chunk.force

    @property
    def deflection(self) -> NDArray[np.float64]:
        """m."""
        return self.chunk.deflection

    @property
    def deflection_rate(self) -> NDArray[np.float64]:
        """m/s."""
        return self.chunk.deflection_rate

    @property
    def stamp(self) -> float:
        """s, as a subscriber reads the stamp (stamp_seconds)."""
        return self.sec + self.nanosec * 1e-9

    def statistics(self) -> dict[str, Any]:
        """The scalar fields both messages carry besides their header, by message field name."""
        return dict(sequence=self.sequence, sample_period=self.sample_period,
                    ultrasonic_amplitude=self.ultrasonic_amplitude, peak_force=self.peak_force,
                    rms_force=self.rms_force, min_deflection=self.min_deflection,
                    max_deflection=self.max_deflection,
                    drive_side_impacts=self.drive_side_impacts,
                    back_side_impacts=self.back_side_impacts)

    def samples(self) -> SampleChunk:
        """The SampleChunk a subscriber makes of the two messages (sample_chunk)."""
        return _sample_chunk(self, self.stamp, self.deflection)


def published_chunk(chunk: Any, sequence: int, sample_period: float,
                    end_time: float) -> PublishedChunk:
    """A core Chunk as the simulator publishes it, stamped at its first sample (at end_time,
    s, if it has none)."""
    c = chunk
    sec, nanosec = stamp_parts(c.first_time if len(c.x) else end_time)
    return PublishedChunk(sec, nanosec, sequence, sample_period, c.amplitude, c.peak_force,
                          c.rms_force, c.min_deflection, c.max_deflection,
                          c.drive_side_impacts, c.back_side_impacts, c)


def published_strobes(chunk: Any, sequence: int, strobe_period: float) -> StrobeChunk:
    """The StrobeChunk a subscriber makes of a core Chunk's PoincareSection (one that holds
    strobes)."""
    return StrobeChunk(sequence=int(sequence), first_strobe_time=float(chunk.strobe_time[0]),
                       strobe_period=float(strobe_period),
                       x=np.asarray(chunk.strobe_x, dtype=np.float64),
                       x_dot=np.asarray(chunk.strobe_x_dot, dtype=np.float64))


def sample_chunk(force: Any, deflection: Any) -> SampleChunk:
    """One SampleChunk from a LappingForce and the MeshDeflection of the same sequence."""
    return _sample_chunk(force, stamp_seconds(force.header), deflection.deflection)


def _sample_chunk(fields: Any, stamp: float, deflection: Any) -> SampleChunk:
    """fields: anything with LappingForce's field names (a message, a PublishedChunk)."""
    return SampleChunk(
        sequence=int(fields.sequence), stamp=stamp, sample_period=float(fields.sample_period),
        amplitude=float(fields.ultrasonic_amplitude),
        force=np.asarray(fields.force, dtype=np.float64),
        deflection=np.asarray(deflection, dtype=np.float64),
        peak_force=float(fields.peak_force), rms_force=float(fields.rms_force),
        min_deflection=float(fields.min_deflection), max_deflection=float(fields.max_deflection),
        drive_side_impacts=int(fields.drive_side_impacts),
        back_side_impacts=int(fields.back_side_impacts))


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
