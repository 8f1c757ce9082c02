"""lapping-sim: the rig's physics offline (simulate, the default scenario, sweeps and maps)."""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

import numpy as np

from lapping_sim.cli.command import run_command
from lapping_sim.core.errors import ParameterError, PresetError
from lapping_sim.core.params import parameter_info
from lapping_sim.core.presets import DEFAULT_PRESET, load_parameter_file, load_preset, preset_names
from lapping_sim.core.rig import LappingRig
from lapping_sim.core.simulate import ProgressPrinter, simulate
from lapping_sim.studies.axes import numeric_parameters
from lapping_sim.studies.errors import StudyError

DEFAULT_SCENARIO = (0.0, 10.0, 16.5)   # N m: the paper's three regimes
DEFAULT_MAP_X = 'ultrasonic_amplitude=0:20:81'   # T_a in 0.25 N m steps
DEFAULT_MAP_Y = 'mean_torque=1:8:15'             # T_m in 0.5 N m steps


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def rig_from(args: argparse.Namespace) -> LappingRig:
    params = load_parameter_file(args.params_file) if args.params_file else load_preset(args.preset)
    changes = {}
    for item in args.set:
        key, sep, value = item.partition('=')
        if not sep:
            raise ParameterError(item, item, 'expected --set key=value')
        changes[key.strip()] = value.strip()
    return LappingRig(params.replace(**changes))


def cmd_simulate(args: argparse.Namespace) -> int:
    rig = rig_from(args)
    rig.amplitude = args.amplitude
    run = simulate(rig, args.duration, args.sample_rate, args.transient,
                   ProgressPrinter('simulate', _log))
    if args.out:
        np.savez_compressed(args.out, **run.arrays)
        _log(f'wrote {args.out}')
    if args.plot:
        from lapping_sim.cli.plots import plot_runs
        _log(f'wrote {plot_runs([run], args.plot, title=args.preset)}')
    print(run.summary())
    return 0 if run.status == 0 else 3


def cmd_demo(args: argparse.Namespace) -> int:
    runs = []
    for amplitude in args.amplitudes:
        rig = rig_from(args)
        rig.amplitude = amplitude
        runs.append(simulate(rig, args.duration, args.sample_rate, args.transient,
                             ProgressPrinter(f'T_a={amplitude:g}', _log)))
        print(runs[-1].summary(), flush=True)
    if args.plot_dir:
        from lapping_sim.cli.plots import plot_runs
        path = plot_runs(runs, Path(args.plot_dir) / 'scenario.png',
                         title=f'{args.preset}: the route to chaos as T_a rises')
        print(f'plots: {path}')
    return 0 if all(r.status == 0 for r in runs) else 3


def cmd_sweep(args: argparse.Namespace) -> int:
    from lapping_sim.cli.plots import plot_sweep
    from lapping_sim.studies.map import run_study
    from lapping_sim.studies.sweep import parse_range, sweep_points, sweep_study
    _check_scheduler(args)
    try:
        amplitudes = parse_range(args.amplitude)
    except ValueError as error:
        raise ParameterError('--amplitude', args.amplitude, str(error)) from None
    study = sweep_study(rig_from(args).params, amplitudes, args.transient, args.window)
    out = Path(args.out)
    _log(f'sweep: {len(amplitudes)} amplitudes up and down, one task per direction...')
    outcome = run_study(study, out, args.scheduler, args.workers, _log)
    points = sweep_points(outcome.rows, out)
    np.savez_compressed(out / 'sweep.npz', **{
        name: np.array([getattr(p, name) for p in points])
        for name in ('amplitude', 'direction', 'tangent_lyapunov', 'data_lyapunov', 'regime',
                     'period', 'evidence')},
        strobe_x=np.array([p.strobe_x for p in points], dtype=object))
    ordered = ([p for p in points if p.direction == 'up']
               + [p for p in points if p.direction == 'down'][::-1])
    for p in ordered:
        print(f'{p.direction:>4} T_a={p.amplitude:7.3f} N m  {p.regime_name:<18} '
              f'period {p.period:<3} contact {p.contact_name:<13} '
              f'tangent {p.tangent_lyapunov:+9.4g} 1/s '
              f'data {p.data_lyapunov:+9.4g} 1/s  ({p.evidence})')
    print(f'plot: {plot_sweep(points, out / "sweep.png", f"{args.preset}: bifurcation sweep")}')
    print(f'data: {out / "sweep.npz"}, table: {out / "points.csv"} '
          f'({outcome.computed} rows computed, {outcome.reused} reused)')
    return 0


def cmd_map(args: argparse.Namespace) -> int:
    from lapping_sim.cli.plots import plot_map
    from lapping_sim.studies.axes import parse_axis
    from lapping_sim.studies.map import (
        DIRECTIONS,
        Study,
        operating_line,
        run_study,
        write_operating_line,
    )
    _check_scheduler(args)
    params = rig_from(args).params
    study = Study(params, parse_axis(args.x, '--x'), parse_axis(args.y, '--y'),
                  DIRECTIONS[args.direction], args.settle, args.window)
    out = Path(args.out)
    _log(f'map: {len(study.x.values)} x {len(study.y.values)} points, {args.direction}, '
         f'{len(study.tasks())} rows...')
    outcome = run_study(study, out, args.scheduler, args.workers, _log)
    line = operating_line(outcome.rows, study)
    figure = plot_map(outcome.rows, study, line, out / 'map.png',
                      f'{args.params_file or args.preset}: operating map')
    for y_value, x_value in line:
        print(f'operating line: {study.y.name} = {y_value:g} -> {study.x.name} = {x_value:g}')
    print(f'operating line: {write_operating_line(out / "operating_line.csv", study, line)}')
    print(f'table: {out / "points.csv"} ({outcome.computed} rows computed, '
          f'{outcome.reused} reused)')
    print(f'plot: {figure}')
    return 0


