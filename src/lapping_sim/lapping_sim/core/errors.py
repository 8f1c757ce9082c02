"""Errors raised by the physics core (compiled code reports status codes instead)."""


class ParameterError(ValueError):
    """A rig parameter is missing, of the wrong type or outside its range.

    The message always names the parameter and the offending value.
    """

    def __init__(self, name: str, value: object, reason: str) -> None:
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(f'parameter {name!r} = {value!r}: {reason}')


class PresetError(ValueError):
    """A preset name or parameter file cannot be loaded."""


class IntegrationError(RuntimeError):
    """The kernel stopped early (non-finite state or bad arguments)."""
