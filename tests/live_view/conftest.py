"""The live view tests' shared fixture: Foxglove's client libraries, installed once."""

import pytest

from live_view_harness import npm_dir


@pytest.fixture(scope='module')
def npm():
    try:
        return npm_dir()
    except (RuntimeError, OSError) as error:
        pytest.fail(f'cannot install the Foxglove client libraries: {error}')
