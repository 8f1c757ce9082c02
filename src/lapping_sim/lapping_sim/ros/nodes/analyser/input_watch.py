"""The analyser's inputs, without rclpy: per topic received, dropped, restarts and silence,
their /diagnostics rows, and the verdict that replaces the latched one when they go silent.
Drops are counted per publisher from the middleware's publication numbers (bag.stats), so a
restarted simulator's chunks that never arrived are dropped too."""

from __future__ import annotations

from typing import Any

from lapping_sim.analysis.classify import Verdict
from lapping_sim.analysis.stream import empty_verdict
from lapping_sim.bag.stats import OK, WARN, TopicCounter, publication_sequence, publisher_key


class InputWatch:
    """Per input topic: received, dropped (gaps in the publication numbers, per publisher),
    restarts and silence. The first publisher heard on a topic predates the analyser."""

    def __init__(self, topics: list[str], stale_timeout: float, now: float) -> None:
        self.counters = {t: TopicCounter(since=now) for t in topics}
        self.stale_timeout = stale_timeout

    def update(self, topic: str, info: Any, now: float) -> None:
        """One message of topic, with its rclpy MessageInfo."""
        self.counters[topic].update(publication_sequence(info), now, publisher_key(info))

    def stale(self, now: float) -> dict[str, float]:
        """{topic: s silent} of the topics silent for longer than stale_timeout."""
        if not self.stale_timeout > 0:
            return {}
        silent = {t: c.silent_for(now) for t, c in self.counters.items()}
        return {t: s for t, s in silent.items() if s > self.stale_timeout}

    def rows(self, node: str, now: float, late: dict[str, int]) -> list[tuple]:
        """(name, level, message, values) per topic; late: {topic: late chunks}."""
        stale, rows = self.stale(now), []
        for topic, c in self.counters.items():
            values = {'received': c.received, 'dropped': c.missed, 'late': late.get(topic, 0),
                      'restarts': c.restarts, 'silent_s': f'{c.silent_for(now):.1f}'}
            if c.last is not None:
                values['last_sequence'] = c.last
            level = WARN if (c.missed or topic in stale) else OK
            text = (f'stale: silent for {stale[topic]:.1f} s (limit {self.stale_timeout:g} s)'
                    if topic in stale else 'waiting for data' if not c.received else
                    f'{c.received} received, {c.missed} dropped, {values["late"]} late')
            rows.append((f'{node}: {topic}', level, text, values))
        return rows


def stale_verdict(stale: dict[str, float], timeout: float) -> Verdict:
    """The insufficient-data verdict that replaces a latched one when the input stops;
    no window, so no stamp (time 0) and no amplitude."""
    silent = ', '.join(f'{t} for {s:.1f} s' for t, s in sorted(stale.items()))
    return empty_verdict(f'stale: no data on {silent} (limit {timeout:g} s)', [])
