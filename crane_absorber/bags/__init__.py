"""
The bag layer: rosbag2 (Jazzy) MCAP bags written, read, salvaged, recorded and analysed.

Modules, by what they hold:

* :mod:`~crane_absorber.bags.schema`: message type names, rclpy classes, ``ros2msg`` schema
  texts, type description hashes, CDR serialisation;
* :mod:`~crane_absorber.bags.qos`: offered QoS profiles as rosbag2 writes them;
* :mod:`~crane_absorber.bags.metadata`: ``metadata.yaml`` and :func:`locate_bag`, the one
  resolver from a user's path to the bag's directory and MCAP file;
* :mod:`~crane_absorber.bags.records`: MCAP record-level helpers (footer check, scan of a
  truncated file);
* :mod:`~crane_absorber.bags.writer`: :class:`BagWriter` and its crash bound;
* :mod:`~crane_absorber.bags.lock`: the lock a writer holds while it writes;
* :mod:`~crane_absorber.bags.reader`: :func:`open_bag`, :class:`BagReader`;
* :mod:`~crane_absorber.bags.chunks`: the chunks of a finished file, read and checked through
  their indexes, a damaged one named;
* :mod:`~crane_absorber.bags.repair`: :func:`salvage` of killed recordings and of finished files
  with damaged chunks;
* :mod:`~crane_absorber.bags.recorder`: the node's non-blocking :class:`Recorder`;
* :mod:`~crane_absorber.bags.player`: republishing a bag (the ``replay`` tool);
* :mod:`~crane_absorber.bags.fast_reader` and :mod:`~crane_absorber.bags.cdr`: fast reading of
  JointState and Float64 telemetry with numpy;
* :mod:`~crane_absorber.bags.analysis`: offline swing analysis (:mod:`.telemetry`,
  :mod:`.metrics`, :mod:`.export`).

This package exports the reading, writing and salvage API and the bag errors, so callers
write ``from crane_absorber import bags`` or ``from crane_absorber.bags import open_bag``.
The recorder, the player and the analysis (numpy) are imported from their modules.
"""

from crane_absorber.bags.metadata import (
    BagLocation, BagWarning, locate_bag, METADATA_FILE, write_metadata,
)
from crane_absorber.bags.qos import DEFAULT_QOS, qos_profile_dict
from crane_absorber.bags.reader import BagMessage, BagReader, open_bag, TopicInfo
from crane_absorber.bags.repair import error_message, salvage, SalvageReport
from crane_absorber.bags.schema import (
    message_class, message_definition, normalize_type_name, serialize, type_description_hash,
    type_name_of,
)
from crane_absorber.bags.writer import BagWriter, DEFAULT_CHUNK_SIZE, DEFAULT_FLUSH_PERIOD
from crane_absorber.bags.writer import move_bag
from crane_absorber.errors import (
    BagError, BagExistsError, BagInUseError, BagNotFoundError, BagWriteError, CorruptBagError,
    CorruptMetadataError, MessageTypeError, MissingMetadataError, RecorderError, TopicError,
    UnfinishedBagError, UnsupportedBagError,
)

__all__ = [
    'BagError', 'BagExistsError', 'BagInUseError', 'BagLocation', 'BagMessage',
    'BagNotFoundError', 'BagReader', 'BagWarning', 'BagWriteError', 'BagWriter',
    'CorruptBagError', 'CorruptMetadataError', 'DEFAULT_CHUNK_SIZE', 'DEFAULT_FLUSH_PERIOD',
    'DEFAULT_QOS', 'MessageTypeError',
    'METADATA_FILE', 'MissingMetadataError', 'RecorderError', 'SalvageReport', 'TopicError',
    'TopicInfo', 'UnfinishedBagError', 'UnsupportedBagError', 'error_message', 'locate_bag',
    'message_class', 'message_definition', 'move_bag', 'normalize_type_name', 'open_bag',
    'qos_profile_dict', 'salvage', 'serialize', 'type_description_hash', 'type_name_of',
    'write_metadata',
]
