"""
Fast reading of a few telemetry topics of an MCAP bag: log times and CDR bytes per topic.

:func:`read_topics` finds the messages of the wanted channels through the chunk indexes and
the chunks' message indexes only, decompresses just the chunks that hold them and cuts the
message bytes out with numpy (``RawSeries.rows``: a 2-D uint8 array when every message of the
topic has the same length, as JointState of a fixed set of joints and Float64 do), so the
JointState arrays can then be decoded in one vectorised step (:mod:`crane_absorber.bags.cdr`).
A file without chunk or message indexes is read message by message through
:meth:`crane_absorber.bags.reader.BagReader.messages` instead (:func:`read_sequential`: same
results, slower).

It exists for speed only and returns exactly the messages the general readers return; the
test ``test/bags/test_fast_reader.py`` checks it message for message against ``rosbags`` on
the sample bag (``bags/sample``) and on a bag recorded in the test.  Measured with
``python3 bench/bench_analysis.py --hours 1 --rounds 3`` (one hour of the node's default
telemetry, 1.84 M messages, 68 MB; best of 3, 2 shared cores): reading and decoding the
JointState topic (360 000 messages) takes 0.98 s, against 11.2 s for ``rosbags``'
``AnyReader`` reading and deserialising the same topic: **11.5 times as fast** (iterating
every message with :class:`BagReader`, which makes a Python object of each: ``BagReader raw``
in the same table).

A damaged chunk (it does not decompress or fails its CRC, :mod:`crane_absorber.bags.chunks`)
raises :class:`~crane_absorber.errors.CorruptBagError` naming it, or, for a reader opened with
``skip_damaged``, is skipped and listed in the reader's warnings.  A damaged message index of a
whole chunk costs nothing: the chunk's records are walked instead.
"""

import mmap
import struct

from crane_absorber.bags import chunks
from crane_absorber.errors import ChunkDamageError, CorruptBagError
import numpy as np

_MESSAGE_OPCODE = 0x05
_MESSAGE_INDEX_OPCODE = 0x07
# Bytes of a message record before its data: opcode 1, length 8, channel 2, sequence 4,
# log time 8, publish time 8.
_MESSAGE_HEADER = 1 + 8 + 2 + 4 + 8 + 8


class RawSeries:
    """
    The messages of one topic: ``log_time`` (int64 ns) and their CDR bytes.

    ``rows`` is a 2-D uint8 array when every message has the same length, else None and
    ``items`` holds one ``bytes`` per message.
    """

    def __init__(self, log_time, rows=None, items=None):
        self.log_time = log_time
        self.rows = rows
        self._items = items

    def __len__(self):
        """Return the number of messages."""
        return int(self.log_time.size)

    @property
    def items(self):
        """Return the messages' CDR bytes, one ``bytes`` per message (made on first use)."""
        if self._items is None:
            self._items = [row.tobytes() for row in self.rows]
        return self._items


def join_raw(parts):
    """Concatenate per-chunk pieces ``(log_time, rows or None, items or None)``, sorted."""
    if not parts:
        return RawSeries(np.zeros(0, dtype=np.int64), rows=np.zeros((0, 0), np.uint8))
    log_time = np.concatenate([p[0] for p in parts])
    widths = {p[1].shape[1] for p in parts if p[1] is not None}
    if all(p[1] is not None for p in parts) and len(widths) == 1:
        rows = np.concatenate([p[1] for p in parts]) if len(parts) > 1 else parts[0][1]
        items = None
    else:
        rows = None
        items = []
        for _, part_rows, part_items in parts:
            items.extend(part_items if part_items is not None
                         else [row.tobytes() for row in part_rows])
    if log_time.size > 1 and np.any(np.diff(log_time) < 0):
        order = np.argsort(log_time, kind='stable')
        log_time = log_time[order]
        if rows is not None:
            rows = rows[order]
        else:
            items = [items[i] for i in order]
    return RawSeries(log_time, rows=rows, items=items)


class _IndexUnusable(Exception):
    """The file lacks the indexes the fast path needs; read it message by message."""


