"""
Salvage: turn a killed recording or a damaged finished file back into a readable bag.

A killed recording is an MCAP file without summary and footer and no ``metadata.yaml``.
:func:`salvage` reads every complete, checksum-valid chunk, keeps the damaged file as
``<name>_0.mcap.corrupt`` (nothing is ever deleted unless asked) and writes a finished MCAP
under the original name plus ``metadata.yaml``, so the bag directory works as if it had been
closed.  It needs free space for the rewritten copy.  What a crash can lose at most is stated
in :mod:`crane_absorber.bags.writer` ("Crash bound").

A finished file (it has a footer) is checked chunk by chunk: every chunk its summary indexes
is read, decompressed and CRC-checked (:func:`crane_absorber.bags.chunks.check`; one pass of
decompression over the file, no message parsed).  When all are readable the bag is left as it
is (``'already-complete'``, or ``'metadata-written'`` where only ``metadata.yaml`` was
missing).  When some are not, the file is kept as ``<name>_0.mcap.corrupt``, as for a killed
recording, and a finished MCAP with the messages of every readable chunk (and any message
stored outside the chunks) is written under the original name, with a fresh ``metadata.yaml``
(its ``custom_data`` taken from the old one where that is readable): ``'recovered'``, the
report naming each skipped chunk (number, byte offset, log-time range and message count, from
the chunk index and its message indexes).  A finished file whose summary is unreadable, or
that indexes no chunk, is scanned record by record as a killed recording is.

A recording whose process is still alive is refused
(:class:`~crane_absorber.errors.BagInUseError`, nothing written): its writer holds the bag's
lock (:mod:`crane_absorber.bags.lock`), which salvage takes without waiting for as long as it
works; the lock file a killed recorder left is removed once salvage holds the lock.

(The module is named ``repair`` so that :func:`salvage`, exported by
:mod:`crane_absorber.bags`, is never shadowed by a sub-module of the same name.)
"""

import mmap
from pathlib import Path
import struct
from typing import Dict, NamedTuple, Optional, Tuple
import zlib

from crane_absorber.bags import chunks, lock as bag_lock
from crane_absorber.bags.metadata import (
    bag_metadata, load_metadata, locate_bag, METADATA_FILE, write_metadata,
)
from crane_absorber.bags.reader import BagReader
from crane_absorber.bags.records import (
    DAMAGED_INPUT_ERRORS, FOOTER_RECORD_SIZE, has_footer, MCAP_MAGIC, recovered_messages,
    scan_records, scanned_topics,
)
from crane_absorber.bags.writer import replace_with_rewrite
from crane_absorber.errors import (
    BagError, CorruptBagError, MissingMetadataError, UnfinishedBagError,
)
from mcap.reader import SeekingReader


class SalvageReport(NamedTuple):
    """What :func:`salvage` did."""

    mcap_path: Path
    original_path: Optional[Path]  # the kept damaged file, None if nothing was rewritten
    messages: int
    chunks: int
    skipped_chunks: int
    topics: Dict[str, int]
    action: str  # 'rewritten', 'recovered', 'metadata-written' or 'already-complete'
    note: str
    damaged: Tuple[chunks.DamagedChunk, ...] = ()  # the chunks skipped ('recovered')
    origin_ns: int = 0  # log time of the file's first message (origin of the chunk times)


