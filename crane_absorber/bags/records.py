"""
MCAP files at the record level: magic, footer check, scan of a possibly truncated file.

:func:`scan_records` reads the complete, checksum-valid records of a file that a killed
recorder left without summary and footer (used by :func:`crane_absorber.bags.salvage` and by
:class:`~crane_absorber.bags.writer.BagWriter` when it rewrites a bag after a write failure).
:data:`DAMAGED_INPUT_ERRORS` are the exceptions the MCAP libraries raise on damaged input,
which the bag layer turns into :class:`~crane_absorber.errors.CorruptBagError`.
"""

import os
import struct
from typing import Dict, List
import zlib

from crane_absorber.errors import BagError, BagWriteError, CorruptBagError
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk, StreamReader

try:  # the mcap package depends on zstandard; keep working without it.
    import zstandard
except ImportError:  # pragma: no cover - depends on the installation
    zstandard = None

MCAP_MAGIC = b'\x89MCAP0\r\n'
"""The 8 bytes an MCAP file starts and ends with."""
FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4
"""Bytes of the footer record (opcode, length, summary start, summary offset start, CRC)."""

#: Exceptions the mcap, zstandard and lz4 libraries raise on damaged input.  A corrupted
#: length field can also ask for absurd allocations or seek before the start.
DAMAGED_INPUT_ERRORS = (McapError, struct.error, ValueError, EOFError, KeyError, IndexError,
                        RuntimeError, OverflowError, UnicodeDecodeError, zlib.error,
                        MemoryError, OSError)
if zstandard is not None:
    DAMAGED_INPUT_ERRORS += (zstandard.ZstdError,)


def write_error(action, path, exc):
    """Return the :class:`BagWriteError` of a failed ``action`` on ``path`` (errno kept)."""
    code = getattr(exc, 'errno', None)
    reason = exc.strerror if getattr(exc, 'strerror', None) else str(exc)
    return BagWriteError(f'{action} {path}: {reason}', errno=code)


def has_footer(path):
    """
    Return True if the MCAP file at ``path`` ends with a footer (it was closed).

    Raises :class:`CorruptBagError` for a file that is not MCAP at all.
    """
    try:
        size = path.stat().st_size
        if size < len(MCAP_MAGIC):
            raise CorruptBagError(f'{path} is not an MCAP file: only {size} bytes')
        with open(path, 'rb') as stream:
            if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                raise CorruptBagError(f'{path} is not an MCAP file: bad magic')
            if size < 2 * len(MCAP_MAGIC) + FOOTER_RECORD_SIZE:
                return False
            stream.seek(-(len(MCAP_MAGIC) + FOOTER_RECORD_SIZE), os.SEEK_END)
            tail = stream.read()
    except OSError as exc:
        raise BagError(f'cannot read {path}: {exc.strerror or exc}') from None
    return tail[-len(MCAP_MAGIC):] == MCAP_MAGIC and tail[0] == 0x02


def scan_records(path):
    """
    Read the complete records of a possibly truncated MCAP.

    Returns ``(schemas, channels, messages, metadata, chunks, skipped, note)``; messages are
    in file order.  Reading stops at the first incomplete or invalid record, or at the end of
    the data section (a finished file's summary is not read).
    """
    schemas: Dict[int, Schema] = {}
    channels: Dict[int, Channel] = {}
    messages: List[Message] = []
    metadata: List[Metadata] = []
    chunks = skipped = 0
    note = 'read to the end of the data section'
    with open(path, 'rb') as stream:
        records = StreamReader(stream, emit_chunks=True,
                               record_size_limit=os.fstat(stream.fileno()).st_size).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except DAMAGED_INPUT_ERRORS as exc:
                note = f'stopped at byte {stream.tell()}: {_stop_reason(exc)}'
                break
            if isinstance(record, Chunk):
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except DAMAGED_INPUT_ERRORS:
                    skipped += 1
                    continue
                chunks += 1
            else:
                inner = [record]
            for item in inner:
                if isinstance(item, Schema):
                    schemas[item.id] = item
                elif isinstance(item, Channel):
                    channels[item.id] = item
                elif isinstance(item, Message):
                    messages.append(item)
                elif isinstance(item, Metadata):
                    metadata.append(item)
            if isinstance(record, (DataEnd, Footer)):
                break  # the summary that follows repeats schemas and channels, unchecked
    return schemas, channels, messages, metadata, chunks, skipped, note


def scanned_topics(schemas, channels):
    """
    Return ``(topics, topic_of)`` of scanned records, as a rewrite registers them.

    ``topics`` holds ``(name, type, schema encoding, schema data, QoS YAML, type hash,
    message encoding)`` of every channel with a schema; ``topic_of`` maps channel id to name.
    """
    topics = []
    topic_of = {}
    for channel_id, channel in sorted(channels.items()):
        schema = schemas.get(channel.schema_id)
        if schema is None:
            continue
        topic_of[channel_id] = channel.topic
        topics.append((channel.topic, schema.name, schema.encoding, schema.data,
                       channel.metadata.get('offered_qos_profiles', ''),
                       channel.metadata.get('topic_type_hash', ''), channel.message_encoding))
    return topics, topic_of


def _stop_reason(exc):
    """Why a scan stopped: the exception's text, never empty."""
    text = str(exc).strip()
    if isinstance(exc, EndOfFile) or (isinstance(exc, (EOFError, struct.error)) and not text):
        return 'the file ends inside a record (cut off by a crash or a full disk)'
    return f'{type(exc).__name__}: {text}' if text else \
        f'{type(exc).__name__} (an invalid or incomplete record)'


def recovered_messages(topic_of, messages):
    """
    Iterate ``(topic, data, log time, publish time, sequence)`` of scanned messages.

    ``topic_of`` maps channel id to topic name; messages of other channels are left out.
    """
    return ((topic_of[m.channel_id], m.data, m.log_time, m.publish_time, m.sequence)
            for m in messages if m.channel_id in topic_of)
