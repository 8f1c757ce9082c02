"""The rclpy layer: the rig's nodes, and the code they share.

Layer: above core, analysis, bag, control and studies (it may import any of them, and
lapping_sim.errors and lapping_sim.interface); only cli is above it.

- nodes/: one module per node (scenario_player, controller), or a subpackage for a node
  with internals (simulator, analyser, recorder); each has its `main()`, the console
  script `ros2 run lapping_sim <node>` starts.
- topics: every topic and service name, type and QoS profile the nodes use.
- messages: the rig's ROS messages built from core chunks; diagnostics: /diagnostics rows.
- parameters: the Spec / NodeParameters machinery; node_parameters: every node's table.
- node_main: main() of every node; dds_profile (+ fastdds_simulator.xml): the simulator's
  Fast DDS profile; native_heap: glibc malloc tuning of the long-running nodes.
- rig_monitor: the node of the scripts that run the whole rig (lapping-rig).
"""
