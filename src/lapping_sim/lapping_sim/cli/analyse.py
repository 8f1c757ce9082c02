"""lapping-analyse: classify a recorded rig bag with the analyser's own algorithm.

The bag's chunks go through the same RigStream as in the analyser node, so a
recording analysed here gives the verdicts the node published live. One row
per amplitude segment: its final (settled) verdict, printed as the segment ends.

The bag is streamed: memory is bounded by the options below whatever the bag's length.
The plots are drawn from a bounded sample of each segment (its newest samples and
strobes) and a min/max overview of the whole bag; the verdicts for --json wait in a
temporary file. On a long bag, progress goes to stderr.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
import json
import math
from pathlib import Path
import sys
import tempfile
import time
from typing import IO, Any

import numpy as np

from lapping_sim.analysis.classify import Verdict
from lapping_sim.analysis.rig_stream import RigStream
from lapping_sim.analysis.settings import REFRESH_PERIOD, AnalysisSettings
from lapping_sim.analysis.stream import Analyser
from lapping_sim.bag.errors import BagContentError, BagError
from lapping_sim.bag.replay import RIG_TOPICS, bag_span, read_messages
from lapping_sim.cli.command import run_command
from lapping_sim.cli.sampling import Envelope, Tail
from lapping_sim.core.presets import DEFAULT_PRESET, load_preset, preset_names

# Newest samples and strobes kept per segment for its figure, and intervals of the whole
# bag's overview (the analysis itself keeps its own window, AnalysisSettings.max_samples).
PLOT_SAMPLES = 200_000
PLOT_STROBES = 20_000
OVERVIEW_INTERVALS = 2_000
MAX_KEPT = 10_000_000           # upper bound of each of the three options (memory bound)
PROGRESS_INTERVAL = 2.0         # wall s between progress lines


@dataclass(frozen=True)
class PlotBounds:
    """How much of the data the figures are drawn from (the memory the plots take)."""

    samples: int = PLOT_SAMPLES      # per segment: deflection, its rate and force
    strobes: int = PLOT_STROBES      # per segment
    intervals: int = OVERVIEW_INTERVALS   # of the whole bag's min/max overview


@dataclass
class SegmentSample:
    """The newest data of one segment, for its figure."""

    x: Tail                 # delta / b
    rate: Tail              # d delta / dt, m/s
    force: Tail             # N
    strobe_x: Tail
    strobe_x_dot: Tail

    @classmethod
    def bounded(cls, bounds: PlotBounds) -> SegmentSample:
        return cls(Tail(bounds.samples), Tail(bounds.samples), Tail(bounds.samples),
                   Tail(bounds.strobes), Tail(bounds.strobes))

    @property
    def kept(self) -> int:
        """Values held (samples and strobes)."""
        return sum(len(t) for t in (self.x, self.rate, self.force, self.strobe_x,
                                    self.strobe_x_dot))


@dataclass
class Segment:
    """One amplitude's span of the bag, its final verdict and (for plots) its newest data."""

    amplitude: float
    start: float
    end: float
    sample: SegmentSample | None = None
    final: Verdict | None = None
    verdicts: int = 0
    sample_period: float = math.nan


@dataclass
class Timeline:
    """The whole bag in bounded form: min/max per interval of the verdicts' regime and
    amplitude (by their end time) and of the force (by chunk)."""

    regime: Envelope
    amplitude: Envelope
    force: Envelope

    @classmethod
    def bounded(cls, intervals: int) -> Timeline:
        return cls(Envelope(intervals), Envelope(intervals), Envelope(intervals))

    def add_verdict(self, verdict: Verdict) -> None:
        self.regime.add(verdict.end_time, [verdict.regime])
        self.amplitude.add(verdict.end_time, [verdict.ultrasonic_amplitude])


@dataclass
class Counts:
    """What a run went through and the most it held at once."""

    verdicts: int = 0
    simulated_start: float = math.nan   # s, stamp of the first force chunk
    simulated_end: float = math.nan     # s, end of the last one
    peak_window: int = 0        # samples in the analyser's window
    peak_plot: int = 0          # samples and strobes kept for a segment's figure

    @property
    def simulated_seconds(self) -> float:
        span = self.simulated_end - self.simulated_start
        return span if math.isfinite(span) else 0.0


