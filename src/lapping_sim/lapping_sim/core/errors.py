"""Errors raised by the physics core (compiled code reports status codes instead)."""

from lapping_sim.errors import LappingError, NamedValueError


class ParameterError(NamedValueError, ValueError):
    """A rig parameter is missing, of the wrong type or outside its range.

    The message always names the parameter and the offending value.
    """

    def format_message(self) -> str:
        return f'parameter {self.name!r} = {self.value!r}: {self.reason}'


class PresetError(LappingError, ValueError):
    """A preset name or parameter file cannot be loaded."""


class IntegrationError(LappingError, RuntimeError):
    """The kernel stopped early (non-finite state or bad arguments)."""
