"""Wall-clock pacing of the simulator: amplitude commands with a dead-man ramp, timer bookkeeping.

Plain Python (no rclpy): the node passes its logger and the steady clock's readings in.
"""

import math
import time

MAX_CATCH_UP = 10  # chunk periods one chunk may integrate after the timer missed some


class Amplitude:
    """T_a for the next chunk: commands checked, clamped and counted; dead-man ramp to 0.

    A command costs a comparison and a count: bad ones are summarised by report(), once per
    diagnostics period, not logged one by one (a log call per message is what a flood of
    them must not cost)."""

    def __init__(self, logger, value):
        self.logger, self.counts = logger, dict(commands_rejected=0, commands_clamped=0)
        self.last_bad, self.reported = None, dict(self.counts)
        self.set(value)

    def set(self, value):
        self.value, self.ramp_from, self.last = value, None, time.monotonic()

    def command(self, value, limit):
        if not (math.isfinite(value) and value >= 0.0):
            self.counts['commands_rejected'] += 1
            self.last_bad = value
            return
        if value > limit:
            self.counts['commands_clamped'] += 1
            self.last_bad = value
        self.set(min(value, limit))

    def report(self, limit):
        """One warning for the bad commands since the last report, if any."""
        new = {k: v - self.reported[k] for k, v in self.counts.items()}
        if any(new.values()):
            self.logger.warning(f'amplitude commands: {new["commands_rejected"]} rejected (not '
                                f'finite and >= 0), {new["commands_clamped"]} clamped to '
                                f'max_amplitude = {limit:g} N m; last bad value {self.last_bad!r}')
            self.reported = dict(self.counts)

    def watchdog(self, now, elapsed, timeout, ramp_time):
        """With no valid command for timeout s (steady clock), ramp to 0 over ramp_time s."""
        if timeout > 0 and now - self.last > timeout and self.value > 0:
            if self.ramp_from is None:
                self.ramp_from = self.value
                self.logger.warning(f'no amplitude command for {timeout:g} s: ramping T_a to 0')
            drop = self.ramp_from * elapsed / ramp_time if ramp_time > 0 else math.inf
            self.value = max(0.0, self.value - drop)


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