class BagAnalysis:
    """A bag through RigStream, message by message; segments come out as they end. With
    bounds, the figures' bounded sample is kept too (see PlotBounds and Timeline)."""

    def __init__(self, preset: str, refresh_period: float, bounds: PlotBounds | None = None,
                 on_verdict: Callable[[Verdict], None] | None = None) -> None:
        rig = load_preset(preset)
        self.backlash = rig.backlash
        self.analyser = Analyser(1.0 / rig.mesh_frequency,
                                 AnalysisSettings(backlash=rig.backlash))
        self.stream = RigStream(self.analyser, refresh_period)
        self.bounds = bounds
        self.timeline = Timeline.bounded(bounds.intervals) if bounds else None
        self.on_verdict = on_verdict
        self.counts = Counts()
        self.segment: Segment | None = None

    def segments(self, bag: str, progress: Progress | None = None) -> Iterator[Segment]:
        """Each segment once it has ended (the next one began, or the bag did)."""
        for topic, log_time, message in read_messages(bag, set(RIG_TOPICS)):
            ended = self.take(RIG_TOPICS[topic], message)
            if ended is not None:
                yield ended
            if progress is not None:
                progress.update(log_time, self.counts.simulated_seconds)
        if self.segment is None:
            raise BagContentError(f'bag {bag!r} holds no lapping force samples')
        self._note_peaks()
        yield self.segment

    def take(self, kind: str, message: Any) -> Segment | None:
        """One message; the segment it ended, if any. A verdict the message makes due
        belongs to the segment it arrives in, as the live node's would."""
        verdict = getattr(self.stream, kind)(message)
        ended = None
        if kind == 'force':
            ended = self._force(message)
        elif kind == 'deflection' and self.segment and self.segment.sample:
            self.segment.sample.x.extend(np.asarray(message.deflection) / self.backlash)
            self.segment.sample.rate.extend(message.deflection_rate)
        elif kind == 'poincare' and self.segment and self.segment.sample:
            self.segment.sample.strobe_x.extend(message.x)
            self.segment.sample.strobe_x_dot.extend(message.x_dot)
        if verdict is not None:
            self._verdict(verdict)
        return ended

    def _force(self, message: Any) -> Segment | None:
        stamp = message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec
        ended = None
        if self.segment is None or self.segment.amplitude != message.ultrasonic_amplitude:
            ended = self.segment
            if ended is not None:
                self._note_peaks()
            self.segment = Segment(float(message.ultrasonic_amplitude), stamp, stamp,
                                   SegmentSample.bounded(self.bounds) if self.bounds else None)
        segment = self.segment
        segment.end = stamp + len(message.force) * message.sample_period
        segment.sample_period = float(message.sample_period)
        if segment.sample:
            segment.sample.force.extend(message.force)
        if self.timeline:
            self.timeline.force.add(stamp, message.force)
        counts = self.counts
        if not math.isfinite(counts.simulated_start):
            counts.simulated_start = stamp
        counts.simulated_end = segment.end
        return ended

    def _verdict(self, verdict: Verdict) -> None:
        self.counts.verdicts += 1
        self.counts.peak_window = max(self.counts.peak_window, self.analyser.window.sample_count)
        if self.on_verdict:
            self.on_verdict(verdict)
        if self.timeline:
            self.timeline.add_verdict(verdict)
        if self.segment:
            self.segment.final = verdict
            self.segment.verdicts += 1

    def _note_peaks(self) -> None:
        if self.segment is not None and self.segment.sample is not None:
            self.counts.peak_plot = max(self.counts.peak_plot, self.segment.sample.kept)