def _check_scheduler(args: argparse.Namespace) -> None:
    """A malformed --scheduler is refused before anything is made or computed."""
    if args.scheduler is not None:
        from lapping_sim.studies.engine import check_scheduler_address
        check_scheduler_address(args.scheduler)


def _worker_count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f'{text!r}: must be an integer >= 0 (0: in this process)')
    return value


def _engine_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--scheduler', metavar='ADDRESS',
                        help='tcp://HOST:PORT of a running `dask scheduler` (default: start a '
                             'LocalCluster on 127.0.0.1 and shut it down at the end)')
    parser.add_argument('--workers', type=_worker_count, default=None, metavar='N',
                        help='worker processes of the LocalCluster (default one per core; '
                             '0: compute in this process, no cluster)')


def parameter_options(parser: argparse.ArgumentParser) -> None:
    """--preset, --params-file and --set: the rig's parameters, for rig_from()."""
    parser.add_argument('--preset', default=DEFAULT_PRESET, choices=preset_names(),
                        help=f'shipped parameter set (default {DEFAULT_PRESET})')
    parser.add_argument('--params-file', help='ROS 2 style parameter YAML instead of a preset')
    names = ', '.join(p.name for p in parameter_info())
    parser.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                        help=f'override a rig parameter (repeatable); names: {names}')


def point_options(parser: argparse.ArgumentParser) -> None:
    """--settle and --window: how a map judges each point."""
    parser.add_argument('--settle', type=float, default=0.1,
                        help='simulated seconds at each point before it is judged (default 0.1)')
    parser.add_argument('--window', type=float, default=1.7,
                        help='simulated seconds analysed where the quick evidence does not '
                             'decide (default 1.7)')


def _rig_options(parser: argparse.ArgumentParser) -> None:
    parameter_options(parser)
    parser.add_argument('--transient', type=float, default=0.1,
                        help='simulated seconds integrated and discarded first (default 0.1)')
    parser.add_argument('--sample-rate', type=float, default=1e6,
                        help='samples per simulated second kept (default 1e6; the step rate '
                             'caps it)')


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='lapping-sim', description=__doc__)
    sub = parser.add_subparsers(dest='command', required=True)
    p = sub.add_parser('simulate', help='integrate one amplitude and save arrays',
                       description='Integrate the rig at one ultrasonic amplitude; print a '
                                   'summary.')
    _rig_options(p)
    p.add_argument('--amplitude', type=float, required=True, help='T_a, N m')
    p.add_argument('--duration', type=float, required=True, help='simulated seconds kept')
    p.add_argument('--out', help='write arrays to this .npz (time, deflection, deflection_rate, '
                                 'force, x, x_dot, strobe_time, strobe_x, strobe_x_dot)')
    p.add_argument('--plot', help='write phase portrait, Poincare map and force history to this '
                                  'PNG')
    p.set_defaults(func=cmd_simulate)
    p = sub.add_parser('demo', help='the default scenario: the paper\'s three amplitudes',
                       description='Run the default scenario offline and print what was found.')
    _rig_options(p)
    p.add_argument('--amplitudes', type=float, nargs='+', default=list(DEFAULT_SCENARIO),
                   help='T_a values, N m (default 0 10 16.5)')
    p.add_argument('--duration', type=float, default=0.2,
                   help='simulated seconds kept per amplitude')
    p.add_argument('--plot-dir', help='write scenario.png here')
    p.set_defaults(func=cmd_demo)
    p = sub.add_parser('sweep', help='bifurcation sweep over T_a, classified point by point',
                       description='Sweep T_a up and down (continuing the state) on the study '
                                   'engine (Dask), classify each point by the cheapest evidence '
                                   'that decides (else the analyser\'s algorithm); write '
                                   'points.csv, sweep.png and sweep.npz. Rerunning the same '
                                   'command computes only what is missing.')
    _rig_options(p)
    p.add_argument('--amplitude', default='0:20:0.1',
                   help='start:stop:step in N m (default 0:20:0.1)')
    p.add_argument('--window', type=float, default=1.7,
                   help='simulated seconds analysed where the quick evidence does not decide')
    p.add_argument('--out', default='sweep', help='output directory (default ./sweep)')
    _engine_options(p)
    p.set_defaults(func=cmd_sweep)
    p = sub.add_parser('map', help='operating map: the regime over two rig parameters, on Dask',
                       description='The regime over any two rig parameters (--x, --y), each row a '
                                   'continuation along x carrying the state, one row per Dask '
                                   'task. Writes points.csv (appended as rows finish; a rerun '
                                   'computes only what is missing) and map.png with the operating '
                                   'line.')
    parameter_options(p)
    names = ', '.join(numeric_parameters())
    p.add_argument('--x', metavar='NAME=START:STOP:COUNT', default=DEFAULT_MAP_X,
                   help=f'x axis, along which each row continues (default {DEFAULT_MAP_X}); '
                        f'NAME one of {names}')
    p.add_argument('--y', metavar='NAME=START:STOP:COUNT', default=DEFAULT_MAP_Y,
                   help=f'y axis, one row per value (default {DEFAULT_MAP_Y})')
    p.add_argument('--direction', choices=('up', 'down', 'both'), default='up',
                   help='continue along x upward, downward or both (default up)')
    point_options(p)
    p.add_argument('--out', default='map', help='output directory (default ./map)')
    _engine_options(p)
    p.set_defaults(func=cmd_map)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return run_command('lapping-sim', lambda: args.func(args),
                       (ParameterError, PresetError, StudyError),
                       interrupted='; finished rows are kept: rerun the same command to finish')


if __name__ == '__main__':
    sys.exit(main())
