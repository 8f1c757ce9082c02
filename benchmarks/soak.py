"""Soak the whole rig: simulator, analyser, recorder and scenario player at real-time factor 1.

    python benchmarks/soak.py --minutes 10

T_a cycles through 0, 10 and 16.5 N m, each held --step-seconds (20) of simulated time.
The processes start as lapping-rig starts them (lapping_sim.cli.processes, the simulator
held by its start gate until the recorder and analyser listen). Every --sample-period wall
seconds the RSS and CPU of each node are read from /proc, and the real-time factor from
the simulator's /diagnostics. At the end the bag's data topics are read back with rosbags
and their sequence numbers audited, and the analyser's own counts are taken from its last
/diagnostics. Memory growth after --warmup s: the median RSS over the last amplitude cycle
less the median over the first cycle after the warm-up (see Usage.growth). The last line:

    soak_lost=<data messages missing from the bag> rss_growth_mb_max=<MB, worst node>
    rtf_median=<achieved real-time factor> analyser_dropped=<chunks> verdicts_skipped=<n>
    simulated_s=<the rig's simulated time at the end>
    load_before=<1-minute load average at the start> load_after=<at the end>
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from datetime import datetime
import json
import math
from pathlib import Path
import statistics
import sys
import time

from common import cpu_seconds, machine_load, rss_mb
from lapping_sim.bag.replay import read_messages
from lapping_sim.cli.processes import ProcessGroup
from lapping_sim.cli.rig import CONSUMERS
from lapping_sim.interface import RIG_DATA_TOPICS
from lapping_sim.ros.rig_monitor import Monitor

AMPLITUDES = (0.0, 10.0, 16.5)
NODES = ('simulator', 'analyser', 'recorder', 'scenario_player')


@dataclass
class Usage:
    """RSS (MB) and CPU (% of one core) samples of one process, from /proc."""

    pid: int
    times: list[float] = field(default_factory=list)      # s, monotonic
    rss_mb: list[float] = field(default_factory=list)
    cpu_percent: list[float] = field(default_factory=list)
    _last: tuple[float, float] | None = None

    def sample(self, now: float) -> bool:
        try:
            rss, cpu = rss_mb(self.pid), cpu_seconds(self.pid)
        except (OSError, IndexError, ValueError):   # the process is gone
            return False
        if self._last is not None:
            self.cpu_percent.append(100.0 * (cpu - self._last[1]) / max(now - self._last[0], 1e-9))
        self._last = (now, cpu)
        self.times.append(now)
        self.rss_mb.append(rss)
        return True

    def growth(self, start: float, window: float) -> float:
        """MB: the median RSS over the last window s, less the median over the first window s
        from start. Medians over whole amplitude cycles: a classification's temporary arrays
        (up to 20 MB, freed at once) are not growth, a level that keeps rising is."""
        first = [r for t, r in zip(self.times, self.rss_mb) if start <= t < start + window]
        last = [r for t, r in zip(self.times, self.rss_mb) if t > self.times[-1] - window]
        return statistics.median(last) - statistics.median(first) if first else math.nan


def audit(bag: Path, topics: tuple[str, ...]) -> dict[str, dict]:
    """Per data topic: messages, first and last sequence, and how many numbers are missing
    from 1 to the last one (before the first one included: the bag must begin at 1)."""
    seen: dict[str, list[int]] = {t: [] for t in topics}
    for topic, _, message in read_messages(bag, set(topics)):
        seen[topic].append(int(message.sequence))
    report = {}
    for topic, numbers in seen.items():
        last = max(numbers, default=0)
        report[topic] = {'messages': len(numbers), 'first': min(numbers, default=0), 'last': last,
                         'missing': last - len(set(numbers)),
                         'out_of_order': sum(b <= a for a, b in zip(numbers, numbers[1:]))}
    return report


def schedule_file(path: Path, minutes: float, step_seconds: float) -> float:
    """Write the cycling schedule (enough steps for the soak); its duration in s."""
    steps = max(3, math.ceil(minutes * 60.0 / step_seconds))
    path.write_text(json.dumps({'steps': [
        {'amplitude': AMPLITUDES[i % len(AMPLITUDES)], 'duration': step_seconds}
        for i in range(steps)]}))
    return steps * step_seconds


def run(args: argparse.Namespace) -> int:
    load_before = machine_load()
    output = Path(args.output or Path('output') / datetime.now().strftime('soak_%Y%m%d_%H%M%S'))
    output.mkdir(parents=True, exist_ok=True)
    duration = schedule_file(output / 'schedule.yaml', args.minutes, args.step_seconds)
    processes, monitor = ProcessGroup(output / 'logs'), Monitor(print_verdicts=False)
    diagnostics = monitor.diagnostics
    usage: dict[str, Usage] = {}
    rtf: list[float] = []
    try:
        # The simulator's own start gate holds the rig until analyser and recorder are matched.
        processes.start('simulator', 'simulator', '-p', 'real_time_factor:=1.0',
                        '-p', f'wait_for_subscribers:={CONSUMERS}')
        processes.start('analyser', 'analyser')
        processes.start('recorder', 'recorder', '-p', f'output:={output / "bag"}')
        processes.start('scenario_player', 'scenario_player',
                        '-p', f'schedule:={output / "schedule.yaml"}')
        started = time.monotonic()
        usage = {name: Usage(processes.processes[name].pid) for name in NODES}
        print(f'soak: {duration:g} s of simulated time, T_a {"/".join(map(str, AMPLITUDES))} N m '
              f'every {args.step_seconds:g} s; output {output}', flush=True)
        next_sample = started
        while processes.processes['scenario_player'].poll() is None:
            if processes.failed() or time.monotonic() > started + duration + args.timeout:
                raise RuntimeError(f'soak stopped early: failed {processes.failed() or "none"}, '
                                   f'logs in {processes.log_dir}')
            monitor.spin_for(0.2)
            now = time.monotonic()
            if now >= next_sample:
                next_sample += args.sample_period
                for u in usage.values():
                    u.sample(now)
                window = diagnostics.get('simulator: rig', {}).get('real_time_factor_window')
                if window is not None and now - started > args.sample_period:
                    rtf.append(float(window))
                line = ' '.join(f'{n}={u.rss_mb[-1]:.1f}MB/{(u.cpu_percent or [0])[-1]:.0f}%'
                                for n, u in usage.items() if u.rss_mb)
                print(f'  t = {now - started:6.0f} s  {line}', flush=True)
        print(monitor.finish(), flush=True)   # the bag ends where the rig did
        analyser = {name: values for name, values in diagnostics.items()
                    if name.startswith('analyser: ')}
        simulated = float(diagnostics.get('simulator: rig', {}).get('sim_time', math.nan))
    finally:
        codes = processes.stop_all()
        monitor.close()
    print('processes stopped: ' + ', '.join(f'{n} ({c})' for n, c in codes.items()), flush=True)
    bag = audit(output / "bag", RIG_DATA_TOPICS)
    warm, cycle = started + args.warmup, len(AMPLITUDES) * args.step_seconds   # wall s at 1x
    growth = {n: u.growth(warm, cycle) for n, u in usage.items()}
    for name, u in usage.items():
        cpu = statistics.mean(u.cpu_percent) if u.cpu_percent else math.nan
        print(f'{name}: RSS {u.rss_mb[0]:.1f} -> {u.rss_mb[-1]:.1f} MB (max {max(u.rss_mb):.1f}), '
              f'growth after warm-up {growth[name]:.2f} MB, CPU mean {cpu:.1f} % of one core')
    for topic, row in bag.items():
        print(f'bag {topic}: {row}')
    for name, values in sorted(analyser.items()):
        print(f'{name}: {json.dumps(values)}')
    lost = sum(row['missing'] + row['out_of_order'] for row in bag.values())
    dropped = sum(int(v.get('dropped', 0)) for v in analyser.values())
    skipped = int(analyser.get('analyser: classification', {}).get('verdicts_skipped', -1))
    summary = {'soak_lost': lost, 'rss_growth_mb_max': round(max(growth.values()), 2),
               'rtf_median': round(statistics.median(rtf), 3) if rtf else math.nan,
               'analyser_dropped': dropped, 'verdicts_skipped': skipped,
               'simulated_s': round(simulated, 3),
               'load_before': round(load_before, 2), 'load_after': round(machine_load(), 2)}
    (output / 'soak.json').write_text(json.dumps({
        'summary': summary, 'growth_mb': growth, 'bag': bag, 'analyser': analyser,
        'usage': {n: {'rss_mb': u.rss_mb, 'cpu_percent': u.cpu_percent}
                  for n, u in usage.items()}}, indent=1))
    print(' '.join(f'{k}={v}' for k, v in summary.items()), flush=True)
    return 0 if all(c == 0 for c in codes.values()) else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='python benchmarks/soak.py', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--minutes', type=float, default=10.0,
                        help='simulated minutes (default 10)')
    parser.add_argument('--step-seconds', type=float, default=20.0,
                        help='simulated seconds per amplitude step (default 20)')
    parser.add_argument('--warmup', type=float, default=60.0,
                        help='wall seconds before memory growth is measured (default 60)')
    parser.add_argument('--sample-period', type=float, default=5.0,
                        help='wall seconds between samples of RSS and CPU (default 5)')
    parser.add_argument('--timeout', type=float, default=300.0,
                        help='wall seconds allowed beyond the schedule (default 300)')
    parser.add_argument('--output', help='directory for the bag, logs and soak.json '
                                         '(default output/soak_<date>_<time>)')
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.warmup >= args.minutes * 60.0:
        print('soak: --warmup must be shorter than the soak', file=sys.stderr)
        return 2
    try:
        return run(args)
    except KeyboardInterrupt:
        print('soak: interrupted; processes stopped', file=sys.stderr)
        return 130
    except Exception as error:   # LaunchError, BagError, a node that died: one clear line
        print(f'soak: error: {type(error).__name__}: {error}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
