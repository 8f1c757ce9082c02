"""Harness of the simulator node tests: the node runs as `ros2 run` would start it, in its
own process; the tests talk to it over real DDS (loopback) from this process.

Each test session uses its own ROS domain (ROS_DOMAIN_ID, for the node and for the
test's rclpy context) so that other ROS processes on the machine cannot interfere.
"""

import os
import signal
import time

from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from lapping_sim.ros.topics import COMMAND_QOS, DATA_QOS
from ros_run import DISCOVERY_TIMEOUT, Probe, domain_for, start_node, stop_process

DOMAIN_ID = int(os.environ.get('LAPPING_TEST_DOMAIN_ID', 0)) or domain_for('node')


class NodeProcess:
    """A lapping_sim executable in a subprocess, its output in a log file."""

    def __init__(self, executable, log_path, *ros_args, namespace=None, node_name=None):
        if namespace:
            ros_args += ('-r', f'__ns:={namespace}')
        self.namespace = namespace or ''
        self.node_name = f'{self.namespace}/{node_name or executable}'
        self.log_path = log_path
        self._log = open(log_path, 'w')
        self.proc = start_node(executable, self._log, *ros_args, domain_id=DOMAIN_ID)

    def alive(self):
        return self.proc.poll() is None

    def output(self):
        with open(self.log_path) as f:
            return f.read()

    def stop(self, sig=signal.SIGINT):
        code = stop_process(self.proc, sig)
        self._log.close()
        return code


class Simulator(NodeProcess):
    def __init__(self, log_path, *ros_args, namespace=None):
        super().__init__('simulator', log_path, *ros_args, namespace=namespace)


class Ros(Probe):
    """A test-side node on DOMAIN_ID with the simulator tests' helpers."""

    def __init__(self, name):
        super().__init__(name, DOMAIN_ID)
        self._param_clients = {}
        self._subscriptions = {}

    def collect(self, msg_type, topic, profile=DATA_QOS):
        """Subscribe; return the list that receives (wall time, message) pairs."""
        received = []
        self._subscriptions[id(received)] = self.node.create_subscription(
            msg_type, topic, lambda m: received.append((time.monotonic(), m)), profile)
        return received

    def publisher(self, msg_type, topic, profile=COMMAND_QOS):
        pub = self.node.create_publisher(msg_type, topic, profile)
        assert self.spin_until(lambda: pub.get_subscription_count() > 0), f'nobody on {topic}'
        return pub

    def call(self, srv_type, name, request=None, timeout=DISCOVERY_TIMEOUT):
        client = self.node.create_client(srv_type, name)
        try:
            assert self.spin_until(client.service_is_ready, timeout), f'no service {name}'
            future = client.call_async(request if request is not None else srv_type.Request())
            assert self.spin_until(future.done, timeout), f'{name} did not answer'
            return future.result()
        finally:
            self.node.destroy_client(client)

    def _client(self, node_name):
        if node_name not in self._param_clients:
            client = AsyncParameterClient(self.node, node_name)
            assert self.spin_until(client.services_are_ready), \
                f'no parameter services of {node_name}'
            self._param_clients[node_name] = client
        return self._param_clients[node_name]

    def set_parameters(self, node_name, **values):
        """Set parameters one call each; return the SetParametersResult list."""
        future = self._client(node_name).set_parameters(
            [Parameter(k, value=v) for k, v in values.items()])
        assert self.spin_until(future.done, 30.0)
        return future.result().results

    def get_parameters(self, node_name, *names):
        future = self._client(node_name).get_parameters(list(names))
        assert self.spin_until(future.done, 30.0)
        return [parameter_value_to_python(v) for v in future.result().values]


def diagnostics_values(message):
    """The key/value pairs of the simulator's status in a DiagnosticArray."""
    for status in message.status:
        if status.name.endswith('simulator: rig'):
            return status, {kv.key: kv.value for kv in status.values}
    return None, {}
