"""The ROS 2 layer: the rclpy nodes and what they share (QoS, parameters, messages, main()).

Only the *_node.py modules, node_main, qos, sim_params, rig_messages and node_bench
import rclpy; messages, replay, scenario and processes are plain Python, so offline
tools (lapping-analyse, lapping-rig, control.offline) use them without a ROS context.
"""
