"""
The chunks of a finished MCAP file: read one through its chunk index, check them all, name one.

A finished file's summary holds a chunk index per chunk (byte offset, length, compression,
log-time range, the offsets of its message indexes).  :func:`chunk_records` reads one chunk
through it, decompresses it and checks the CRC of its records; damage raises
:class:`ChunkDamageError` with the reason.  :func:`check` does that for every chunk (what
:func:`~crane_absorber.bags.salvage` runs on a finished file), :func:`describe` turns a damaged
chunk into a :class:`DamagedChunk` (its number in file order, byte offset, log-time range and
message count, from its index and message indexes), and :func:`readable_messages` iterates the
messages of the data section in file order, those of the damaged chunks left out: the
messages of every readable chunk and any message record outside the chunks.

The bag reader (:class:`~crane_absorber.bags.reader.BagReader`), the fast reader and salvage
all read chunks through :func:`chunk_records`, so each says the same thing about a damaged one.
"""

import mmap
import struct
from typing import List, NamedTuple, Optional
import zlib

from crane_absorber.errors import BagError, ChunkDamageError, shown, UnsupportedBagError
from mcap.records import Message

CHUNK_OPCODE = 0x06
MESSAGE_OPCODE = 0x05
MESSAGE_INDEX_OPCODE = 0x07
_RECORD_HEADER = 1 + 8  # opcode, length
_MESSAGE_FIELDS = 2 + 4 + 8 + 8  # channel, sequence, log time, publish time


class DamagedChunk(NamedTuple):
    """A chunk that cannot be read, as its chunk index and message indexes describe it."""

    number: int  # 1-based, in file order
    total: int  # chunks in the file
    offset: int  # byte offset of the chunk record
    start_ns: int  # log time of its first message (chunk index)
    end_ns: int  # log time of its last message (chunk index)
    messages: Optional[int]  # from its message indexes; None where they are unreadable
    reason: str

    def text(self, origin_ns):
        """Describe the chunk: ``chunk 3 of 21 at byte 41270 (log time ... , N messages)``."""
        count = '' if self.messages is None else f', {self.messages} messages'
        return (f'chunk {self.number} of {self.total} at byte {self.offset} (log time '
                f'{(self.start_ns - origin_ns) / 1e9:.3f} s to '
                f'{(self.end_ns - origin_ns) / 1e9:.3f} s after the first message{count}): '
                f'{self.reason}')


def _u64(buffer, offset):
    return struct.unpack_from('<Q', buffer, offset)[0]


def _decompress(compression, data, size, path, offset):
    if compression == '':
        return bytes(data)
    try:
        if compression == 'zstd':
            import zstandard
            return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        if compression == 'lz4':
            import lz4.frame
            return lz4.frame.decompress(data)
    except ImportError:
        raise UnsupportedBagError(
            f'{path} uses {compression} chunk compression, whose Python module is not '
            f'installed') from None
    except Exception as exc:  # zstandard and lz4 raise their own error types
        text = str(exc).strip()
        raise ChunkDamageError(path, offset, f'its {compression} data does not decompress ('
                               f'{type(exc).__name__}{": " + text if text else ""})') from None
    raise UnsupportedBagError(f'{path}: unknown chunk compression {compression!r}')


def chunk_records(view, index, path):
    """
    Return the uncompressed records of the chunk a ChunkIndex points to, CRC checked.

    ``view`` is the file's bytes (an ``mmap``).  Raises :class:`ChunkDamageError` for a chunk
    that is not there, is cut short, does not decompress or fails its CRC;
    :class:`~crane_absorber.errors.UnsupportedBagError` for a compression without its module.
    """
    offset = index.chunk_start_offset
    if offset + _RECORD_HEADER > len(view) or view[offset] != CHUNK_OPCODE:
        raise ChunkDamageError(path, offset, 'no chunk record starts there')
    body = offset + _RECORD_HEADER
    try:
        size = _u64(view, body + 16)
        crc = struct.unpack_from('<I', view, body + 24)[0]
        name_length = struct.unpack_from('<I', view, body + 28)[0]
        compression = bytes(view[body + 32:body + 32 + name_length]).decode('ascii')
        start = body + 32 + name_length
        length = _u64(view, start)
    except (struct.error, UnicodeDecodeError):
        raise ChunkDamageError(path, offset, 'its header is unreadable') from None
    if start + 8 + length > len(view):
        raise ChunkDamageError(path, offset, 'it runs past the end of the file')
    if compression != index.compression:
        raise ChunkDamageError(path, offset, f'its header names compression '
                                             f'{shown(compression)}, its index '
                                             f'{shown(index.compression)}')
    records = _decompress(compression, view[start + 8:start + 8 + length], size, path, offset)
    if len(records) != size:
        raise ChunkDamageError(path, offset, f'it holds {len(records)} bytes, its header says '
                                             f'{size}')
    if crc and zlib.crc32(records) != crc:
        raise ChunkDamageError(path, offset, 'its records fail their CRC check')
    return records


