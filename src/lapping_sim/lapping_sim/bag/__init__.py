"""rosbag2-compatible MCAP bags without ROS: writer, schemas, metadata.yaml, recovery, and
the replay of recorded rig data (rosbags).

Layer: ROS-free, above core; imports core, lapping_sim.errors and lapping_sim.interface,
never analysis, rclpy or any ROS message package. The recorder node feeds it the serialized
bytes it receives.
"""

from lapping_sim.bag.errors import (
                                    BagConfigError,
                                    BagContentError,
                                    BagError,
                                    BagExistsError,
                                    BagFormatError,
                                    BagPathError,
                                    BagWriteError,
                                    CdrError,
                                    DefinitionNotFoundError,
)
from lapping_sim.bag.metadata import BagMetadata, FileInfo, TopicInfo
from lapping_sim.bag.writer import BagWriter

__all__ = ['BagConfigError', 'BagContentError', 'BagError', 'BagExistsError', 'BagFormatError',
           'BagMetadata', 'BagPathError', 'BagWriteError', 'BagWriter', 'CdrError',
           'DefinitionNotFoundError', 'FileInfo', 'TopicInfo']
