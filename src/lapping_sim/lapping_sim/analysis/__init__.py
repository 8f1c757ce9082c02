"""ROS-free regime analysis of published rig data: contact, period, 0-1 test, Lyapunov,
spectrum, verdict; and the published data itself (published, rig_stream).

Layer: above core (it may import core, lapping_sim.errors and lapping_sim.interface); never
bag, control, studies, ros, cli, rclpy or a ROS message package.
"""
