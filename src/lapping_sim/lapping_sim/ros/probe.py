"""A node in an rclpy context of its own, spun by hand: how a script or a test watches the
rig from outside its processes (the lapping-rig monitor, the benchmarks, the tests)."""

from __future__ import annotations

from collections.abc import Callable
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor


class ProbeNode:
    """node, executor and context of one probe. domain_id None: ROS_DOMAIN_ID's. period: s
    the executor waits at most at a time, so how often spin_until looks at its predicate."""

    def __init__(self, name: str, domain_id: int | None = None, period: float = 0.05) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.period = period

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            self.executor.spin_once(timeout_sec=min(self.period, left))

    def spin_until(self, predicate: Callable[[], object], timeout: float) -> bool:
        """Spin until predicate() is true; False if timeout s passed first."""
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                return False
            self.executor.spin_once(timeout_sec=self.period)
        return True

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
