"""
The ``metadata.yaml`` of a bag (rosbag2 version 9, Jazzy) and finding a bag's MCAP file.

:func:`locate_bag` is the one place that turns a user's path (a bag directory with or without
``metadata.yaml``, the ``metadata.yaml`` itself or a bare ``.mcap``) into the bag directory,
its MCAP file and its metadata; the reader, :func:`~crane_absorber.bags.salvage` and the tools
all go through it.  :func:`metadata_mismatches` compares a ``metadata.yaml`` with what its MCAP
file holds.
"""

import os
from pathlib import Path
from typing import NamedTuple, Optional

from crane_absorber.bags.records import write_error
from crane_absorber.bags.schema import MESSAGE_ENCODING
from crane_absorber.errors import (
    BagNotFoundError, CorruptMetadataError, cut, UnsupportedBagError,
)
import yaml

METADATA_VERSION = 9
"""Version of the ``rosbag2_bagfile_information`` written (Jazzy)."""
METADATA_FILE = 'metadata.yaml'
"""Name of the metadata file in a bag directory."""
ROS_DISTRO = 'jazzy'
"""``ros_distro`` written into the metadata."""

_YAML_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)
_YAML_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)


def dump_yaml(data):
    """Return ``data`` as block-style YAML, keys in insertion order (libyaml when present)."""
    return yaml.dump(data, Dumper=_YAML_DUMPER, sort_keys=False, default_flow_style=False)


def load_yaml(text):
    """Parse YAML safely (libyaml when present); raises ``yaml.YAMLError``."""
    return yaml.load(text, Loader=_YAML_LOADER)


def bag_metadata(files, start_ns, duration_ns, topics, custom_data=None):
    """
    Build the ``rosbag2_bagfile_information`` mapping (version 9).

    ``topics`` holds ``(name, type, qos profile list, type hash, message count)``.
    """
    count = sum(t[4] for t in topics)
    return {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': int(duration_ns)},
        'starting_time': {'nanoseconds_since_epoch': int(start_ns)},
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {'name': name, 'type': type_name,
                                'serialization_format': MESSAGE_ENCODING,
                                'offered_qos_profiles': list(qos),
                                'type_description_hash': type_hash},
             'message_count': n}
            for name, type_name, qos, type_hash, n in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': list(files),
        'files': [{'path': f, 'starting_time': {'nanoseconds_since_epoch': int(start_ns)},
                   'duration': {'nanoseconds': int(duration_ns)}, 'message_count': count}
                  for f in files],
        'custom_data': dict(custom_data) if custom_data else None,
        'ros_distro': ROS_DISTRO,
    }


def write_metadata(directory, information):
    """Write ``metadata.yaml`` atomically (temporary file, fsync, rename)."""
    path = Path(directory) / METADATA_FILE
    temporary = path.with_name(METADATA_FILE + '.tmp')
    try:
        with open(temporary, 'w', encoding='utf-8') as stream:
            stream.write(dump_yaml({'rosbag2_bagfile_information': information}))
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except OSError as exc:
        try:
            temporary.unlink()
        except OSError:
            pass
        raise write_error('cannot write', path, exc) from exc


def load_metadata(path):
    """
    Return the ``rosbag2_bagfile_information`` mapping of a ``metadata.yaml``.

    Raises :class:`CorruptMetadataError` or :class:`UnsupportedBagError` (not MCAP storage).
    """
    try:
        document = load_yaml(path.read_text(encoding='utf-8'))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise CorruptMetadataError(f'cannot parse {path}: {exc}') from None
    information = document.get('rosbag2_bagfile_information') if isinstance(
        document, dict) else None
    if not isinstance(information, dict):
        raise CorruptMetadataError(f'{path} has no rosbag2_bagfile_information mapping')
    storage = information.get('storage_identifier')
    if storage != 'mcap':
        raise UnsupportedBagError(
            f"{path}: storage_identifier {storage!r} is not supported (only 'mcap')")
    version = information.get('version')
    if not isinstance(version, int) or version < 1:
        raise CorruptMetadataError(f'{path}: version {version!r} is not a positive integer')
    return information


class BagWarning(str):
    """
    A sentence about a bag that a tool prints as a ``WARNING:`` line (and keeps as a note).

    Made by :func:`metadata_mismatches` and for a bag still being recorded; a ``str``, so it
    goes wherever notes go (tables, JSON).
    """


#: Topics named one by one in a count mismatch; the others are counted.
_SHOWN_TOPICS = 6


