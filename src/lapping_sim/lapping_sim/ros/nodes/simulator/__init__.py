"""The simulator node (node.py) and its internals: services (pause, resume, step, reset),
guarded_amplitude (commands checked, the dead-man ramp), pacing (timer bookkeeping),
chunk_ahead (the next chunk in a worker thread), command_inbox (commands taken per chunk),
start_gate (sequence 1 for every consumer) and diagnostics (its /diagnostics status)."""
