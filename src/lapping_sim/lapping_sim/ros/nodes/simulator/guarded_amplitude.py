"""The simulator's commanded T_a, guarded: every command is checked (finite, >= 0), clamped
to max_amplitude and counted, and a dead-man switch ramps T_a to 0 when commands stop.

Plain Python (no rclpy): the node passes its logger and the steady clock's readings in.
"""

import math
import time


class GuardedAmplitude:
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
