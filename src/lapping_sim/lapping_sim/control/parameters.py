"""The controller node's parameters, as data (the node declares them): name, default, text."""

from .search import SETTING_HELP, SearchSettings

NODE_PARAMETERS = (
    ('lockstep', True, 'drive the simulator through lapping/step (deterministic); false: '
                       'command lapping/ultrasonic_amplitude and wait on the running rig'),
    ('exit_when_settled', True, 'exit once settled: status 0 if the motion there is periodic '
                                'with impacts, else 1'),
    ('simulator_node', '/simulator', 'node whose ultrasonic_amplitude parameter is set (lockstep)'),
    ('refresh_period', 0.5, "the analyser's refresh_period [s of simulated time]"),
    ('max_chunks_per_step', 50, 'largest batch of one lapping/step call [chunks]'),
    ('start_delay', 5.0, 'wall time everything must have been up before the first step [s]: '
                         'the graph shows the analyser before the simulator may have matched '
                         'it, and Fast DDS repairs a lost discovery message only on its next '
                         'heartbeat (3 s); a chunk the analyser misses stalls the loop'),
    ('progress_timeout', 30.0, 'wall time without progress (a step done, a verdict taken) '
                               'after which the controller gives up, status 1 (0: never) [s]'),
)
SEARCH_PARAMETERS = tuple((name, getattr(SearchSettings, name), text)
                          for name, text in SETTING_HELP.items())


def help_text() -> str:
    return '\n\nParameters (name, default, description):\n' + '\n'.join(
        f'  {n:20} {d!s:11} {t}' for n, d, t in NODE_PARAMETERS + SEARCH_PARAMETERS)