def salvage(path, keep_original=True):
    """
    Turn a killed recording back into a finished bag; see the module docstring.

    ``path`` is a bag directory or an ``.mcap`` file.  A file without a footer is renamed
    ``<file>.corrupt`` and a new, finished MCAP with every message of its complete chunks is
    written under the original name, followed by ``metadata.yaml``.  A finished file with
    damaged chunks is rewritten the same way with the messages of its readable chunks.  A
    finished MCAP whose chunks all read and that only lacks ``metadata.yaml`` just gets one.
    A bare ``.mcap`` gets a ``metadata.yaml`` only when it is the only ``.mcap`` in its
    directory.

    Parameters
    ----------
    path : str or Path
        Bag directory or ``.mcap`` file.
    keep_original : bool
        Keep the damaged file as ``<file>.corrupt`` (default) or delete it after success.

    Raises
    ------
    BagInUseError
        The recording is still being written by a live process (it holds the bag's lock).
    BagError
        Nothing could be recovered, or the input is not an MCAP recording.

    """
    location = locate_bag(path, for_salvage=True)
    mcap_path = location.mcap_path
    directory = location.directory
    if directory is None and len(list(mcap_path.parent.glob('*.mcap'))) <= 1:
        directory = mcap_path.parent
    # directory None: a bare .mcap among others is no bag directory; write no metadata.yaml
    try:
        lock = bag_lock.take(mcap_path, f'bag {path}')
    except OSError as exc:
        raise BagError(f'cannot lock {bag_lock.lock_path(mcap_path)}: '
                       f'{exc.strerror or exc}') from None
    try:
        if has_footer(mcap_path):
            return _salvage_finished(mcap_path, directory, keep_original)
        return _rewrite_killed(mcap_path, directory, keep_original)
    finally:
        if lock is not None:
            lock.release()


def _complete_metadata(mcap_path, directory, checked=''):
    """Salvage of a finished MCAP: write the missing ``metadata.yaml`` from its summary."""
    with BagReader(mcap_path) as reader:
        topics = reader.topics
        start, end = reader.start_time_ns, reader.end_time_ns
    counts = {name: info.message_count for name, info in topics.items()}
    if directory is None or (directory / METADATA_FILE).is_file():
        return SalvageReport(mcap_path, None, sum(counts.values()), 0, 0, counts,
                             'already-complete', f'the MCAP file is finished{checked}')
    write_metadata(directory, bag_metadata(
        [mcap_path.name], start, end - start,
        [(t.name, t.type, t.offered_qos_profiles, t.type_description_hash,
          t.message_count) for t in topics.values()]))
    return SalvageReport(mcap_path, None, sum(counts.values()), 0, 0, counts,
                         'metadata-written', f'wrote {METADATA_FILE} from the MCAP summary')


def _rewrite_killed(mcap_path, directory, keep_original, why='', custom_data=None):
    """Salvage of an MCAP without footer: rewrite the messages of its complete chunks."""
    schemas, channels, messages, _, complete, skipped, note = scan_records(mcap_path)
    note = why + note
    if not channels:
        raise CorruptBagError(
            f'{mcap_path} holds no complete chunk with a channel; nothing can be recovered '
            f'({note})')
    topics, names = scanned_topics(schemas, channels)
    counts, original = replace_with_rewrite(mcap_path, topics,
                                            recovered_messages(names, messages),
                                            directory is not None, keep_original,
                                            custom_data)
    return SalvageReport(mcap_path, original, sum(counts.values()), complete, skipped, counts,
                         'rewritten', note)


def _salvage_finished(mcap_path, directory, keep_original):
    """Salvage of a finished MCAP: check every chunk, rewrite the readable ones if need be."""
    try:
        with open(mcap_path, 'rb') as stream:
            reader = SeekingReader(stream, validate_crcs=True,
                                   record_size_limit=mcap_path.stat().st_size)
            summary = reader.get_summary()
            summary_start = _summary_start(stream)
            problem = None if _summary_crc_holds(stream, summary_start) else \
                'it fails its CRC check'
    except DAMAGED_INPUT_ERRORS as exc:  # a damaged length can also seek before the start
        problem = f'{type(exc).__name__}: {exc}'
    if problem is not None:
        return _rewrite_killed(mcap_path, directory, keep_original,
                               f'the summary of the finished file is unreadable ({problem}), '
                               f'so its records were read one by one; ', _custom_data(directory))
    if summary is None or not summary.chunk_indexes:
        # Nothing indexes the chunks: walk the records, as for a killed recording.
        _, _, _, _, _, skipped, note = scan_records(mcap_path)
        if skipped or note != 'read to the end of the data section':
            return _rewrite_killed(mcap_path, directory, keep_original,
                                   'the finished file indexes no chunk; ',
                                   _custom_data(directory))
        return _complete_metadata(mcap_path, directory)
    damaged = chunks.check(mcap_path, summary)
    if not damaged:
        return _complete_metadata(
            mcap_path, directory, f'; its {len(summary.chunk_indexes)} chunk(s) decompress and '
                                  f'pass their CRC checks')
    return _recover_finished(mcap_path, directory, keep_original, summary, summary_start,
                             damaged)


