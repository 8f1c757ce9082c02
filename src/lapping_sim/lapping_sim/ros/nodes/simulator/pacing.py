"""Wall-clock pacing of the simulator: missed timer periods, catch-up, achieved real-time factor.

Plain Python (no rclpy): the node passes the steady clock's readings in.
"""

import math
import time

MAX_CATCH_UP = 10  # chunk periods one chunk may integrate after the timer missed some


class Pace:
    """Wall-clock bookkeeping of the timer: missed periods, achieved real-time factor."""

    def __init__(self):
        self.sim = self.wall = 0.0   # simulated and wall seconds of timer-driven running
        self.window, self.overruns = (0.0, 0.0), 0
        self.restart()

    def restart(self):
        self.last, self.running, self.owed, self.busy = time.monotonic(), False, 0.0, 0.0

    def periods(self, now, period):
        """Chunk periods this tick stands for: rcl skips the periods a late timer missed, so
        wall time owed to the simulation is carried (capped at MAX_CATCH_UP periods)."""
        elapsed = (now - self.last) / period
        self.overruns += max(0, round(elapsed) - 1)
        if not self.running:
            self.owed = 0.0
            return 1
        self.owed = min(self.owed + elapsed, MAX_CATCH_UP)
        # a chunk that took longer than a period leaves no headroom: catch up later, if ever
        periods = 1 if self.busy > period else max(1, round(self.owed))
        self.owed -= periods
        return periods

    def ran(self, now, running, sim_seconds, ahead=0.0):
        """Record a tick that started at now (steady clock); ahead: wall s its chunk took in
        another thread before the tick (integrated ahead). Both count as the chunk's cost:
        a catch-up chunk is integrated in the tick, and then no thread runs beside it."""
        if running:
            self.sim += sim_seconds
            self.wall += (now - self.last) if self.running else 0.0
        self.running, self.last = running, now
        self.busy = time.monotonic() - now + ahead

    def rates(self):
        """(wall s of the window, real-time factor over the window, over the whole run)."""
        sim, wall = self.sim - self.window[0], self.wall - self.window[1]
        self.window = (self.sim, self.wall)
        return (wall, sim / wall if wall > 0 else math.nan,
                self.sim / self.wall if self.wall > 0 else math.nan)

