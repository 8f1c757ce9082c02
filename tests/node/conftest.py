"""Fixtures of the simulator node tests (the helpers live in node_harness.py)."""

import pytest

from node_harness import Ros, Simulator


@pytest.fixture(scope='module')
def ros(request):
    helper = Ros('test_' + request.module.__name__.split('.')[-1])
    yield helper
    helper.close()


@pytest.fixture(scope='module')
def start_simulator(tmp_path_factory):
    """Factory: start_simulator(*ros_args, namespace=None); all are stopped at module end."""
    started = []

    def start(*ros_args, namespace=None):
        log = tmp_path_factory.mktemp('simulator') / 'simulator.log'
        sim = Simulator(log, *ros_args, namespace=namespace)
        started.append(sim)
        return sim

    try:
        yield start
    finally:
        # every simulator stopped before any exit status is judged
        codes = [sim.stop() for sim in started]
    for sim, code in zip(started, codes):
        assert code == 0, f'simulator exited with {code}:\n{sim.output()[-3000:]}'