def _summary_start(stream):
    """Return where the summary section starts (the end of the data section), from the footer."""
    stream.seek(-(len(MCAP_MAGIC) + FOOTER_RECORD_SIZE), 2)
    footer = stream.read(FOOTER_RECORD_SIZE)
    start = struct.unpack_from('<Q', footer, 1 + 8)[0]
    return start or (stream.seek(0, 2) - len(MCAP_MAGIC) - FOOTER_RECORD_SIZE)


def _summary_crc_holds(stream, summary_start):
    """Return False if the footer's summary CRC (where it is not 0) disagrees with the bytes."""
    footer_start = stream.seek(0, 2) - len(MCAP_MAGIC) - FOOTER_RECORD_SIZE
    stream.seek(footer_start)
    footer = stream.read(FOOTER_RECORD_SIZE)
    stated = struct.unpack_from('<I', footer, FOOTER_RECORD_SIZE - 4)[0]
    if stated == 0:
        return True
    start = summary_start if struct.unpack_from('<Q', footer, 9)[0] else footer_start
    stream.seek(start)
    covered = stream.read(footer_start - start) + footer[:FOOTER_RECORD_SIZE - 4]
    return zlib.crc32(covered) == stated


def _recover_finished(mcap_path, directory, keep_original, summary, summary_start, damaged):
    """Rewrite a finished MCAP with the messages of its readable chunks; keep the original."""
    topics, names = scanned_topics(summary.schemas, summary.channels)
    origin = summary.statistics.message_start_time if summary.statistics else min(
        c.message_start_time for c in summary.chunk_indexes)
    skipped = {d.offset for d in damaged}
    try:
        with open(mcap_path, 'rb') as stream, \
                mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as view:
            if len(skipped) == len(summary.chunk_indexes) and not any(
                    True for _ in chunks.readable_messages(view, summary, skipped,
                                                           summary_start, mcap_path)):
                raise CorruptBagError(
                    f'{mcap_path}: none of its {len(skipped)} chunk(s) is readable and no '
                    f'message is stored outside them; nothing can be recovered, the file is '
                    f'left as it is (first: {damaged[0].text(origin)})')
            # The file stays open (and mapped) while it is renamed to .corrupt and rewritten.
            messages = chunks.readable_messages(view, summary, skipped, summary_start,
                                                mcap_path)
            counts, original = replace_with_rewrite(
                mcap_path, topics, recovered_messages(names, messages),
                directory is not None, keep_original, _custom_data(directory))
    except OSError as exc:
        raise BagError(f'cannot read {mcap_path}: {exc.strerror or exc}') from None
    total = len(summary.chunk_indexes)
    listed = '; '.join(d.text(origin) for d in damaged[:_LISTED_CHUNKS])
    more = len(damaged) - _LISTED_CHUNKS
    note = (f'skipped {len(damaged)} damaged chunk(s) of {total}: {listed}'
            f'{f"; and {more} more" if more > 0 else ""}')
    return SalvageReport(mcap_path, original, sum(counts.values()), total - len(damaged),
                         len(damaged), counts, 'recovered', note, tuple(damaged), origin)


#: Damaged chunks named one by one in a report's note; the others are counted.
_LISTED_CHUNKS = 5


def _custom_data(directory):
    """Return the ``custom_data`` of the bag's old ``metadata.yaml``, or None."""
    if directory is None or not (directory / METADATA_FILE).is_file():
        return None
    try:
        return load_metadata(directory / METADATA_FILE).get('custom_data') or None
    except BagError:
        return None


def error_message(exc, path, action):
    """
    Return the text of a bag error for a tool's ``ERROR:`` line.

    A killed recording (no footer, or no ``metadata.yaml`` where one is required) gets the
    remedy: ``(e.g. `salvage PATH`, then ACTION again)``.
    """
    if isinstance(exc, (UnfinishedBagError, MissingMetadataError)):
        return f'{exc} (e.g. `salvage {path}`, then {action} again)'
    return str(exc)
