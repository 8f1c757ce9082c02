"""ROS-free studies of the rig over its parameters: amplitude sweeps and operating maps."""
