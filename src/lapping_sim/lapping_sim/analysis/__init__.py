"""ROS-free regime analysis of published rig data: contact, period, 0-1 test, Lyapunov, spectrum, verdict."""
