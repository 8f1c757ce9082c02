"""lapping-rig: the whole rig, one command. Simulator, analyser, recorder and scenario player
(or the example controller) run as separate processes; each regime the analyser publishes is
printed as it comes; at the end the simulator is paused, the recorder and the analyser take
its last chunk, every process is stopped, and the bag is analysed offline and the table and
plots written.
"""

from __future__ import annotations

import argparse
from datetime import datetime
import json
from pathlib import Path
import signal
import sys
import time

from lapping_sim.analysis.settings import REFRESH_PERIOD
from lapping_sim.bag.errors import BagError
from lapping_sim.cli import analyse as offline
from lapping_sim.cli.command import run_command
from lapping_sim.cli.processes import LaunchError, ProcessGroup
from lapping_sim.control.scenario import DEFAULT_SCENARIO, ScenarioError, load_schedule, schedule_of
from lapping_sim.core.presets import DEFAULT_PRESET, preset_names
from lapping_sim.ros.rig_monitor import FinishError, Monitor

# Data topics each need this many subscriptions (analyser, recorder) before the simulator
# integrates: its own start gate (simulator parameter wait_for_subscribers), as under ros2 launch.
CONSUMERS = 2


def run(args: argparse.Namespace) -> int:
    schedule = (schedule_of(args.amplitudes, args.step_duration or 3.0) if args.amplitudes else
                load_schedule(args.schedule))
    if args.step_duration and not args.amplitudes:
        schedule = schedule.with_durations(args.step_duration)
    output = Path(args.output or Path('output') / datetime.now().strftime('rig_%Y%m%d_%H%M%S'))
    output.mkdir(parents=True, exist_ok=True)
    bag = output / 'bag'
    processes = ProcessGroup(output / 'logs')
    monitor = Monitor()
    started = time.monotonic()
    try:
        first = schedule.steps[0].amplitude if not args.controller else 0.0
        processes.start('simulator', 'simulator', '-p', f'preset:={args.preset}',
                        '-p', f'lockstep:={str(bool(args.controller)).lower()}',
                        '-p', f'real_time_factor:={float(args.real_time_factor)}',
                        '-p', f'ultrasonic_amplitude:={float(first)}',
                        '-p', f'wait_for_subscribers:={CONSUMERS}')
        processes.start('analyser', 'analyser', '-p', f'preset:={args.preset}')
        processes.start('recorder', 'recorder', '-p', f'output:={bag}')

        def watch() -> None:   # any node exiting with an error ends the run
            monitor.spin_for(0.1)
            if processes.failed():
                raise LaunchError(f'{", ".join(processes.failed())} exited with an error '
                                  f'(logs in {processes.log_dir})')
        if args.controller:
            print(f'{args.preset}: controller in the loop (lockstep)', flush=True)
            processes.start('controller', 'controller')
            finished = processes.wait('controller', args.timeout, watch)
            settled = [line for line in processes.log('controller').splitlines()
                       if 'settled amplitude=' in line]
            print(settled[-1] if settled else 'controller did not settle', flush=True)
        else:
            print(f'{args.preset}: T_a schedule ' + ', '.join(
                f'{s.amplitude:g} N m for {s.duration:g} s' for s in schedule.steps)
                + f' at {args.real_time_factor:g}x real time', flush=True)
            schedule_file = output / 'schedule.yaml'
            schedule_file.write_text(json.dumps({'steps': [vars(s) for s in schedule.steps]}))
            processes.start('scenario_player', 'scenario_player',
                            '-p', f'schedule:={schedule_file}')
            finished = processes.wait('scenario_player', schedule.duration / args.real_time_factor
                                      + args.timeout, watch)
        if finished:   # the source stops first: the bag and the analyser end where it did
            try:
                print(monitor.finish(poll=watch), flush=True)
            except FinishError as error:   # the bag holds what came; the run is not clean
                print(f'lapping-rig: {error}', file=sys.stderr, flush=True)
                finished = False
    finally:
        codes = processes.stop_all()
        monitor.close()
    print('processes stopped: ' + ', '.join(f'{n} ({c})' for n, c in codes.items()), flush=True)
    report = offline.analyse_bag(str(bag), args.preset, REFRESH_PERIOD, output / 'plots')
    print('\noffline analysis of the bag (lapping-analyse):')
    offline.print_table(report.table)
    (output / 'analysis.json').write_text(json.dumps(offline.json_safe(
        {'bag': str(bag), 'segments': report.table,
         'live_regimes': [v.regime_name for v in monitor.verdicts]}),
        indent=1))
    plots = report.plots
    print(f'\nbag: {bag}\nanalysis: {output / "analysis.json"}\nplots: {output / "plots"} '
          f'({len(plots)} PNG)\nwall time {time.monotonic() - started:.1f} s')
    failed = [name for name, code in codes.items() if code != 0]
    if failed:
        print(f'lapping-rig: not clean: {", ".join(failed)} (logs in {processes.log_dir})',
              file=sys.stderr)
    return 0 if finished and not failed else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='lapping-rig', description=__doc__)
    parser.add_argument('--preset', default=DEFAULT_PRESET, choices=preset_names())
    parser.add_argument('--schedule', default=str(DEFAULT_SCENARIO),
                        help='amplitude schedule YAML (steps of {amplitude: N m, duration: s})')
    parser.add_argument('--amplitudes', type=float, nargs='+',
                        help='T_a values in N m instead of a schedule file')
    parser.add_argument('--step-duration', type=float, default=0.0,
                        help='simulated seconds per step, overriding the schedule (default 3 s)')
    parser.add_argument('--real-time-factor', type=float, default=1.0)
    parser.add_argument('--output', help='directory for the bag, analysis.json, plots/ and logs/ '
                                         '(default output/rig_<date>_<time>)')
    parser.add_argument('--controller', action='store_true',
                        help='run the example controller in the loop instead of the schedule')
    parser.add_argument('--timeout', type=float, default=600.0,
                        help='wall seconds allowed beyond the schedule (or for the controller)')
    return parser


def _interrupt(signum, frame):
    raise KeyboardInterrupt   # so that the finally blocks stop every process


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)
    return run_command('lapping-rig', lambda: run(args), (LaunchError, ScenarioError, BagError),
                       interrupted='; processes stopped')


if __name__ == '__main__':
    sys.exit(main())
