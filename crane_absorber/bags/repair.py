"""
Salvage: turn a killed recording back into a finished bag.

A killed recording is an MCAP file without summary and footer and no ``metadata.yaml``.
:func:`salvage` reads every complete, checksum-valid chunk, keeps the damaged file as
``<name>_0.mcap.corrupt`` (nothing is ever deleted unless asked) and writes a finished MCAP
under the original name plus ``metadata.yaml``, so the bag directory works as if it had been
closed.  It needs free space for the rewritten copy.  What a crash can lose at most is stated
in :mod:`crane_absorber.bags.writer` ("Crash bound").

A recording whose process is still alive is refused
(:class:`~crane_absorber.errors.BagInUseError`, nothing written): its writer holds the bag's
lock (:mod:`crane_absorber.bags.lock`), which salvage takes without waiting for as long as it
works; the lock file a killed recorder left is removed once salvage holds the lock.

(The module is named ``repair`` so that :func:`salvage`, exported by
:mod:`crane_absorber.bags`, is never shadowed by a sub-module of the same name.)
"""

from pathlib import Path
from typing import Dict, NamedTuple, Optional

from crane_absorber.bags import lock as bag_lock
from crane_absorber.bags.metadata import bag_metadata, locate_bag, METADATA_FILE, write_metadata
from crane_absorber.bags.reader import BagReader
from crane_absorber.bags.records import (
    has_footer, recovered_messages, scan_records, scanned_topics,
)
from crane_absorber.bags.writer import replace_with_rewrite
from crane_absorber.errors import (
    BagError, CorruptBagError, MissingMetadataError, UnfinishedBagError,
)


class SalvageReport(NamedTuple):
    """What :func:`salvage` did."""

    mcap_path: Path
    original_path: Optional[Path]  # the kept damaged file, None if nothing was rewritten
    messages: int
    chunks: int
    skipped_chunks: int
    topics: Dict[str, int]
    action: str  # 'rewritten', 'metadata-written' or 'already-complete'
    note: str


def salvage(path, keep_original=True):
    """
    Turn a killed recording back into a finished bag; see the module docstring.

    ``path`` is a bag directory or an ``.mcap`` file.  A file without a footer is renamed
    ``<file>.corrupt`` and a new, finished MCAP with every message of its complete chunks is
    written under the original name, followed by ``metadata.yaml``.  A finished MCAP that
    only lacks ``metadata.yaml`` just gets one.  A bare ``.mcap`` gets a ``metadata.yaml``
    only when it is the only ``.mcap`` in its directory.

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
            return _complete_metadata(mcap_path, directory)
        return _rewrite_killed(mcap_path, directory, keep_original)
    finally:
        if lock is not None:
            lock.release()


def _complete_metadata(mcap_path, directory):
    """Salvage of a finished MCAP: write the missing ``metadata.yaml`` from its summary."""
    with BagReader(mcap_path) as reader:
        topics = reader.topics
        start, end = reader.start_time_ns, reader.end_time_ns
    counts = {name: info.message_count for name, info in topics.items()}
    if directory is None or (directory / METADATA_FILE).is_file():
        return SalvageReport(mcap_path, None, sum(counts.values()), 0, 0, counts,
                             'already-complete', 'the MCAP file is finished')
    write_metadata(directory, bag_metadata(
        [mcap_path.name], start, end - start,
        [(t.name, t.type, t.offered_qos_profiles, t.type_description_hash,
          t.message_count) for t in topics.values()]))
    return SalvageReport(mcap_path, None, sum(counts.values()), 0, 0, counts,
                         'metadata-written', f'wrote {METADATA_FILE} from the MCAP summary')


def _rewrite_killed(mcap_path, directory, keep_original):
    """Salvage of an MCAP without footer: rewrite the messages of its complete chunks."""
    schemas, channels, messages, _, chunks, skipped, note = scan_records(mcap_path)
    if not channels:
        raise CorruptBagError(
            f'{mcap_path} holds no complete chunk with a channel; nothing can be recovered '
            f'({note})')
    topics, names = scanned_topics(schemas, channels)
    counts, original = replace_with_rewrite(mcap_path, topics,
                                            recovered_messages(names, messages),
                                            directory is not None, keep_original)
    return SalvageReport(mcap_path, original, sum(counts.values()), chunks, skipped, counts,
                         'rewritten', note)


def error_message(exc, path, action):
    """
    Return the text of a bag error for a tool's ``ERROR:`` line.

    A killed recording (no footer, or no ``metadata.yaml`` where one is required) gets the
    remedy: ``(e.g. `salvage PATH`, then ACTION again)``.
    """
    if isinstance(exc, (UnfinishedBagError, MissingMetadataError)):
        return f'{exc} (e.g. `salvage {path}`, then {action} again)'
    return str(exc)
