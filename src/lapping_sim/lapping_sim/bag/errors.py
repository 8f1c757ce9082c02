"""Errors of the bag layer. Each carries a message written for the person at the terminal:
the command-line tools print it as is, without a traceback."""

from lapping_sim.errors import LappingError


class BagError(LappingError):
    """Base class: something about a bag the user can act on."""


class BagExistsError(BagError):
    """The output directory already exists (rosbag2 refuses to overwrite a bag too)."""


class BagPathError(BagError):
    """The bag directory or one of its files cannot be created or opened."""


class BagWriteError(BagError):
    """Writing failed part-way (disk full, file too large, I/O error).

    The bag on disk keeps every complete chunk written before the failure;
    ``lapping-bag recover`` turns it into a readable bag.
    """


class BagConfigError(BagError):
    """An option value the writer cannot work with (e.g. a split size below the minimum)."""


class DefinitionNotFoundError(BagError):
    """A message type's .msg file is on no AMENT_PREFIX_PATH share directory."""


class BagFormatError(BagError):
    """A path is not a bag (no metadata.yaml / no MCAP file) or its content cannot be read."""


class BagContentError(BagError):
    """A bag can be read but holds none of what was asked for (topics, messages)."""


class CdrError(BagError, ValueError):
    """Serialized bytes too short or of an unknown CDR encapsulation."""
