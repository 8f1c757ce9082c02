"""Command-line entry points of lapping_sim (lapping-sim, lapping-analyse, lapping-bag,
lapping-rig), with what only they use: node processes (processes) and figures (plots).

Layer: the top; it may import every other layer.
"""
