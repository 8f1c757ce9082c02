"""ROS-free physics core of the lapping rig: parameters, compiled kernel and the rig model.

Layer: the lowest; it imports nothing of the package but lapping_sim.errors, and never
rclpy or a ROS message package.
"""
