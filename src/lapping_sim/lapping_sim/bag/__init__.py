"""rosbag2-compatible MCAP recording without ROS: writer, schemas, metadata.yaml, recovery.

Nothing in this subpackage imports rclpy; the recorder node (lapping_sim.recorder_node)
feeds it the serialized bytes it receives.
"""

from .errors import (BagConfigError, BagError, BagExistsError, BagFormatError, BagPathError,
                     BagWriteError, CdrError, DefinitionNotFoundError)
from .metadata import BagMetadata, FileInfo, TopicInfo
from .writer import BagWriter

__all__ = ['BagConfigError', 'BagError', 'BagExistsError', 'BagFormatError', 'BagMetadata',
           'BagPathError', 'BagWriteError', 'BagWriter', 'CdrError', 'DefinitionNotFoundError',
           'FileInfo', 'TopicInfo']
