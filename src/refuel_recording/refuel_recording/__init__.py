"""ROS-free recording: rosbag2 MCAP bags of raw CDR (writer, reader, repair, benchmarks).

Nothing in this package touches DDS; :mod:`refuel_recording.node` feeds it raw samples.
"""

from refuel_recording.bag_reader import (
    BagError,
    BagMessage,
    BagSummary,
    TopicSummary,
    bag_summary,
    open_bag,
)
from refuel_recording.bag_writer import BagWriter, BagWriterError, Compression

__all__ = [
    "BagError",
    "BagMessage",
    "BagSummary",
    "BagWriter",
    "BagWriterError",
    "Compression",
    "TopicSummary",
    "bag_summary",
    "open_bag",
]
