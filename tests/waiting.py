"""Waiting on something observable (a file's content, a count, a process's state) instead
of sleeping for a guessed time: the timeout is generous and only tells a hang from a wait."""

import time

TIMEOUT = 60.0   # s


def wait_until(predicate, what, timeout=TIMEOUT, period=0.05):
    """Poll predicate() until it is true; fail saying what did not happen in timeout s."""
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, f'{what}: not within {timeout:g} s'
        time.sleep(period)
