"""ROS-free physics core of the lapping rig: parameters, compiled kernel and the rig model."""
