"""Closed-loop control of the rig, ROS-free: the amplitude search, the loop's bookkeeping,
and the amplitude schedules the scenario player plays.

search.AmplitudeSearch finds the largest T_a with periodic impacts (below the onset
of chaos) from regime verdicts; loop.RefreshSchedule tells when the analyser owes a
verdict; offline.run_offline runs the controller's lockstep loop against the core;
scenario loads schedules. The ROS node is lapping_sim.ros.nodes.controller.

Layer: above core, analysis and bag (it may import them, lapping_sim.errors and
lapping_sim.interface); never studies, ros, cli, rclpy or a ROS message package.
"""

from lapping_sim.control.search import AmplitudeSearch, Probe, SearchSettings

__all__ = ['AmplitudeSearch', 'Probe', 'SearchSettings']
