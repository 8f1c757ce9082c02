"""The simulator's Fast DDS profile (fastdds_simulator.xml): a shared-memory segment its
chunks fit in. Plain Python (no rclpy): it only sets an environment variable, which Fast
DDS reads when rclpy.init creates the process's participant."""

from collections.abc import Mapping, MutableMapping
import os
from pathlib import Path

PROFILE = Path(__file__).with_name('fastdds_simulator.xml')
SEGMENT_BYTES = 32 * 1024 * 1024   # as the profile sets it
# A user's own Fast DDS configuration, which the profile must not replace.
USER_SETTINGS = ('FASTDDS_DEFAULT_PROFILES_FILE', 'FASTRTPS_DEFAULT_PROFILES_FILE',
                 'FASTDDS_BUILTIN_TRANSPORTS')
FAST_DDS_RMWS = ('rmw_fastrtps_cpp', 'rmw_fastrtps_dynamic_cpp')


def _rmw(environ: Mapping[str, str]) -> str:
    return environ.get('RMW_IMPLEMENTATION') or FAST_DDS_RMWS[0]   # Kilted's default


def use_simulator_profile(environ: MutableMapping[str, str] = os.environ) -> None:
    """Point Fast DDS at the simulator's profile, unless the environment chooses a Fast DDS
    configuration of its own or another RMW."""
    if _rmw(environ) in FAST_DDS_RMWS and not any(environ.get(n) for n in USER_SETTINGS):
        environ['FASTDDS_DEFAULT_PROFILES_FILE'] = str(PROFILE)


def transports_in_use(environ: Mapping[str, str] = os.environ) -> str:
    """What configures this process's middleware transports, in words (for its log)."""
    if _rmw(environ) not in FAST_DDS_RMWS:
        return f'RMW {_rmw(environ)}: its own transports (the Fast DDS profile does not apply)'
    if environ.get('FASTDDS_DEFAULT_PROFILES_FILE') == str(PROFILE):
        return (f'Fast DDS profile {PROFILE}: a {SEGMENT_BYTES // 2 ** 20} MiB shared-memory '
                f'segment, so that large chunks stay in shared memory')
    named = [f'{n}={environ[n]}' for n in USER_SETTINGS if environ.get(n)]
    return 'Fast DDS configured by ' + (', '.join(named) if named else "its defaults")
