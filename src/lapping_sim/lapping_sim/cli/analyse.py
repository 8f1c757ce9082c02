"""lapping-analyse: classify a recorded rig bag with the analyser's own algorithm.

The bag's chunks go through the same RigStream as in the analyser node, so a
recording analysed here gives the verdicts the node published live. One row
per amplitude segment: its final (settled) verdict.
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass, field
import json
import math
from pathlib import Path
import sys

import numpy as np

from lapping_sim.analysis.classify import Verdict
from lapping_sim.analysis.rig_stream import RigStream
from lapping_sim.analysis.settings import REFRESH_PERIOD, AnalysisSettings
from lapping_sim.analysis.stream import Analyser
from lapping_sim.bag.errors import BagContentError, BagError
from lapping_sim.bag.replay import RIG_TOPICS, read_messages
from lapping_sim.cli.command import run_command
from lapping_sim.core.presets import DEFAULT_PRESET, load_preset, preset_names

# Samples kept per segment for the plots (the analysis itself keeps its own window).
PLOT_SAMPLES = 200_000


@dataclass
class Segment:
    """The data at one ultrasonic amplitude, and the verdicts on it."""

    amplitude: float
    start: float
    end: float
    verdicts: list[Verdict] = field(default_factory=list)
    x: list[np.ndarray] = field(default_factory=list)
    rate: list[np.ndarray] = field(default_factory=list)      # d delta / dt, m/s
    force: list[np.ndarray] = field(default_factory=list)
    strobe_x: list[np.ndarray] = field(default_factory=list)
    strobe_x_dot: list[np.ndarray] = field(default_factory=list)
    sample_period: float = math.nan

    @property
    def final(self) -> Verdict | None:
        return self.verdicts[-1] if self.verdicts else None


def analyse(bag: str, preset: str, refresh_period: float) -> tuple[list[Segment], list[Verdict]]:
    rig = load_preset(preset)
    stream = RigStream(Analyser(1.0 / rig.mesh_frequency, AnalysisSettings(backlash=rig.backlash)),
                       refresh_period)
    segments: list[Segment] = []
    verdicts: list[Verdict] = []
    for topic, _, message in read_messages(bag, set(RIG_TOPICS)):
        kind = RIG_TOPICS[topic]
        verdict = getattr(stream, kind)(message)
        if kind == 'force':
            stamp = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
            if not segments or segments[-1].amplitude != message.ultrasonic_amplitude:
                segments.append(Segment(float(message.ultrasonic_amplitude), stamp, stamp))
            segment = segments[-1]
            segment.end = stamp + len(message.force) * message.sample_period
            segment.sample_period = float(message.sample_period)
            segment.force.append(np.asarray(message.force))
        elif kind == 'deflection' and segments:
            segments[-1].x.append(np.asarray(message.deflection) / rig.backlash)
            segments[-1].rate.append(np.asarray(message.deflection_rate))
        elif kind == 'poincare' and segments:
            segments[-1].strobe_x.append(np.asarray(message.x))
            segments[-1].strobe_x_dot.append(np.asarray(message.x_dot))
        if verdict is not None:
            verdicts.append(verdict)
            if segments:
                segments[-1].verdicts.append(verdict)
    if not segments:
        raise BagContentError(f'bag {bag!r} holds no lapping force samples')
    return segments, verdicts


def rows(segments: list[Segment]) -> list[dict]:
    table = []
    for s in segments:
        v = s.final
        table.append({
            'start': s.start, 'end': s.end, 'amplitude': s.amplitude,
            'regime': v.regime_name if v else 'insufficient data', 'period': v.period if v else 0,
            'contact': v.contact_name if v else 'unknown',
            'lyapunov_exponent': v.lyapunov_exponent if v else math.nan,
            'zero_one_k': v.zero_one_k if v else math.nan,
            'peak_force': v.peak_force if v else math.nan,
            'rms_force': v.rms_force if v else math.nan,
            'confidence': v.confidence if v else 0.0, 'evidence': v.evidence if v else ''})
    return table


def print_table(table: list[dict]) -> None:
    header = (f'{"time span (s)":>17} {"T_a (N m)":>9} {"regime":<22} {"period":>6} '
              f'{"contact":<13} {"Lyapunov (1/s)":>14} {"K":>5} {"peak (N)":>9} {"RMS (N)":>8}')
    print(header)
    print('-' * len(header))
    for r in table:
        print(f'{r["start"]:8.3f}-{r["end"]:<8.3f} {r["amplitude"]:9.3g} {r["regime"]:<22} '
              f'{r["period"]:>6} {r["contact"]:<13} {r["lyapunov_exponent"]:>14.4g} '
              f'{r["zero_one_k"]:>5.2f} {r["peak_force"]:>9.4g} {r["rms_force"]:>8.4g}')


def json_safe(value):
    """NaN and infinities are not JSON: write them as null."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='lapping-analyse', description=__doc__)
    parser.add_argument('bag', help='rosbag2 directory (MCAP) recorded from the rig')
    parser.add_argument('--preset', default=DEFAULT_PRESET, choices=preset_names(),
                        help='rig preset the bag was recorded with: backlash and mesh frequency')
    parser.add_argument('--refresh-period', type=float, default=REFRESH_PERIOD,
                        help=f'simulated seconds between verdicts, as the analyser node '
                             f'(default {REFRESH_PERIOD:g})')
    parser.add_argument('--json', metavar='FILE', help='write the table and every verdict as JSON')
    parser.add_argument('--plots', metavar='DIR', help='write PNG figures here')
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return run_command('lapping-analyse', lambda: run(args), (BagError,))


def run(args: argparse.Namespace) -> int:
    segments, verdicts = analyse(args.bag, args.preset, args.refresh_period)
    table = rows(segments)
    print_table(table)
    if args.json:
        document = {'bag': args.bag, 'segments': table, 'verdicts': [asdict(v) for v in verdicts]}
        Path(args.json).write_text(json.dumps(json_safe(document), indent=1))
        print(f'json: {args.json}')
    if args.plots:
        from lapping_sim.cli.plots import plot_analysis
        for path in plot_analysis(segments, verdicts, args.plots):
            print(f'plot: {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