def _read_indexed(mcap_path, summary, channel_topics, damaged=None):
    """
    Read the wanted channels through the chunk and message indexes of ``summary``.

    ``channel_topics`` maps channel id to topic. Returns ``{topic: RawSeries}``; raises
    ``_IndexUnusable`` where the file lacks the indexes.  A chunk that does not decompress or
    fails its CRC raises :class:`~crane_absorber.errors.ChunkDamageError`, or, with
    ``damaged(view, index, error)`` given, is handed to it (which may raise) and skipped.
    """
    if summary is None or not summary.chunk_indexes:
        raise _IndexUnusable()
    with open(mcap_path, 'rb') as stream:
        parts = {topic: [] for topic in channel_topics.values()}
        with mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as view:
            for index in sorted(summary.chunk_indexes,
                                key=lambda c: (c.message_start_time, c.chunk_start_offset)):
                wanted = [c for c in index.message_index_offsets if c in channel_topics]
                if not wanted:
                    if index.message_index_length == 0 and index.uncompressed_size > 0:
                        raise _IndexUnusable()  # no message indexes written at all
                    continue
                try:
                    chunk = chunks.chunk_records(view, index, mcap_path)
                except ChunkDamageError as exc:
                    if damaged is None:
                        raise
                    damaged(view, index, exc)
                    continue
                data = np.frombuffer(chunk, dtype=np.uint8)
                for channel_id in wanted:
                    try:
                        entries = _message_index(view, index.message_index_offsets[channel_id],
                                                 channel_id, mcap_path)
                        part = _gather(chunk, data, entries, channel_id, mcap_path) \
                            if entries.shape[0] else None
                    except CorruptBagError:  # a damaged message index: the chunk is whole
                        part = _walk(chunk, channel_id)
                    if part is not None:
                        parts[channel_topics[channel_id]].append(part)
    return {topic: join_raw(pieces) for topic, pieces in parts.items()}


def _walk(chunk, channel_id):
    """Return one channel's messages in a chunk's records, walked record by record, or None."""
    found = [(m.log_time, m.data) for _, m in chunks.messages_in(chunk)
             if m.channel_id == channel_id]
    if not found:
        return None
    return np.array([t for t, _ in found], dtype=np.int64), None, [d for _, d in found]


def _message_index(view, offset, channel_id, path):
    """``(n, 2)`` uint64 array of (log time, offset in chunk) of one MessageIndex record."""
    try:
        if view[offset] != _MESSAGE_INDEX_OPCODE:
            raise struct.error('bad opcode')
        found, length = struct.unpack_from('<HI', view, offset + 9)
    except (IndexError, struct.error):
        raise CorruptBagError(f'{path}: no message index at byte {offset}') from None
    if found != channel_id or length % 16 or offset + 15 + length > len(view):
        raise CorruptBagError(f'{path}: the message index at byte {offset} is damaged')
    return np.frombuffer(view, dtype='<u8', count=length // 8, offset=offset + 15).reshape(
        -1, 2).copy()


def _gather(chunk, data, entries, channel_id, path):
    """Pull the data of the messages at ``entries[:, 1]`` out of one chunk."""
    log_time = entries[:, 0].astype(np.int64)
    starts = entries[:, 1].astype(np.int64)
    if starts.max() + _MESSAGE_HEADER > data.size or np.any(data[starts] != _MESSAGE_OPCODE):
        raise CorruptBagError(f'{path}: a message index points outside its messages')
    lengths = data[starts[:, None] + np.arange(1, 9)].copy().view('<u8').ravel()
    channels = data[starts[:, None] + np.arange(9, 11)].copy().view('<u2').ravel()
    if np.any(channels != channel_id) or np.any(lengths < _MESSAGE_HEADER - 9):
        raise CorruptBagError(f'{path}: a message index points at another channel')
    sizes = lengths.astype(np.int64) - (_MESSAGE_HEADER - 9)
    begin = starts + _MESSAGE_HEADER
    if np.any(begin + sizes > data.size):
        raise CorruptBagError(f'{path}: a message runs past the end of its chunk')
    if np.all(sizes == sizes[0]):
        rows = data[begin[:, None] + np.arange(int(sizes[0]))]
        return log_time, rows, None
    items = [chunk[b:b + s] for b, s in zip(begin.tolist(), sizes.tolist())]
    return log_time, None, items


def read_sequential(reader, topics):
    """
    Read the topics message by message through the bag layer: ``{topic: RawSeries}``.

    The fallback of :func:`read_topics` (and its reference in the tests).
    """
    log_times = {topic: [] for topic in topics}
    items = {topic: [] for topic in topics}
    for message in reader.messages(topics=list(topics), raw=True):
        log_times[message.topic].append(message.log_time_ns)
        items[message.topic].append(message.message)
    return {topic: RawSeries(np.asarray(log_times[topic], dtype=np.int64), items=items[topic])
            for topic in topics}


def read_topics(reader, topics):
    """
    Read the given topics of an open bag, fast: ``{topic: RawSeries}``.

    Parameters
    ----------
    reader : crane_absorber.bags.reader.BagReader
        The open bag (already validated: it has a footer and a summary).
    topics : iterable of str
        Recorded topics; each is read once.

    """
    topics = list(dict.fromkeys(topics))
    if not topics:
        return {}
    summary = reader.summary
    channels = {}
    if summary is not None:
        channels = {cid: c.topic for cid, c in summary.channels.items() if c.topic in topics}
    try:
        if len(set(channels.values())) != len(channels):
            raise _IndexUnusable()  # one topic on several channels: let the reader merge
        return _read_indexed(reader.mcap_path, summary, channels,
                             getattr(reader, 'chunk_damaged', None))
    except _IndexUnusable:
        return read_sequential(reader, topics)
