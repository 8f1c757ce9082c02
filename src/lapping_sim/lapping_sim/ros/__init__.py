"""The ROS 2 layer: the rclpy nodes and what they share (QoS, parameters, messages, main()).

The *_node.py modules and their helpers (node_main, qos, parameters, node_parameters,
sim_params, parameter_docs, rig_messages, rig_services, command_inbox, start_gate) and the
benchmarks (node_bench, command_flood) import rclpy or its message packages; messages,
replay, scenario, pacing and processes are plain Python, so offline tools (lapping-analyse,
lapping-rig, control.offline) use them without a ROS context.
"""
