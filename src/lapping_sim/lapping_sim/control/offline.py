"""The controller's lockstep loop against the core, without middleware.

The same chunks the simulator node publishes (analysis.published: its message fields,
stamped in whole nanoseconds), the same RigStream + Analyser the analyser node runs, the
same RefreshSchedule and search as the controller node: T_a changes right after the chunk
that makes a verdict due. So this predicts, bit for bit, the probe history of a lockstep controller
run on a fresh simulator with the same rig parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lapping_sim.analysis.classify import Verdict
from lapping_sim.analysis.published import published_chunk, published_stamp, published_strobes
from lapping_sim.analysis.rig_stream import RigStream
from lapping_sim.analysis.settings import AnalysisSettings
from lapping_sim.analysis.stream import Analyser
from lapping_sim.control.loop import DONE, PROBE, ControlLoop, Settled
from lapping_sim.control.search import AmplitudeSearch, SearchSettings
from lapping_sim.core.params import RigParameters
from lapping_sim.core.presets import load_preset
from lapping_sim.core.rig import LappingRig


@dataclass
class OfflineRun:
    loop: ControlLoop
    rig: LappingRig           # as the run left it: at the settled amplitude
    verdicts: list[Verdict] = field(default_factory=list)
    chunks: int = 0
    sim_time: float = 0.0   # s

    @property
    def search(self) -> AmplitudeSearch:
        return self.loop.search


def run_offline(settings: SearchSettings = SearchSettings(), params: RigParameters | None = None,
                chunk_seconds: float = 0.01, sample_rate: float = 100_000.0,
                refresh_period: float = 0.5, max_chunks_per_step: int = 50,
                max_seconds: float = 600.0) -> OfflineRun:
    """Run the search on a fresh rig (default: the default preset) until done or max_seconds.

    Steps in the node's batches; each batch is integrated chunk by chunk and its
    messages fed to the ControlLoop as the node would receive them.
    """
    params = params or load_preset()
    rig = LappingRig(params)
    decimation, carry = rig.decimation_for(sample_rate), 0.0
    stream = RigStream(Analyser(1.0 / params.mesh_frequency,
                                AnalysisSettings(backlash=params.backlash)), refresh_period)
    run = OfflineRun(ControlLoop(AmplitudeSearch(settings), refresh_period), rig)
    loop, strobe_sequence = run.loop, 0
    action: str | None = PROBE
    while action != DONE and rig.time < max_seconds:
        rig.amplitude = loop.search.current
        for _ in range(loop.batch(max_chunks_per_step)):
            # the simulator node's chunk: whole steps, the fraction carried to the next one
            carry += 1 * 1.0 * chunk_seconds / rig.grid.step_seconds
            steps = round(carry)
            carry -= steps
            c = rig.advance(steps, decimation)
            run.chunks += 1
            chunk = published_chunk(c, run.chunks, decimation * rig.grid.step_seconds, rig.time)
            verdicts = [stream.add_samples(chunk.samples())]
            if len(c.strobe_time):
                strobe_sequence += 1
                verdicts.append(stream.add_strobes(published_strobes(
                    c, strobe_sequence, rig.derived.strobe_period)))
            for verdict in filter(None, verdicts):
                run.verdicts.append(verdict)
                loop.verdict(verdict, published_stamp(verdict.end_time))
            loop.chunk(chunk, chunk.stamp)
        action = loop.stepped(run.chunks)
        if action is None:
            raise AssertionError(f'no verdict where one is due, at t = {rig.time:.9f} s')
    run.sim_time = rig.time
    if loop.search.result is not None:
        rig.amplitude = loop.search.result   # what the node commands at the end
    return run


def report(run: OfflineRun) -> Settled:
    """What the controller node would command and report (its stdout line, bit for bit)."""
    return run.loop.report()
