"""The one base of every error lapping_sim raises on purpose, and the shape of a named-value error.

Each layer defines its own classes below LappingError (core.errors, analysis.errors,
bag.errors, studies.errors, control.scenario.ScenarioError, cli.processes.LaunchError,
ros.rig_monitor.FinishError); `except LappingError` catches them all. Each one's message is
written for the person at the terminal: the command-line tools print it as is. Classes that
were a ValueError or a RuntimeError still are, so `except ValueError` callers keep working.
ROS-free, and imports nothing of the package: every layer may import it.
"""


class LappingError(Exception):
    """Base class: something went wrong that the message explains."""


class NamedValueError(LappingError):
    """An input, by name, has an unusable value: keeps name, value and reason; each subclass
    writes its message in format_message()."""

    def __init__(self, name: str, value: object, reason: str) -> None:
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(self.format_message())

    def format_message(self) -> str:
        return f'{self.name} = {self.value!r}: {self.reason}'
