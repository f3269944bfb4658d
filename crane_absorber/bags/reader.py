"""
Reading rosbag2 MCAP bags: :func:`open_bag` and :class:`BagReader`.

:func:`open_bag` accepts a bag directory (with or without ``metadata.yaml``) or a bare
``.mcap`` (see :func:`~crane_absorber.bags.metadata.locate_bag`); unreadable input raises a
:class:`~crane_absorber.errors.BagError` subclass, never a library traceback.  A recording
that was killed before it was closed (no MCAP footer) raises
:class:`~crane_absorber.errors.UnfinishedBagError`, whose message names the remedy
(``salvage``).  For reading a few telemetry topics fast, see
:mod:`crane_absorber.bags.fast_reader`.
"""

from pathlib import Path
from typing import Any, Dict, List, NamedTuple

from crane_absorber.bags.metadata import load_metadata, load_yaml, locate_bag, METADATA_FILE
from crane_absorber.bags.records import DAMAGED_INPUT_ERRORS, has_footer
from crane_absorber.bags.schema import message_class, PROFILE
from crane_absorber.errors import (
    BagError, CorruptBagError, CorruptMetadataError, MissingMetadataError, TopicError,
    UnfinishedBagError, UnsupportedBagError,
)
from mcap.reader import SeekingReader
import yaml


class TopicInfo(NamedTuple):
    """A recorded topic."""

    name: str
    type: str  # noqa: A003 (the rosbag2 field name)
    message_count: int
    serialization_format: str
    offered_qos_profiles: List[Dict[str, Any]]
    type_description_hash: str


class BagMessage(NamedTuple):
    """One recorded message; ``message`` is deserialised, or bytes when read raw."""

    topic: str
    type: str  # noqa: A003 (the rosbag2 field name)
    log_time_ns: int
    message: Any


