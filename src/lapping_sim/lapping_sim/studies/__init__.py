"""ROS-free studies of the rig over its parameters: amplitude sweeps and operating maps.

Layer: above core, analysis and bag (it may import them, lapping_sim.errors and
lapping_sim.interface); never control, ros, cli, rclpy or a ROS message package.
"""
