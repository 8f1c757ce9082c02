"""Errors of the studies (a bad axis is a core ParameterError naming the parameter)."""

from lapping_sim.errors import LappingError


class StudyError(LappingError, RuntimeError):
    """A study cannot start or go on: its output directory, its cluster, its tasks."""
