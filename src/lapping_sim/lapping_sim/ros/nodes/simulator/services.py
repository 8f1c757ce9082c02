"""The simulator's services: pause, resume, reset, and step without blocking the node.

/lapping/step takes a bounded request (MAX_STEP_CHUNKS) and works it off in slices. Its
callback is a coroutine in its own callback group: it does a first slice at
once (a small request is answered in the same callback), then waits on a future that the
node's timer completes, one slice of at most STEP_SLICE s per tick. Between slices the
executor serves /clock, /diagnostics, parameters and the other services, and a signal
stops the node within a slice.
"""

import time

from lapping_msgs.srv import Step
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.task import Future
from std_srvs.srv import Trigger

from lapping_sim.core.trial import trial_failure
from lapping_sim.ros import topics
from lapping_sim.ros.messages import to_time
from lapping_sim.ros.node_parameters import MAX_CHUNK_STEPS, MAX_STEP_CHUNKS

STEP_SLICE = 0.05   # s of work per callback while a step request is worked off


class RigServices:
    def __init__(self, node):
        self.node, self.owed, self.future = node, 0, None
        for name, paused in ((topics.PAUSE_SERVICE, True), (topics.RESUME_SERVICE, False)):
            node.create_service(Trigger, name,
                                lambda _, response, p=paused: self.on_pause_or_resume(p, response))
        node.create_service(Trigger, topics.RESET_SERVICE, self.on_reset)
        # its own group: while a step request waits between slices, the timer must run
        node.create_service(Step, topics.STEP_SERVICE, self.on_step,
                            callback_group=MutuallyExclusiveCallbackGroup())

    def on_pause_or_resume(self, paused, response):
        node = self.node
        node.paused, response.success = paused, True
        response.message = (f'paused at t = {node.rig.time:.9f} s' if paused else
                            'lockstep: only step advances' if node.p['lockstep'] else 'ok')
        return response

    def on_reset(self, request, response):
        """t = 0, static equilibrium, start-up T_a; after a failure only if the rig can run."""
        node = self.node
        again = trial_failure(node.rig.params, node.initial_amplitude, node.failed_at,
                              MAX_CHUNK_STEPS) if node.failure else None
        if again is not None:
            response.message = (f'reset refused: with these parameters the rig fails again by '
                                f't = {again.time:.9g} s (status {again.status}); change a '
                                'parameter first')
        else:
            node.rig.reset()
            node.failure, node.carry = '', 0.0
            node.amplitude.set(node.initial_amplitude)
            node.pace.restart()
            node.p.publish_value('ultrasonic_amplitude', node.amplitude.value)
            node.publish_clock()
            response.message = f'reset: t = 0, T_a = {node.amplitude.value:g} N m'
        response.success = again is None
        return response

    def refusal(self, chunks):
        node = self.node
        if chunks > MAX_STEP_CHUNKS:
            return (f'chunks = {chunks}: at most {MAX_STEP_CHUNKS} per request (-1 arrives as '
                    '4294967295)')
        if node.failure:
            return f'{node.failure}: reset first'
        return '' if node.paused or node.p['lockstep'] else 'step needs pause or lockstep'

    async def on_step(self, request, response):
        reason = self.refusal(request.chunks)
        if not reason and request.chunks:
            self.owed, self.future = request.chunks, Future()
            future = self.future
            self.work_off(self.node.allowed())
            reason = await future
        node = self.node
        response.success, response.message = not reason, reason or 'ok'
        response.sim_time, response.sequence = to_time(node.rig.time), node.sequence
        node.publish_clock()
        return response

    def work_off(self, allowed):
        """One slice; allowed is the start gate's answer (1: only the first chunk for now)."""
        if self.future is None:
            return
        end = time.monotonic() + STEP_SLICE
        while self.owed and allowed != 0 and not self.node.failure and time.monotonic() < end:
            self.node.advance_chunk()
            self.owed -= 1
            allowed = None if allowed is None else 0
        if self.node.failure or not self.owed:
            future, self.future, self.owed = self.future, None, 0
            future.set_result(self.node.failure and f'{self.node.failure}: reset first')
