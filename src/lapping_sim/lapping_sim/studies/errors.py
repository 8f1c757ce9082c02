"""Errors of the studies (a bad axis is a core ParameterError naming the parameter)."""


class StudyError(RuntimeError):
    """A study cannot start or go on: its output directory, its cluster, its tasks."""
