"""lapping-bag: look at and repair the rosbag2 (MCAP) bags the recorder writes. No ROS needed."""

import argparse
import sys

from lapping_sim.bag.errors import BagError
from lapping_sim.bag.reader import info_text
from lapping_sim.bag.recover import recover
from lapping_sim.cli.command import run_command


def cmd_info(args):
    print(info_text(args.bag))
    return 0


def cmd_recover(args):
    recover(args.bag, log=lambda line: print(line, flush=True))
    return 0


def build_parser():
    parser = argparse.ArgumentParser(
        prog='lapping-bag',
        description='Inspect and recover rosbag2 bags (a directory with metadata.yaml and '
                    '<name>_N.mcap files) written by `ros2 run lapping_sim recorder`.')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')

    p = sub.add_parser('info', help='summary of a bag, like `ros2 bag info`',
                       description='Print duration, start and end, message counts per topic and '
                                   'types from metadata.yaml, one line per file, and a warning '
                                   'when a file has no summary (recorder killed).')
    p.add_argument('bag', metavar='BAG', help='bag directory')
    p.set_defaults(func=cmd_info)

    p = sub.add_parser('recover', help='rebuild summary, index and metadata.yaml of a bag '
                                       'whose recorder died',
                       description='Keep each MCAP file that has a summary; rewrite each one '
                                   'that does not from its complete records (every complete '
                                   'chunk kept, the torn tail dropped), then rewrite '
                                   'metadata.yaml from the files. Safe to run on a clean bag '
                                   '(only metadata.yaml is rewritten).')
    p.add_argument('bag', metavar='BAG', help='bag directory')
    p.set_defaults(func=cmd_recover)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    return run_command(f'lapping-bag {args.command}', lambda: args.func(args), (BagError,),
                       code=1, interrupted='')


if __name__ == '__main__':
    sys.exit(main())
