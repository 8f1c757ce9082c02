"""Closed-loop control of the rig, ROS-free: the amplitude search and the loop's bookkeeping.

search.AmplitudeSearch finds the largest T_a with periodic impacts (below the onset
of chaos) from regime verdicts; loop.RefreshSchedule tells when the analyser owes a
verdict; offline.run_offline runs the controller's lockstep loop against the core.
The ROS node is lapping_sim.ros.controller_node.
"""

from lapping_sim.control.search import AmplitudeSearch, Probe, SearchSettings

__all__ = ['AmplitudeSearch', 'Probe', 'SearchSettings']
