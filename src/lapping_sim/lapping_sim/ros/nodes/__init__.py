"""The rig's nodes, one module or subpackage each; they share lapping_sim.ros, not each other."""
