"""The controller node's parameters, as data (the node makes lapping_sim.ros.parameters specs
of them): name, default, description, unit, enforced range, read-only. The search settings
are read once, at start (read-only); the node re-reads the others as it runs."""

from lapping_sim.control.search import SETTING_HELP, SearchSettings

MAX_STEP_CHUNKS = 10_000   # the simulator's bound on one lapping/step request

NODE_PARAMETERS = (
    dict(name='lockstep', default=True, read_only=True,
         description='drive the simulator through lapping/step (deterministic); false: '
                     'command lapping/ultrasonic_amplitude and wait on the running rig'),
    dict(name='exit_when_settled', default=True,
         description='exit once settled: status 0 if the motion there is periodic with '
                     'impacts, else 1'),
    dict(name='simulator_node', default='/simulator', read_only=True,
         description='node whose ultrasonic_amplitude parameter is set (lockstep)'),
    dict(name='refresh_period', default=0.5, unit='s', low=0.0, high=60.0, low_open=True,
         read_only=True, description="the analyser's refresh_period, in simulated time"),
    dict(name='max_chunks_per_step', default=50, unit='chunks', low=1, high=MAX_STEP_CHUNKS,
         description='largest batch of one lapping/step call'),
    dict(name='start_delay', default=5.0, unit='s', low=0.0, high=600.0,
         description='wall time everything must have been up before the first step: the '
                     'graph shows the analyser before the simulator may have matched it, and '
                     'Fast DDS repairs a lost discovery message only on its next heartbeat '
                     '(3 s); a chunk the analyser misses stalls the loop'),
    dict(name='progress_timeout', default=30.0, unit='s', low=0.0, high=3600.0,
         description='wall time without progress (a step done, a verdict taken) after which '
                     'the controller gives up, status 1 (0: never)'),
)
_SEARCH_RANGES = {'start_amplitude': (0.0, 1e5, False), 'coarse_step': (0.0, 1e5, True),
                  'max_amplitude': (0.0, 1e5, False), 'tolerance': (0.0, 1e5, True),
                  'margin': (0.0, 1e5, False), 'max_unsettled': (1, 1000, False)}
SEARCH_PARAMETERS = tuple(
    dict(name=name, default=getattr(SearchSettings, name), read_only=True,
         description=text.replace(' [N m]', ''), unit='N m' if '[N m]' in text else '',
         low=_SEARCH_RANGES[name][0], high=_SEARCH_RANGES[name][1],
         low_open=_SEARCH_RANGES[name][2])
    for name, text in SETTING_HELP.items())
