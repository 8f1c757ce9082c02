"""Command-line entry points of lapping_sim."""
