"""The simulator's next chunk, integrated in a worker thread while the node publishes this one.

Plain Python (no rclpy). Both kernels release the GIL, so a chunk integrated on a copy of
the rig runs beside the executor building, serialising and delivering the chunk before
it. At the next tick the chunk from ahead is used only if everything it depends on is
what it was integrated with: the same rig (a parameter change rebuilds it), the same
state and step (a reset, a failure), the same T_a (a command, the dead-man ramp), the
same number of steps (real_time_factor, chunk_period, catch-up after a late tick) and
decimation. Otherwise it is discarded and the chunk is integrated there and then, as
without it. The kernels being deterministic, a chunk taken from ahead is bit for bit the
one integrated in place: commands still apply at the next chunk boundary, and sequence
numbers and content do not change.

At most one chunk is ever ahead or being integrated (no new one starts while a discarded
one still runs); taken and discarded chunks are counted. The worker touches no ROS entity:
at exit the interpreter waits for it, one chunk's kernel time at most.
"""

from concurrent.futures import ThreadPoolExecutor
import sys
import time

# s a thread waiting for the GIL waits before it asks the holder to drop it. The worker
# needs the GIL briefly to start the kernel; at Python's default (5 ms) it waited while
# the executor built and published the chunk before, and the two barely overlapped.
SWITCH_INTERVAL = 0.0005


class ChunkAhead:
    def __init__(self):
        sys.setswitchinterval(SWITCH_INTERVAL)
        self.worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix='chunk_ahead')
        self.pending = None    # (inputs, the rig copy, future of its chunk)
        self.running = None    # future of the last chunk started, taken or not
        self.taken = self.discarded = 0
        self.seconds = 0.0     # wall s the last chunk took in the worker before it was waited for

    @staticmethod
    def inputs(rig, n_steps, decimation):
        return rig, rig.fingerprint(), rig.amplitude, n_steps, decimation

    def advance(self, rig, n_steps, decimation):
        """rig.advance(n_steps, decimation); from ahead if integrated with these inputs."""
        pending, self.pending = self.pending, None
        if pending is not None:
            inputs, ahead, future = pending
            if inputs[0] is rig and inputs[1:] == self.inputs(rig, n_steps, decimation)[1:]:
                waited = time.monotonic()
                chunk, seconds = future.result()
                self.seconds = max(0.0, seconds - (time.monotonic() - waited))
                rig.take_state(ahead)
                self.taken += 1
                return chunk
            self.discarded += 1
        self.seconds = 0.0
        return rig.advance(n_steps, decimation)

    def start(self, rig, n_steps, decimation):
        """Integrate the chunk that would follow, on a copy of the rig (unless one still runs)."""
        if self.pending is not None or (self.running is not None and not self.running.done()):
            return
        ahead = rig.copy()
        self.running = self.worker.submit(_timed, ahead.advance, n_steps, decimation)
        self.pending = (self.inputs(rig, n_steps, decimation), ahead, self.running)


def _timed(function, *args):
    start = time.monotonic()
    return function(*args), time.monotonic() - start
