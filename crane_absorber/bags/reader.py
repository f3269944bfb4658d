"""
Reading rosbag2 MCAP bags: :func:`open_bag` and :class:`BagReader`.

:func:`open_bag` accepts a bag directory (with or without ``metadata.yaml``) or a bare
``.mcap`` (see :func:`~crane_absorber.bags.metadata.locate_bag`); unreadable input raises a
:class:`~crane_absorber.errors.BagError` subclass, never a library traceback.  A recording
that was killed before it was closed (no MCAP footer) raises
:class:`~crane_absorber.errors.UnfinishedBagError`, whose message names the remedy
(``salvage``).  For reading a few telemetry topics fast, see
:mod:`crane_absorber.bags.fast_reader`.

A file without footer whose writer is still alive (it holds the bag's lock,
:mod:`crane_absorber.bags.lock`) is read as far as its complete chunks go, with a warning that
says so.  :attr:`BagReader.warnings` also holds every disagreement of ``metadata.yaml`` with
the file (message counts in total and per topic, topics, start and duration), taken from the
MCAP summary statistics (or, for a file still being recorded, from the messages read): the
tools print them as ``WARNING:`` lines.
"""

from pathlib import Path
from typing import Any, Dict, List, NamedTuple

from crane_absorber.bags import lock as bag_lock
from crane_absorber.bags.metadata import (
    BagWarning, load_metadata, load_yaml, locate_bag, METADATA_FILE, metadata_mismatches,
)
from crane_absorber.bags.records import DAMAGED_INPUT_ERRORS, has_footer, scan_records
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
    ``rosbag2_bagfile_information`` mapping or None), ``recording`` (who still records the
    file, e.g. ``'process 123 (recording)'``, or None), ``warnings`` (a list of
    :class:`~crane_absorber.bags.metadata.BagWarning`: the bag is still being recorded,
    ``metadata.yaml`` does not match the file).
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
        self.recording = None
        self.warnings = []
        self._live = None
        self._stream = None
        if not has_footer(self.mcap_path):
            self.recording = bag_lock.holder(self.mcap_path)
            if self.recording is None:
                missing = '' if self.metadata_path else f' and no {METADATA_FILE}'
                raise UnfinishedBagError(
                    f'{self.mcap_path} has no MCAP footer{missing}: the recording was killed '
                    f'before it was closed; run salvage on it')
            self._open_live()
            return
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

    def _open_live(self):
        """Read the complete chunks of a file still being recorded (no summary yet)."""
        try:
            schemas, channels, messages, _, chunks, _, _ = scan_records(self.mcap_path)
        except OSError as exc:
            raise BagError(f'cannot read {self.mcap_path}: {exc.strerror or exc}') from None
        self._summary = None
        messages = sorted((m for m in messages if m.channel_id in channels),
                          key=lambda m: m.log_time)
        self._live = (schemas, channels, messages)
        self._stream = open(self.mcap_path, 'rb')  # kept open as for a finished file
        self.warnings.append(BagWarning(
            f'{self.mcap_path} is still being recorded by {self.recording}: read the '
            f'{len(messages)} messages of its {chunks} complete chunk(s) so far; the bag is '
            f'finished (MCAP footer, {METADATA_FILE}) when that recording stops'))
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
        counted = False  # the file states (or the scan read) its message counts
        if self._live is not None:
            schemas, channels, messages = self._live
            for message in messages:
                counts[message.channel_id] = counts.get(message.channel_id, 0) + 1
            counted = True
        else:
            if self._summary is not None and self._summary.statistics is not None:
                counts = dict(self._summary.statistics.channel_message_counts)
                counted = True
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
            count = int(counts.get(channel_id, 0))
            if channel.topic in topics:  # one topic on several channels
                count += topics[channel.topic].message_count
            topics[channel.topic] = TopicInfo(
                channel.topic, type_name, count,
                channel.message_encoding, profiles if isinstance(profiles, list) else [],
                channel.metadata.get('topic_type_hash', ''))
        for name, item in recorded.items():
            if name not in topics:
                raise CorruptMetadataError(
                    f'{self.metadata_path} lists topic {name}, which is not in '
                    f'{self.mcap_path.name}')
        if self.metadata is not None:
            self.warnings += metadata_mismatches(
                self.metadata, str(self.metadata_path), self.mcap_path.name,
                {name: t.message_count for name, t in topics.items()} if counted else None,
                self._start_end()[0], self._start_end()[1])
        return topics

    def _start_end(self):
        """Log times of the first and last message, ns; (0, 0) for an empty bag."""
        if self._live is not None:
            messages = self._live[2]
            return (messages[0].log_time, messages[-1].log_time) if messages else (0, 0)
        statistics = self._summary.statistics if self._summary is not None else None
        return ((statistics.message_start_time, statistics.message_end_time) if statistics
                else (0, 0))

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
        return self._start_end()[0]

    @property
    def end_time_ns(self):
        """Latest log time, ns; 0 for an empty bag."""
        return self._start_end()[1]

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
        iterator = self._iter_records(topics)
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

    def _iter_records(self, topics):
        """Iterate ``(schema, channel, message record)`` in log-time order."""
        if self._live is None:
            return self._reader.iter_messages(topics=topics, log_time_order=True)
        schemas, channels, messages = self._live
        wanted = None if topics is None else set(topics)
        return ((schemas.get(channels[m.channel_id].schema_id), channels[m.channel_id], m)
                for m in messages if wanted is None or channels[m.channel_id].topic in wanted)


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
