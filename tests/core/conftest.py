"""Fixtures for the physics-core tests (no ROS needed)."""

import pytest

from lapping_sim.core.presets import load_preset


@pytest.fixture(scope='session')
def regimes():
    return load_preset('paper-regimes')


@pytest.fixture(scope='session')
def table():
    return load_preset('paper-table')
