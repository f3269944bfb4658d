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

A chunk of a finished file that does not decompress or fails its CRC
(:mod:`crane_absorber.bags.chunks`) raises :class:`~crane_absorber.errors.CorruptBagError`
naming the chunk (number, byte offset, log-time range, message count) and the remedy
(``salvage``), when it is read.  A reader opened with ``skip_damaged=True`` (what ``analyze``
does) skips such chunks instead and reads the others; each skipped chunk is then one of its
:attr:`BagReader.warnings` (the list grows as the chunks are read: the check costs nothing
beyond the reading).
"""

import heapq
import mmap
from pathlib import Path
from typing import Any, Dict, List, NamedTuple

from crane_absorber.bags import chunks, lock as bag_lock
from crane_absorber.bags.metadata import (
    BagWarning, load_metadata, load_yaml, locate_bag, METADATA_FILE, metadata_mismatches,
)
from crane_absorber.bags.records import DAMAGED_INPUT_ERRORS, has_footer, scan_records
from crane_absorber.bags.schema import message_class, PROFILE
from crane_absorber.errors import (
    BagError, ChunkDamageError, CorruptBagError, CorruptMetadataError, cut,
    MissingMetadataError, TopicError, UnfinishedBagError, UnsupportedBagError,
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
    ``metadata.yaml`` does not match the file, a damaged chunk was skipped),
    ``skipped_chunks`` (the :class:`~crane_absorber.bags.chunks.DamagedChunk` s skipped so
    far, with ``skip_damaged``).
    """

    def __init__(self, path, require_metadata=False, skip_damaged=False):
        self.path = Path(path)
        self.directory, self.mcap_path, self.metadata_path = locate_bag(self.path)
        if require_metadata and self.metadata_path is None:
            raise MissingMetadataError(
                f'{self.path} has no {METADATA_FILE}: the recording was not closed; '
                f'run salvage on it')
        self.metadata = (load_metadata(self.metadata_path)
                         if self.metadata_path is not None else None)
        self.recording = None
        self.skip_damaged = bool(skip_damaged)
        self._warnings = []
        self._skipped = {}  # chunk offset: DamagedChunk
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
        self._warnings.append(BagWarning(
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
                    f'{self.metadata_path} lists topic {cut(name)}, which is not in '
                    f'{self.mcap_path.name}')
        if self.metadata is not None:
            self._warnings += metadata_mismatches(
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
    def warnings(self):
        """Return the :class:`BagWarning` s so far (a new list; see the class docstring)."""
        warnings = list(self._warnings)
        skipped = [self._skipped[offset] for offset in sorted(self._skipped)]
        origin = self._start_end()[0]
        for damage in skipped[:_LISTED_CHUNKS]:
            warnings.append(BagWarning(
                f'{self.mcap_path} is damaged: skipped {damage.text(origin)}; the other '
                f'chunks were read (`salvage {self.path}` writes a bag of them)'))
        if len(skipped) > _LISTED_CHUNKS:
            more = skipped[_LISTED_CHUNKS:]
            warnings.append(BagWarning(
                f'{self.mcap_path} is damaged: skipped {len(more)} more damaged chunk(s) '
                f'(numbers {", ".join(str(d.number) for d in more[:20])}'
                f'{", ..." if len(more) > 20 else ""})'))
        return warnings

    @property
    def skipped_chunks(self):
        """Return the damaged chunks skipped so far, in file order (``skip_damaged``)."""
        return [self._skipped[offset] for offset in sorted(self._skipped)]

    def chunk_damaged(self, view, index, error):
        """
        Deal with a chunk that does not read (``error``, a ``ChunkDamageError``).

        Raises :class:`CorruptBagError` naming the chunk and the remedy, or, with
        ``skip_damaged``, records it (a warning) and returns so that the caller skips it.
        """
        damage = chunks.describe(view, self._summary, index, error.reason)
        if not self.skip_damaged:
            raise CorruptBagError(
                f'{self.mcap_path} is damaged: {damage.text(self._start_end()[0])}; `salvage '
                f'{self.path}` writes a bag of the readable chunks') from None
        self._skipped.setdefault(damage.offset, damage)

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
                        f'{self.mcap_path}: a {cut(type_name)} message on {cut(channel.topic)} '
                        f'at {record.log_time} ns does not deserialise: {cut(exc, 300)}') from None
            yield BagMessage(channel.topic, type_name, record.log_time, payload)

    def __iter__(self):
        return self.messages()

    def _iter_records(self, topics):
        """Iterate ``(schema, channel, message record)`` in log-time order."""
        if self._live is None:
            if self._summary is not None and self._summary.chunk_indexes:
                return self._iter_chunks(topics)
            return self._reader.iter_messages(topics=topics, log_time_order=True)
        schemas, channels, messages = self._live
        wanted = None if topics is None else set(topics)
        return ((schemas.get(channels[m.channel_id].schema_id), channels[m.channel_id], m)
                for m in messages if wanted is None or channels[m.channel_id].topic in wanted)

    def _iter_chunks(self, topics):
        """
        Iterate the messages of the chunks through the chunk indexes, in log-time order.

        The order of the mcap library's reader (log time, then chunk offset, then the place in
        the chunk), a chunk read only once the messages before its first are out; a damaged
        chunk goes to :meth:`chunk_damaged`.
        """
        summary = self._summary
        wanted = None if topics is None else {
            cid for cid, channel in summary.channels.items() if channel.topic in topics}
        queue = []
        for index in summary.chunk_indexes:
            if wanted is not None and index.message_index_offsets and \
                    not wanted.intersection(index.message_index_offsets):
                continue
            queue.append((index.message_start_time, index.chunk_start_offset, -1, index))
        heapq.heapify(queue)
        with mmap.mmap(self._stream.fileno(), 0, access=mmap.ACCESS_READ) as view:
            while queue:
                log_time, offset, position, item = heapq.heappop(queue)
                if position >= 0:
                    channel = summary.channels[item.channel_id]
                    yield summary.schemas.get(channel.schema_id), channel, item
                    continue
                try:
                    records = chunks.chunk_records(view, item, self.mcap_path)
                except ChunkDamageError as exc:
                    self.chunk_damaged(view, item, exc)
                    continue
                for position, message in chunks.messages_in(records):
                    if message.channel_id not in summary.channels or \
                            (wanted is not None and message.channel_id not in wanted):
                        continue
                    heapq.heappush(queue, (message.log_time, offset, position, message))


#: Skipped chunks named one by one in the warnings; the others are counted.
_LISTED_CHUNKS = 5


def open_bag(path, require_metadata=False, skip_damaged=False):
    """
    Open a bag directory (with or without ``metadata.yaml``) or a bare ``.mcap``.

    ``skip_damaged`` reads around the damaged chunks of a finished file (see the module
    docstring) instead of raising at the first.

    Raises
    ------
    BagNotFoundError, MissingMetadataError, CorruptMetadataError, UnfinishedBagError,
    CorruptBagError, UnsupportedBagError
        With a message naming the file and, for killed recordings, the remedy.

    """
    return BagReader(path, require_metadata=require_metadata, skip_damaged=skip_damaged)
