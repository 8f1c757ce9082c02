"""The analyser node (node.py) and its internals: classifier_worker (verdicts in a worker
thread, its /diagnostics row) and input_watch (per-topic counts, silence, stale verdicts)."""