class Progress:
    """Progress lines on stderr: share of the bag's log time read, simulated seconds read and
    their rate; one at each whole percent, at most one per `interval` wall seconds."""

    def __init__(self, span: tuple[int, int], interval: float, stream: IO[str] = sys.stderr):
        self.start, end = span
        self.duration = max(end - self.start, 1)     # ns of log time
        self.interval = interval
        self.stream = stream
        self.began = self._last = time.monotonic()
        self._percent = 0

    def update(self, log_time: int, simulated: float) -> None:
        percent = 100 * (log_time - self.start) // self.duration
        if percent <= self._percent:
            return
        now = time.monotonic()
        if now - self._last < self.interval:
            return
        self._percent, self._last = percent, now
        print(f'lapping-analyse: {percent} % of the bag read, {simulated:.1f} simulated s, '
              f'{self._rate(simulated, now):.2f} simulated s per wall s',
              file=self.stream, flush=True)

    def done(self, counts: Counts) -> None:
        now = time.monotonic()
        print(f'lapping-analyse: read {counts.simulated_seconds:.1f} simulated s in '
              f'{now - self.began:.1f} s ({self._rate(counts.simulated_seconds, now):.2f} '
              f'simulated s per wall s), {counts.verdicts} verdicts; held at most '
              f'{counts.peak_window} samples in the analysis window and '
              f'{counts.peak_plot} values for a segment\'s figure',
              file=self.stream, flush=True)

    def _rate(self, simulated: float, now: float) -> float:
        return simulated / max(now - self.began, 1e-9)


class JsonList:
    """A list written to a temporary file item by item, laid out as json.dumps(indent=1) lays
    out a list that is a member of the top-level object; memory stays bounded."""

    def __init__(self) -> None:
        self.file = tempfile.TemporaryFile('w+', encoding='utf-8')
        self.count = 0

    def append(self, item: Any) -> None:
        text = indented(json.dumps(json_safe(item), indent=1), '  ')
        self.file.write((',\n' if self.count else '') + '  ' + text)
        self.count += 1

    def copy_to(self, out: IO[str]) -> None:
        if not self.count:
            out.write('[]')
            return
        out.write('[\n')
        self.file.seek(0)
        while block := self.file.read(1 << 20):
            out.write(block)
        out.write('\n ]')

    def close(self) -> None:
        self.file.close()


def indented(text: str, prefix: str) -> str:
    """text with prefix before every line but the first."""
    return text.replace('\n', '\n' + prefix)


def write_json(path: str | Path, bag: str, table: list[dict], verdicts: JsonList) -> None:
    """The document json.dumps(indent=1) makes of {'bag', 'segments', 'verdicts'}, the
    verdicts copied from their temporary file."""
    with open(path, 'w', encoding='utf-8') as out:
        out.write('{\n "bag": ' + json.dumps(bag) + ',\n "segments": '
                  + indented(json.dumps(json_safe(table), indent=1), ' ') + ',\n "verdicts": ')
        verdicts.copy_to(out)
        out.write('\n}')


def row(s: Segment) -> dict:
    v = s.final
    return {
        'start': s.start, 'end': s.end, 'amplitude': s.amplitude,
        'regime': v.regime_name if v else 'insufficient data', 'period': v.period if v else 0,
        'contact': v.contact_name if v else 'unknown',
        'lyapunov_exponent': v.lyapunov_exponent if v else math.nan,
        'zero_one_k': v.zero_one_k if v else math.nan,
        'peak_force': v.peak_force if v else math.nan,
        'rms_force': v.rms_force if v else math.nan,
        'confidence': v.confidence if v else 0.0, 'evidence': v.evidence if v else ''}


def table_header() -> str:
    header = (f'{"time span (s)":>17} {"T_a (N m)":>9} {"regime":<22} {"period":>6} '
              f'{"contact":<13} {"Lyapunov (1/s)":>14} {"K":>5} {"peak (N)":>9} {"RMS (N)":>8}')
    return header + '\n' + '-' * len(header)


def table_line(r: dict) -> str:
    return (f'{r["start"]:8.3f}-{r["end"]:<8.3f} {r["amplitude"]:9.3g} {r["regime"]:<22} '
            f'{r["period"]:>6} {r["contact"]:<13} {r["lyapunov_exponent"]:>14.4g} '
            f'{r["zero_one_k"]:>5.2f} {r["peak_force"]:>9.4g} {r["rms_force"]:>8.4g}')


def print_table(table: list[dict]) -> None:
    print(table_header())
    for r in table:
        print(table_line(r))