def metadata_mismatches(information, metadata_name, mcap_name, counts, start_ns, end_ns):
    """
    Compare ``metadata.yaml`` with what the MCAP file holds; return :class:`BagWarning` s.

    Parameters
    ----------
    information : dict
        The ``rosbag2_bagfile_information`` mapping.
    metadata_name, mcap_name : str
        Names for the messages.
    counts : dict or None
        ``{topic: messages in the file}`` from its summary statistics (or as read, for a file
        without footer); None where the file states no counts (they are then not compared).
    start_ns, end_ns : int
        Log times of the first and last message in the file (with ``counts`` only).

    """
    warnings = []
    listed = {}
    entries = information.get('topics_with_message_count')
    for item in entries if isinstance(entries, list) else []:
        try:
            listed[item['topic_metadata']['name']] = item.get('message_count')
        except (KeyError, TypeError):
            continue
    if counts is None:
        return warnings
    unlisted = sorted(set(counts) - set(listed))
    if isinstance(entries, list) and unlisted:
        warnings.append(BagWarning(
            f'{metadata_name} does not match {mcap_name}: it does not list the recorded '
            f'topic(s) {", ".join(cut(n) for n in unlisted[:_SHOWN_TOPICS])}' +
            (f' and {len(unlisted) - _SHOWN_TOPICS} more' if len(unlisted) > _SHOWN_TOPICS
             else '')))
    total = sum(counts.values())
    stated = information.get('message_count')
    differing = [f'{cut(name)} {cut(repr(listed[name]))}/{counts.get(name, 0)}'
                 for name in sorted(listed) if listed[name] != counts.get(name, 0)]
    if stated != total or differing:
        by_topic = ''
        if differing:
            more = len(differing) - _SHOWN_TOPICS
            by_topic = ('; by topic (listed/in the file): ' +
                        ', '.join(differing[:_SHOWN_TOPICS]) +
                        (f' and {more} more' if more > 0 else ''))
        warnings.append(BagWarning(
            f'{metadata_name} does not match {mcap_name}: it lists {stated!r} messages, the '
            f'file holds {total}{by_topic}'))
    if total:
        start = _nanoseconds(information, 'starting_time', 'nanoseconds_since_epoch')
        duration = _nanoseconds(information, 'duration', 'nanoseconds')
        if start != start_ns or duration != end_ns - start_ns:
            warnings.append(BagWarning(
                f'{metadata_name} does not match {mcap_name}: it gives starting time '
                f'{start!r} ns and duration {_seconds(duration)}, the messages in the file '
                f'start at {start_ns} ns and span {_seconds(end_ns - start_ns)}'))
    return warnings


def _nanoseconds(information, key, field):
    value = information.get(key)
    return value.get(field) if isinstance(value, dict) else None


def _seconds(nanoseconds):
    return f'{nanoseconds / 1e9:.9g} s' if isinstance(nanoseconds, int) else repr(nanoseconds)


class BagLocation(NamedTuple):
    """Where a bag's files are (see :func:`locate_bag`)."""

    directory: Optional[Path]  # the bag directory; None for a bare .mcap file
    mcap_path: Path
    metadata_path: Optional[Path]  # None where metadata.yaml is not used


def locate_bag(path, for_salvage=False):
    """
    Find the MCAP file of a bag directory, its ``metadata.yaml`` or a bare ``.mcap``.

    A directory with ``metadata.yaml`` names its file there (single-file bags only); a
    directory without it must hold exactly one ``.mcap``.  ``for_salvage`` ignores
    ``metadata.yaml`` (a killed recording has none, or a stale one) and words the errors for
    :func:`~crane_absorber.bags.salvage`.

    Raises
    ------
    BagNotFoundError, UnsupportedBagError, CorruptMetadataError
        Nothing at ``path``, no or several ``.mcap`` files, or metadata that names a file
        that is not there.

    """
    path = Path(path)
    if not path.exists():
        raise BagNotFoundError(f'no bag at {path}')
    if path.is_file():
        if path.name == METADATA_FILE and not for_salvage:
            return locate_bag(path.parent)
        return BagLocation(None, path, None)
    metadata = path / METADATA_FILE
    if metadata.is_file() and not for_salvage:
        information = load_metadata(metadata)
        files = information.get('relative_file_paths') or []
        if len(files) != 1:
            raise UnsupportedBagError(
                f'{metadata} lists {len(files)} files; only single-file bags are supported')
        mcap_path = path / files[0]
        if not mcap_path.is_file():
            raise CorruptMetadataError(f'{metadata} names {files[0]}, which does not exist')
        return BagLocation(path, mcap_path, metadata)
    candidates = sorted(path.glob('*.mcap'))
    if not candidates:
        raise BagNotFoundError(f'{path} holds no .mcap file to salvage' if for_salvage else
                               f'{path} holds neither {METADATA_FILE} nor an .mcap file')
    if len(candidates) > 1:
        raise UnsupportedBagError(
            f'{path} holds {len(candidates)} .mcap files; salvage them one at a time'
            if for_salvage else
            f'{path} has no {METADATA_FILE} and {len(candidates)} .mcap files; open one file')
    return BagLocation(path, candidates[0], None)
