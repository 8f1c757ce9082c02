"""rosbag2-compatible MCAP recording without ROS: writer, schemas, metadata.yaml, recovery.

Nothing in this subpackage imports rclpy; the recorder node (lapping_sim.recorder_node)
feeds it the serialized bytes it receives.
"""

from lapping_sim.bag.errors import (BagConfigError, BagError, BagExistsError, BagFormatError,
                                    BagPathError, BagWriteError, CdrError, DefinitionNotFoundError)
from lapping_sim.bag.metadata import BagMetadata, FileInfo, TopicInfo
from lapping_sim.bag.writer import BagWriter

__all__ = ['BagConfigError', 'BagError', 'BagExistsError', 'BagFormatError', 'BagMetadata',
           'BagPathError', 'BagWriteError', 'BagWriter', 'CdrError', 'DefinitionNotFoundError',
           'FileInfo', 'TopicInfo']