def json_safe(value):
    """NaN and infinities are not JSON: write them as null."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@dataclass
class Report:
    """What a streamed analysis leaves: the table, the figures drawn, the counts."""

    table: list[dict] = field(default_factory=list)
    plots: list[Path] = field(default_factory=list)
    counts: Counts = field(default_factory=Counts)


def analyse_bag(bag: str, preset: str, refresh_period: float, plots: str | Path | None = None,
                bounds: PlotBounds = PlotBounds(), on_verdict: Callable[[Verdict], None] | None
                = None, progress: Progress | None = None, on_row: Callable[[dict], None]
                | None = None) -> Report:
    """Stream the bag: each segment's row (given to on_row) and figure as it ends, the
    timeline figure at the end."""
    if plots:   # matplotlib takes seconds to import: only when figures are wanted
        from lapping_sim.cli.plots import plot_segment, plot_timeline
    analysis = BagAnalysis(preset, refresh_period, bounds if plots else None, on_verdict)
    report = Report(counts=analysis.counts)
    for index, segment in enumerate(analysis.segments(bag, progress)):
        report.table.append(row(segment))
        if on_row:
            on_row(report.table[-1])
        if plots:
            report.plots.append(plot_segment(segment, index, plots))
    if plots and analysis.timeline:
        report.plots.append(plot_timeline(analysis.timeline, plots))
    return report


def positive_count(text: str) -> int:
    value = int(text)
    if not 1 <= value <= MAX_KEPT:
        raise argparse.ArgumentTypeError(f'{value} is not between 1 and {MAX_KEPT}')
    return value


def wall_seconds(text: str) -> float:
    value = float(text)
    if not 0 <= value < math.inf:
        raise argparse.ArgumentTypeError(f'{value} is not a finite number of seconds >= 0')
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='lapping-analyse', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag', help='rosbag2 directory (MCAP) recorded from the rig')
    parser.add_argument('--preset', default=DEFAULT_PRESET, choices=preset_names(),
                        help='rig preset the bag was recorded with: backlash and mesh frequency')
    parser.add_argument('--refresh-period', type=float, default=REFRESH_PERIOD,
                        help=f'simulated seconds between verdicts, as the analyser node '
                             f'(default {REFRESH_PERIOD:g})')
    parser.add_argument('--json', metavar='FILE', help='write the table and every verdict as JSON')
    parser.add_argument('--plots', metavar='DIR', help='write PNG figures here')
    parser.add_argument('--plot-samples', type=positive_count, default=PLOT_SAMPLES, metavar='N',
                        help=f'newest samples of each segment its figure shows (default '
                             f'{PLOT_SAMPLES})')
    parser.add_argument('--plot-strobes', type=positive_count, default=PLOT_STROBES, metavar='N',
                        help=f'newest strobes of each segment its Poincare map shows (default '
                             f'{PLOT_STROBES})')
    parser.add_argument('--overview-intervals', type=positive_count, default=OVERVIEW_INTERVALS,
                        metavar='N', help='intervals (min and max each) of the whole bag\'s '
                        f'overview; rounded up to even (default {OVERVIEW_INTERVALS})')
    parser.add_argument('--progress-interval', type=wall_seconds, default=PROGRESS_INTERVAL,
                        metavar='S', help=f'wall seconds between progress lines on stderr, one '
                        f'at most per whole percent of the bag (default {PROGRESS_INTERVAL:g}; '
                        '0: every percent)')
    parser.add_argument('--quiet', action='store_true', help='no progress or summary on stderr')
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return run_command('lapping-analyse', lambda: run(args), (BagError,))


class TablePrinter:
    """The table on stdout a row at a time, its header with the first row (none without)."""

    def __init__(self) -> None:
        self.rows = 0

    def __call__(self, r: dict) -> None:
        if not self.rows:
            print(table_header(), flush=True)
        self.rows += 1
        print(table_line(r), flush=True)


def run(args: argparse.Namespace) -> int:
    bounds = PlotBounds(args.plot_samples, args.plot_strobes,
                        args.overview_intervals + args.overview_intervals % 2)
    progress = None if args.quiet else Progress(bag_span(args.bag), args.progress_interval)
    verdicts = JsonList() if args.json else None
    try:
        report = analyse_bag(args.bag, args.preset, args.refresh_period, args.plots, bounds,
                             (lambda v: verdicts.append(asdict(v))) if verdicts else None,
                             progress, TablePrinter())
        if verdicts:
            write_json(args.json, args.bag, report.table, verdicts)
            print(f'json: {args.json}')
    finally:
        if verdicts:
            verdicts.close()
    for path in report.plots:
        print(f'plot: {path}')
    if progress:
        progress.done(report.counts)
    return 0


if __name__ == '__main__':
    sys.exit(main())