def message_count(view, index):
    """Return the number of messages the chunk's message indexes list, or None."""
    if not index.message_index_offsets:
        return None
    count = 0
    for channel_id, offset in index.message_index_offsets.items():
        try:
            if view[offset] != MESSAGE_INDEX_OPCODE:
                return None
            found, length = struct.unpack_from('<HI', view, offset + _RECORD_HEADER)
        except (IndexError, struct.error):
            return None
        if found != channel_id or length % 16:
            return None
        count += length // 16
    return count


def in_file_order(summary):
    """Return the chunk indexes of ``summary`` sorted by byte offset."""
    return sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)


def describe(view, summary, index, reason):
    """Return the :class:`DamagedChunk` of ``index`` (one of ``summary.chunk_indexes``)."""
    ordered = in_file_order(summary)
    number = next((n for n, c in enumerate(ordered, 1)
                   if c.chunk_start_offset == index.chunk_start_offset), 0)
    return DamagedChunk(number, len(ordered), index.chunk_start_offset,
                        index.message_start_time, index.message_end_time,
                        message_count(view, index), reason)


def check(mcap_path, summary):
    """
    Read, decompress and CRC-check every chunk of a finished file; return the damaged ones.

    Returns a list of :class:`DamagedChunk` in file order (empty: every chunk is readable).
    """
    damaged: List[DamagedChunk] = []
    if not summary.chunk_indexes:
        return damaged
    try:
        with open(mcap_path, 'rb') as stream, \
                mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as view:
            for index in in_file_order(summary):
                try:
                    chunk_records(view, index, mcap_path)
                except ChunkDamageError as exc:
                    damaged.append(describe(view, summary, index, exc.reason))
    except OSError as exc:
        raise BagError(f'cannot read {mcap_path}: {exc.strerror or exc}') from None
    return damaged


def messages_in(records, start=0, end=None):
    """
    Iterate ``(position, Message)`` of the message records in ``records[start:end]``.

    Other records are stepped over by their length.  The walk stops at the first record that
    runs past ``end`` or has opcode 0 (zeroed or foreign bytes).
    """
    end = len(records) if end is None else end
    position = start
    while position + _RECORD_HEADER <= end:
        opcode = records[position]
        length = _u64(records, position + 1)
        body = position + _RECORD_HEADER
        if opcode == 0 or body + length > end:
            return
        if opcode == MESSAGE_OPCODE:
            if length < _MESSAGE_FIELDS:
                return
            channel_id, sequence, log_time, publish_time = struct.unpack_from(
                '<HIQQ', records, body)
            yield position, Message(channel_id=channel_id, sequence=sequence,
                                    log_time=log_time, publish_time=publish_time,
                                    data=bytes(records[body + _MESSAGE_FIELDS:body + length]))
        position = body + length


def readable_messages(view, summary, damaged, data_end, path):
    """
    Iterate the messages of the data section in file order, the damaged chunks' left out.

    ``damaged`` holds the byte offsets of the chunks to skip; ``data_end`` is where the data
    section ends (the summary's start); ``path`` names the file in errors.  The bytes between
    the chunks (message indexes, metadata, any message written outside a chunk) are walked
    record by record; a walk that meets unreadable bytes stops at the next chunk.
    """
    position = 8  # after the magic
    for index in in_file_order(summary):
        offset = index.chunk_start_offset
        if offset > position:
            for _, message in messages_in(view, position, min(offset, data_end)):
                yield message
        if offset not in damaged:
            try:
                records = chunk_records(view, index, path)
            except ChunkDamageError:
                records = b''  # reported by check(); skipped here as there
            for _, message in messages_in(records):
                yield message
        position = max(position, offset + index.chunk_length)
    if data_end > position:
        for _, message in messages_in(view, position, data_end):
            yield message
