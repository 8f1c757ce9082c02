"""The node of the scripts that run the whole rig (lapping-rig, the soak): it prints the
verdicts as they come, keeps the latest /diagnostics of every node, and at the end of a
run stops the source first, so that the bag and the analyser end where the simulator did.

Stopping every process at once cuts the bag wherever the recorder happened to be: on a
loaded machine that was seconds of simulated time before the end of the schedule. So
`finish` pauses the simulator (its /lapping/pause service), then waits until the recorder
and the analyser report, on /diagnostics, the simulator's last chunk and the analyser has
classified (or counted as skipped) every window it was given.
"""

from __future__ import annotations

from collections.abc import Callable
import time

from diagnostic_msgs.msg import DiagnosticArray
from lapping_msgs.msg import RegimeClassification
from std_srvs.srv import Trigger

from lapping_sim.analysis.contact import CONTACT_NAMES
from lapping_sim.analysis.published import stamp_seconds
from lapping_sim.errors import LappingError
from lapping_sim.ros import topics
from lapping_sim.ros.probe import ProbeNode
from lapping_sim.ros.topics import absolute

# numbered by the simulator's sequence
CHUNK_TOPICS = (absolute(topics.FORCE_TOPIC), absolute(topics.DEFLECTION_TOPIC))
PAUSE = absolute(topics.PAUSE_SERVICE)
CONSUMER_NODES = ('recorder', 'analyser')
CATCH_UP_TIMEOUT = 120.0   # wall s the recorder and the analyser get to take the last chunks


class FinishError(LappingError, RuntimeError):
    """The simulator could not be paused, or a consumer did not catch up in time."""


class Monitor(ProbeNode):
    """The probe node 'lapping_rig' (on ROS_DOMAIN_ID's domain)."""

    def __init__(self, print_verdicts: bool = True) -> None:
        super().__init__('lapping_rig', period=0.02)
        self.print_verdicts = print_verdicts
        self.verdicts: list[RegimeClassification] = []
        self.diagnostics: dict[str, dict[str, str]] = {}   # status name -> its latest values
        self.node.create_subscription(RegimeClassification, absolute(topics.REGIME_TOPIC),
                                      self.on_verdict, topics.REGIME_QOS)
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS_TOPIC,
                                      self.on_diagnostics, topics.DIAGNOSTICS_QOS)
        self.pause_client = self.node.create_client(Trigger, PAUSE)

    def on_verdict(self, v: RegimeClassification) -> None:
        self.verdicts.append(v)
        if not self.print_verdicts:
            return
        t = stamp_seconds(v.header)
        print(f'  t = {t:6.2f} s  T_a = {v.ultrasonic_amplitude:5.2f} N m  {v.regime_name:<18} '
              f'period {v.period:<2} contact {CONTACT_NAMES.get(v.contact_type, "?"):<12} '
              f'confidence {v.confidence:.2f}', flush=True)

    def on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            self.diagnostics[status.name] = {kv.key: kv.value for kv in status.values}

    def behind(self, last: int) -> dict[str, int]:
        """{'<consumer>: <topic>': chunks not yet reported} for chunks 1..last, and the
        analyser's windows neither classified nor counted as skipped, under 'analyser: windows'."""
        lag = {}
        for consumer in CONSUMER_NODES:
            for topic in CHUNK_TOPICS:
                values = self.diagnostics.get(f'{consumer}: {topic}', {})
                lag[f'{consumer}: {topic}'] = last - int(values.get('last_sequence', 0))
        c = self.diagnostics.get('analyser: classification', {})
        lag['analyser: windows'] = int(c.get('verdicts_due', 0)) - int(
            c.get('verdicts_published', 0)) - int(c.get('verdicts_skipped', 0))
        return {name: n for name, n in lag.items() if n > 0}

    def finish(self, timeout: float = CATCH_UP_TIMEOUT,
               poll: Callable[[], None] = lambda: None) -> str:
        """Pause the simulator, then wait (at most timeout s, calling poll) until the
        recorder and the analyser have its last chunk; returns what was reached."""
        if not self.pause_client.wait_for_service(timeout_sec=5.0):
            raise FinishError(f'the simulator offers no {PAUSE}')
        future = self.pause_client.call_async(Trigger.Request())
        end = time.monotonic() + timeout
        while not future.done():
            if time.monotonic() > end:
                raise FinishError(f'the simulator did not answer {PAUSE}')
            self.executor.spin_once(timeout_sec=0.05)
        paused = future.result().message
        # the first report sent after the pause took effect carries the last sequence
        self.diagnostics.pop('simulator: rig', None)
        while self.diagnostics.get('simulator: rig', {}).get('paused') != 'True':
            if time.monotonic() > end:
                raise FinishError('no /diagnostics from the paused simulator')
            self.spin_for(0.1)
        last = int(self.diagnostics['simulator: rig']['sequence'])
        reported = time.monotonic() + 5.0
        while lag := self.behind(last):
            now = time.monotonic()
            if now > end:
                raise FinishError(f'not caught up after {timeout:g} s: ' + ', '.join(
                    f'{name} {n} behind' for name, n in sorted(lag.items())))
            if now > reported:
                reported = now + 5.0
                print(f'  waiting for {", ".join(f"{k} ({n} behind)" for k, n in lag.items())}',
                      flush=True)
            poll()
            self.spin_for(0.1)
        self.spin_for(0.3)   # the last verdict reaches the recorder
        return f'simulator {paused} (chunk {last}); recorder and analyser have every chunk'