class BagReader:
    """
    Read a bag written by :class:`BagWriter`, ``ros2 bag record`` or any ros2 MCAP.

    Use :func:`open_bag`.  Attributes: ``path`` (the argument), ``mcap_path``,
    ``metadata_path`` (None when reading without ``metadata.yaml``), ``metadata`` (the
    ``rosbag2_bagfile_information`` mapping or None).
    """

    def __init__(self, path, require_metadata=False):
        self.path = Path(path)
        self.directory, self.mcap_path, self.metadata_path = locate_bag(self.path)
        if require_metadata and self.metadata_path is None:
            raise MissingMetadataError(
                f'{self.path} has no {METADATA_FILE}: the recording was not closed; '
                f'run salvage on it')
        self.metadata = (load_metadata(self.metadata_path)
                         if self.metadata_path is not None else None)
        if not has_footer(self.mcap_path):
            missing = '' if self.metadata_path else f' and no {METADATA_FILE}'
            raise UnfinishedBagError(
                f'{self.mcap_path} has no MCAP footer{missing}: the recording was killed '
                f'before it was closed; run salvage on it')
        self._stream = open(self.mcap_path, 'rb')
        try:
            # No record can be longer than the file: a damaged length fails early.
            self._reader = SeekingReader(self._stream, validate_crcs=True,
                                         record_size_limit=self.mcap_path.stat().st_size)
            header = self._reader.get_header()
            self._summary = self._reader.get_summary()
        except DAMAGED_INPUT_ERRORS as exc:
            self.close()
            raise CorruptBagError(f'{self.mcap_path} is damaged: {exc}') from None
        if header.profile != PROFILE:
            self.close()
            raise UnsupportedBagError(
                f"{self.mcap_path} has MCAP profile {header.profile!r}, not 'ros2'")
        self._topics = self._read_topics()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, traceback):
        self.close()

    def close(self):
        """Close the file; idempotent."""
        stream = getattr(self, '_stream', None)
        if stream is not None:
            self._stream = None
            stream.close()

    def _read_topics(self):
        counts = {}
        if self._summary is not None and self._summary.statistics is not None:
            counts = dict(self._summary.statistics.channel_message_counts)
        channels = self._summary.channels if self._summary is not None else {}
        schemas = self._summary.schemas if self._summary is not None else {}
        recorded = {}
        if self.metadata is not None:
            for item in self.metadata.get('topics_with_message_count') or []:
                try:
                    recorded[item['topic_metadata']['name']] = item
                except (KeyError, TypeError):
                    raise CorruptMetadataError(
                        f'{self.metadata_path}: malformed topics_with_message_count entry '
                        f'{item!r}') from None
        topics = {}
        for channel_id, channel in sorted(channels.items()):
            schema = schemas.get(channel.schema_id)
            type_name = schema.name if schema is not None else ''
            qos = channel.metadata.get('offered_qos_profiles', '')
            try:
                profiles = load_yaml(qos) if qos else []
            except yaml.YAMLError:
                raise CorruptBagError(
                    f'{self.mcap_path}: offered_qos_profiles of {channel.topic} is not '
                    f'YAML') from None
            topics[channel.topic] = TopicInfo(
                channel.topic, type_name, int(counts.get(channel_id, 0)),
                channel.message_encoding, profiles if isinstance(profiles, list) else [],
                channel.metadata.get('topic_type_hash', ''))
        for name, item in recorded.items():
            if name not in topics:
                raise CorruptMetadataError(
                    f'{self.metadata_path} lists topic {name}, which is not in '
                    f'{self.mcap_path.name}')
        return topics

    @property
    def topics(self):
        """``{topic name: TopicInfo}``."""
        return dict(self._topics)

    @property
    def summary(self):
        """Return the MCAP summary record set or None: schemas, channels, statistics, indexes."""
        return self._summary

    @property
    def message_count(self):
        """Return the number of messages in the MCAP file."""
        return sum(t.message_count for t in self._topics.values())

    @property
    def start_time_ns(self):
        """Earliest log time, ns; 0 for an empty bag."""
        statistics = self._summary.statistics if self._summary is not None else None
        return statistics.message_start_time if statistics else 0

    @property
    def end_time_ns(self):
        """Latest log time, ns; 0 for an empty bag."""
        statistics = self._summary.statistics if self._summary is not None else None
        return statistics.message_end_time if statistics else 0

    def messages(self, topics=None, raw=False):
        """
        Iterate :class:`BagMessage` in log-time order.

        Parameters
        ----------
        topics : iterable of str or None
            Only these topics; None is all.
        raw : bool
            Yield the serialised CDR bytes instead of rclpy messages (needs no ROS types).

        """
        if self._stream is None:
            raise BagError(f'bag {self.path} is closed')
        if topics is not None:
            topics = list(topics)
            unknown = sorted(set(topics) - set(self._topics))
            if unknown:
                raise TopicError(f'topics {unknown} are not in {self.path}; recorded: '
                                 f'{sorted(self._topics)}')
        deserialize = None
        classes = {}
        if not raw:
            from rclpy.serialization import deserialize_message
            deserialize = deserialize_message
        iterator = self._reader.iter_messages(topics=topics, log_time_order=True)
        while True:
            try:
                schema, channel, record = next(iterator)
            except StopIteration:
                return
            except DAMAGED_INPUT_ERRORS as exc:
                raise CorruptBagError(f'{self.mcap_path} is damaged: {exc}') from None
            type_name = schema.name if schema is not None else ''
            if raw:
                payload = record.data
            else:
                cls = classes.get(type_name)
                if cls is None:
                    cls = classes[type_name] = message_class(type_name)
                try:
                    payload = deserialize(record.data, cls)
                except (RuntimeError, ValueError, TypeError, MemoryError) as exc:  # rmw's error
                    raise CorruptBagError(
                        f'{self.mcap_path}: a {type_name} message on {channel.topic} at '
                        f'{record.log_time} ns does not deserialise: {exc}') from None
            yield BagMessage(channel.topic, type_name, record.log_time, payload)

    def __iter__(self):
        return self.messages()


def open_bag(path, require_metadata=False):
    """
    Open a bag directory (with or without ``metadata.yaml``) or a bare ``.mcap``.

    Raises
    ------
    BagNotFoundError, MissingMetadataError, CorruptMetadataError, UnfinishedBagError,
    CorruptBagError, UnsupportedBagError
        With a message naming the file and, for killed recordings, the remedy.

    """
    return BagReader(path, require_metadata=require_metadata)
