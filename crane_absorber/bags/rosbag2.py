"""
Crash-safe rosbag2 (Jazzy, metadata version 9) recordings in MCAP.

A bag is a directory ``<name>/`` holding ``metadata.yaml`` and ``<name>_0.mcap``, the layout
``ros2 bag record -s mcap`` produces, so ``ros2 bag info/play``, Foxglove, PlotJuggler and the
``rosbags`` library open it:

* profile ``ros2``; one schema per type, named ``pkg/msg/Type``, encoding ``ros2msg``, text the
  installed ``.msg`` followed by every nested definition (``MSG: pkg/Type`` blocks);
* one channel per topic, messages in ``cdr`` (serialised by ``rclpy.serialization``), channel
  metadata ``offered_qos_profiles`` (the YAML list of QoS profiles as a string) and
  ``topic_type_hash`` (``RIHS01_...``);
* a ``rosbag2`` metadata record holding the version 9 metadata, which Jazzy needs to parse the
  string QoS values when it is given the bare ``.mcap`` file.

Crash bound
-----------
The MCAP writer keeps the current chunk in memory.  :class:`BagWriter` closes the chunk when it
exceeds ``chunk_size`` bytes (default 64 KiB, about one second of the simulator's default
telemetry) and at least every ``flush_period`` seconds of wall-clock time (default 1 s), then
fsyncs the file.  A recorder killed with SIGKILL (or a power cut) therefore loses at most the
open chunk: **no more than ``flush_period`` seconds and no more than ``chunk_size`` bytes of
messages** (plus what a :class:`~crane_absorber.bags.recorder.Recorder` still held in its queue).
Everything before is in complete chunks that :func:`salvage` turns back into a finished bag.

Write failures (``ENOSPC``, ``EIO`` ...) never leave a half record behind: the file is cut back
to its last complete record and nothing more is written.  :meth:`BagWriter.close` then tries
once to finish the bag properly, rewriting the complete chunks plus the messages of the chunk
that failed; if that fails too (the disk is still full) the file stays a clean prefix for
:func:`salvage`.

Salvage
-------
A killed recording is an MCAP file without summary and footer and no ``metadata.yaml``.
:func:`salvage` reads every complete, checksum-valid chunk, keeps the damaged file as
``<name>_0.mcap.corrupt`` (nothing is ever deleted unless asked) and writes a finished MCAP
under the original name plus ``metadata.yaml``, so the bag directory works as if it had been
closed.  It needs free space for the rewritten copy.

Reading: :func:`open_bag` accepts a bag directory (with or without ``metadata.yaml``) or a
bare ``.mcap``; unreadable input raises a :class:`BagError` subclass, never a library
traceback.

"""

import functools
import importlib
import json
import os
from pathlib import Path
import re
import struct
import sys
import time
from typing import Any, Dict, List, NamedTuple, Optional
import zlib

import mcap
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk, StreamReader
from mcap.writer import CompressionType, Writer
import yaml
from crane_absorber.errors import (  # noqa: F401 (re-exported: the bag layer's errors)
    BagError, BagExistsError, BagNotFoundError, BagWriteError, CorruptBagError,
    CorruptMetadataError, MessageTypeError, MissingMetadataError, TopicError,
    UnfinishedBagError, UnsupportedBagError,
)

try:  # the mcap package depends on zstandard; keep working without it.
    import zstandard
except ImportError:  # pragma: no cover - depends on the installation
    zstandard = None

__all__ = [
    'BagError', 'BagExistsError', 'BagNotFoundError', 'BagReader', 'BagWriteError',
    'BagWriter', 'CorruptBagError', 'CorruptMetadataError', 'DEFAULT_CHUNK_SIZE',
    'DEFAULT_FLUSH_PERIOD', 'DEFAULT_QOS', 'MessageTypeError', 'MissingMetadataError',
    'SalvageReport', 'TopicError', 'TopicInfo', 'UnfinishedBagError', 'UnsupportedBagError',
    'BagMessage', 'message_definition', 'normalize_type_name', 'open_bag', 'qos_profile_dict',
    'salvage', 'serialize', 'type_description_hash', 'type_name_of',
]

METADATA_VERSION = 9
METADATA_FILE = 'metadata.yaml'
ROS_DISTRO = 'jazzy'
PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
CORRUPT_SUFFIX = '.corrupt'

#: Uncompressed bytes after which a chunk is closed: about 1 s of the default telemetry
#: (JointState, four Float64 and PointStamped at 100 Hz, markers at 10 Hz, diagnostics at
#: 1 Hz: about 58 kB/s uncompressed, with MCAP record overhead).
DEFAULT_CHUNK_SIZE = 64 * 1024
#: Wall-clock seconds after which the open chunk is closed and the file fsynced.
DEFAULT_FLUSH_PERIOD = 1.0

#: rmw's RMW_DURATION_INFINITE, as rosbag2 writes it.
_INFINITE_NS = 0x7FFFFFFFFFFFFFFF
_MAGIC = b'\x89MCAP0\r\n'
_FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4


# --------------------------------------------------------------------------------------------
# Errors


# Exceptions the mcap, zstandard and lz4 libraries raise on damaged input.
# A corrupted length field can also ask for absurd allocations or seek before the start.
_DAMAGED_INPUT_ERRORS = (McapError, struct.error, ValueError, EOFError, KeyError, IndexError,
                         RuntimeError, OverflowError, UnicodeDecodeError, zlib.error,
                         MemoryError, OSError)
if zstandard is not None:
    _DAMAGED_INPUT_ERRORS += (zstandard.ZstdError,)


# --------------------------------------------------------------------------------------------
# Message types, definitions and hashes

_TYPE_NAME = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:(msg)/)?([A-Za-z][A-Za-z0-9_]*)$')
_PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring'))


def normalize_type_name(msg_type):
    """Return ``'pkg/msg/Type'`` for a type name (``pkg/Type`` too) or a message class."""
    if not isinstance(msg_type, str):
        return type_name_of(msg_type)
    match = _TYPE_NAME.match(msg_type)
    if match is None:
        raise MessageTypeError(
            f"message type {msg_type!r} is not of the form 'pkg/msg/Type'")
    return f'{match.group(1)}/msg/{match.group(3)}'


def type_name_of(msg_or_class):
    """Return ``'pkg/msg/Type'`` of a generated rclpy message class or instance."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    parts = cls.__module__.split('.')
    if len(parts) < 2 or parts[1] != 'msg' or not hasattr(cls, '_TYPE_SUPPORT'):
        raise MessageTypeError(
            f'{cls.__module__}.{cls.__name__} is not a generated ROS 2 message class')
    return f'{parts[0]}/msg/{cls.__name__}'


@functools.lru_cache(maxsize=None)
def message_class(type_name):
    """Import and return the rclpy message class of ``'pkg/msg/Type'``."""
    package, _, name = normalize_type_name(type_name).split('/')
    try:
        module = importlib.import_module(f'{package}.msg')
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise MessageTypeError(
            f"message type {type_name!r} is not installed (no Python module '{package}.msg' "
            f"with class {name!r}); source the ROS workspace that provides it") from None


def _interface_search_prefixes(package):
    """Install prefixes that may hold ``share/<package>/``, most specific first."""
    prefixes = []
    try:
        from ament_index_python.packages import get_package_share_directory
        prefixes.append(Path(get_package_share_directory(package)).parents[1])
    except (ImportError, LookupError, OSError, ValueError):
        pass  # no ament index in this environment: use the fallbacks below
    try:
        module_file = importlib.import_module(package).__file__
    except ImportError:
        module_file = None
    if module_file:
        # <prefix>/lib/pythonX.Y/site-packages/<package>/__init__.py
        prefixes.append(Path(module_file).resolve().parents[4])
    prefixes.append(Path(sys.prefix))
    for entry in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if entry:
            prefixes.append(Path(entry))
    return prefixes


@functools.lru_cache(maxsize=None)
def _interface_file(package, name, suffix):
    for prefix in _interface_search_prefixes(package):
        candidate = prefix / 'share' / package / 'msg' / f'{name}{suffix}'
        if candidate.is_file():
            return candidate
    return None


def _msg_text(type_name):
    package, _, name = type_name.split('/')
    path = _interface_file(package, name, '.msg')
    if path is None:
        raise MessageTypeError(
            f"no definition share/{package}/msg/{name}.msg for {type_name!r} under the ament "
            f'prefixes {[str(p) for p in _interface_search_prefixes(package)]}')
    return path.read_text(encoding='utf-8')


def _msg_dependencies(text, package):
    """Nested message types of a ``.msg`` text, as ``pkg/msg/Type``, in field order."""
    found = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]
        field_type = re.sub(r'\[[^\]]*\]$', '', field_type)  # arrays: T[], T[3], T[<=3]
        field_type = re.sub(r'<=\d+$', '', field_type)  # bounded strings: string<=10
        if field_type in _PRIMITIVE_TYPES:
            continue
        if '/' not in field_type:
            field_type = ('std_msgs/Header' if field_type == 'Header'
                          and _interface_file(package, 'Header', '.msg') is None
                          else f'{package}/{field_type}')
        dependency = normalize_type_name(field_type)
        if dependency not in found:
            found.append(dependency)
    return found


@functools.lru_cache(maxsize=None)
def message_definition(type_name):
    """
    Return the ``ros2msg`` schema text of a type, as rosbag2 writes it.

    The root ``.msg`` comes first; every nested type follows once, depth first, as a line of
    80 ``=``, a line ``MSG: pkg/Type`` and its ``.msg`` text.
    """
    root = normalize_type_name(type_name)
    seen = {root}

    def append(name):
        text = _msg_text(name)
        parts = [text]
        for dependency in _msg_dependencies(text, name.split('/')[0]):
            if dependency in seen:
                continue
            seen.add(dependency)
            package, _, short = dependency.split('/')
            parts.append(f"\n{'=' * 80}\nMSG: {package}/{short}\n")
            parts.append(append(dependency))
        return ''.join(parts)

    return append(root)


@functools.lru_cache(maxsize=None)
def type_description_hash(type_name):
    """
    Return the ``RIHS01_...`` hash of a type, or ``''`` where it is not installed.

    rosidl installs the type description with its hash next to the ``.msg`` file
    (``share/<pkg>/msg/<Type>.json``); it is the hash a publisher reports in
    ``get_publishers_info_by_topic``.
    """
    name = normalize_type_name(type_name)
    package, _, short = name.split('/')
    path = _interface_file(package, short, '.json')
    if path is None:
        return ''
    try:
        hashes = json.loads(path.read_text(encoding='utf-8'))['type_hashes']
    except (OSError, ValueError, KeyError, TypeError):
        return ''
    for entry in hashes:
        if isinstance(entry, dict) and entry.get('type_name') == name:
            return str(entry.get('hash_string', ''))
    return ''


# --------------------------------------------------------------------------------------------
# QoS profiles as rosbag2 version 9 writes them

_HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
_RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
_DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
_LIVELINESS = ('system_default', 'automatic', None, 'manual_by_topic', 'unknown',
               'best_available')

#: rclpy's default publisher profile (depth 10), as a rosbag2 offered profile.
DEFAULT_QOS = {
    'history': 'keep_last', 'depth': 10, 'reliability': 'reliable', 'durability': 'volatile',
    'deadline': {'sec': 9223372036, 'nsec': 854775807},
    'lifespan': {'sec': 9223372036, 'nsec': 854775807},
    'liveliness': 'automatic',
    'liveliness_lease_duration': {'sec': 9223372036, 'nsec': 854775807},
    'avoid_ros_namespace_conventions': False,
}


def _policy_name(value, names, policy):
    if isinstance(value, str):
        if value.lower() in names:
            return value.lower()
    else:
        number = getattr(value, 'value', value)
        if isinstance(number, int) and 0 <= number < len(names) and names[number]:
            return names[number]
    allowed = [n for n in names if n]
    raise ValueError(f'QoS {policy} {value!r} is not one of {allowed}')


def _duration_dict(value, policy):
    """``{'sec', 'nsec'}``; 0 (rmw's 'unspecified') is written as infinite, as DDS offers."""
    if isinstance(value, dict):
        try:
            nanoseconds = int(value['sec']) * 1_000_000_000 + int(value['nsec'])
        except (KeyError, TypeError, ValueError):
            raise ValueError(f'QoS {policy} {value!r} needs integer sec and nsec') from None
    else:
        nanoseconds = getattr(value, 'nanoseconds', value)
        if not isinstance(nanoseconds, int):
            raise ValueError(f'QoS {policy} {value!r} is not a duration')
    if nanoseconds < 0:
        raise ValueError(f'QoS {policy} {value!r} is negative')
    if nanoseconds == 0 or nanoseconds >= _INFINITE_NS:
        nanoseconds = _INFINITE_NS
    return {'sec': nanoseconds // 1_000_000_000, 'nsec': nanoseconds % 1_000_000_000}


def qos_profile_dict(profile=None):
    """
    Return an offered QoS profile as the dict rosbag2 version 9 writes.

    Parameters
    ----------
    profile : rclpy.qos.QoSProfile or dict or None
        A publisher's profile (``publisher.qos_profile`` or
        ``TopicEndpointInfo.qos_profile``), or a dict with the keys of :data:`DEFAULT_QOS`
        (missing keys take its values), or None for :data:`DEFAULT_QOS`.

    """
    if profile is None:
        return {k: (dict(v) if isinstance(v, dict) else v) for k, v in DEFAULT_QOS.items()}
    if isinstance(profile, dict):
        unknown = set(profile) - set(DEFAULT_QOS)
        if unknown:
            raise ValueError(f'unknown QoS keys {sorted(unknown)}; allowed: {list(DEFAULT_QOS)}')
        merged = dict(DEFAULT_QOS, **profile)

        def get(key):
            return merged[key]
    else:
        def get(key):
            return getattr(profile, key)
    depth = int(get('depth'))
    if depth < 0:
        raise ValueError(f'QoS depth {depth} is negative')
    return {
        'history': _policy_name(get('history'), _HISTORY, 'history'),
        'depth': depth,
        'reliability': _policy_name(get('reliability'), _RELIABILITY, 'reliability'),
        'durability': _policy_name(get('durability'), _DURABILITY, 'durability'),
        'deadline': _duration_dict(get('deadline'), 'deadline'),
        'lifespan': _duration_dict(get('lifespan'), 'lifespan'),
        'liveliness': _policy_name(get('liveliness'), _LIVELINESS, 'liveliness'),
        'liveliness_lease_duration': _duration_dict(
            get('liveliness_lease_duration'), 'liveliness_lease_duration'),
        'avoid_ros_namespace_conventions': bool(get('avoid_ros_namespace_conventions')),
    }


_YAML_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)
_YAML_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)


def _dump_yaml(data):
    return yaml.dump(data, Dumper=_YAML_DUMPER, sort_keys=False, default_flow_style=False)


def _load_yaml(text):
    return yaml.load(text, Loader=_YAML_LOADER)


# --------------------------------------------------------------------------------------------
# Writing


def _write_fd(fd, data):
    """Write to a file descriptor; the single place where bag bytes reach the file."""
    return os.write(fd, data)


@functools.lru_cache(maxsize=None)
def _serializer():
    from rclpy.serialization import serialize_message
    return serialize_message


def serialize(message):
    """Return the CDR bytes of an rclpy message (rclpy's own serializer)."""
    return _serializer()(message)


class _DurableFile:
    """
    Unbuffered output for the MCAP writer that knows the last complete record.

    Every ``write`` call of the MCAP writer carries whole records, so ``offset`` (the end of
    the last fully written call) is always a record boundary.  After a failed write nothing
    more is written until ``truncate`` cuts the file back to a boundary.
    """

    def __init__(self, path, fsync=True):
        self.path = Path(path)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._fsync = fsync
        self.offset = 0
        self.failure = None

    def write(self, data):
        if self.failure is not None:
            raise OSError(self.failure.errno, f'earlier write failed: {self.failure}')
        view = memoryview(data)
        written = 0
        try:
            while written < len(view):
                written += _write_fd(self._fd, view[written:])
        except OSError as exc:
            self.failure = exc
            raise
        self.offset += written
        return written

    def tell(self):
        return self.offset

    def flush(self):
        """Nothing is buffered here; see :meth:`sync`."""

    def sync(self):
        if self._fsync and self._fd is not None:
            os.fsync(self._fd)

    def truncate(self, offset):
        """Cut the file to a record boundary and allow writing again from there."""
        os.ftruncate(self._fd, offset)
        os.lseek(self._fd, offset, os.SEEK_SET)
        self.offset = offset
        self.failure = None

    def close(self):
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)


class _Topic:
    __slots__ = ('name', 'type', 'qos', 'qos_yaml', 'type_hash', 'message_encoding',
                 'channel_id', 'count', 'sequence', 'cls')

    def __init__(self, name, type_name, qos, qos_yaml, type_hash, message_encoding,
                 channel_id):
        self.name = name
        self.type = type_name
        self.qos = qos
        self.qos_yaml = qos_yaml
        self.type_hash = type_hash
        self.message_encoding = message_encoding
        self.channel_id = channel_id
        self.count = 0
        self.sequence = 0
        self.cls = None


def _write_error(action, path, exc):
    code = getattr(exc, 'errno', None)
    reason = exc.strerror if getattr(exc, 'strerror', None) else str(exc)
    return BagWriteError(f'{action} {path}: {reason}', errno=code)


def _compression(name):
    if name is None:
        name = 'zstd' if zstandard is not None else 'none'
    choices = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
               'none': CompressionType.NONE}
    if name not in choices:
        raise ValueError(f'compression {name!r} is not one of {sorted(choices)}')
    return choices[name]


class BagWriter:
    """
    Write a rosbag2 (Jazzy, metadata version 9) bag directory with one MCAP file.

    Parameters
    ----------
    path : str or Path
        The bag directory to create; it must not exist or be empty.  The MCAP file is
        ``<path>/<dirname>_0.mcap``.
    chunk_size : int
        Uncompressed bytes after which the open chunk is written, >= 1024.
    flush_period : float
        Wall-clock seconds after which the open chunk is written and the file fsynced,
        > 0.  With ``chunk_size`` it bounds what a crash loses (see the module docstring).
    compression : {'zstd', 'lz4', 'none'} or None
        Chunk compression; None is zstd when ``zstandard`` is installed.
    fsync : bool
        fsync the file at every flush (protects against power loss, not only SIGKILL).
    clock : callable
        Monotonic wall clock in seconds for the flush period (tests inject one).
    file_name, exist_ok, metadata_file :
        Used by :func:`salvage` to rewrite a file inside an existing directory, with or
        without writing ``metadata.yaml`` next to it.

    Examples
    --------
    >>> with BagWriter('bags/run1') as bag:  # doctest: +SKIP
    ...     bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    ...     bag.write('/joint_states', msg, time.time_ns())

    """

    def __init__(self, path, *, chunk_size=DEFAULT_CHUNK_SIZE,
                 flush_period=DEFAULT_FLUSH_PERIOD, compression=None, fsync=True,
                 clock=time.monotonic, custom_data=None, file_name=None, exist_ok=False,
                 metadata_file=True):
        if not isinstance(chunk_size, int) or chunk_size < 1024:
            raise ValueError(f'chunk_size {chunk_size!r} must be an integer >= 1024 bytes')
        if not flush_period > 0:
            raise ValueError(f'flush_period {flush_period!r} must be > 0 s')
        self.path = Path(path)
        self.flush_period = float(flush_period)
        self.custom_data = dict(custom_data or {})
        self._metadata_file = metadata_file
        self._clock = clock
        self._topics: Dict[str, _Topic] = {}
        self._topics_tried = {}
        self._schemas: Dict[str, int] = {}
        self._schema_data = {}
        # Messages handed to the MCAP writer since its last complete chunk on disk, kept so a
        # failed chunk write loses nothing when the bag is closed after the failure.
        self._pending = []
        self._recoverable = True  # False for the rewriting writer of a recovery
        self._closed = False
        self._failure: Optional[BagWriteError] = None
        self._start_ns: Optional[int] = None
        self._end_ns: Optional[int] = None
        self.message_count = 0
        compression_type = _compression(compression)
        if self.path.exists() and not exist_ok and (
                not self.path.is_dir() or any(self.path.iterdir())):
            raise BagExistsError(f'bag directory {self.path} already exists and is not empty')
        self.mcap_path = self.path / (file_name or f'{self.path.name}_0.mcap')
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._file = _DurableFile(self.mcap_path, fsync=fsync)
        except OSError as exc:
            raise _write_error('cannot create bag', self.mcap_path, exc) from exc
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=compression_type)
        self._consistent_offset = 0
        self._last_flush = clock()
        try:
            self._mcap.start(profile=PROFILE, library=f'crane_absorber; mcap {mcap.__version__}'
                             if hasattr(mcap, '__version__') else 'crane_absorber')
        except OSError as exc:
            self._file.close()
            raise _write_error('cannot write', self.mcap_path, exc) from exc
        self._consistent_offset = self._file.offset

    # -- context manager -------------------------------------------------------------------

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, traceback):
        self.close()

    # -- properties --------------------------------------------------------------------------

    @property
    def closed(self):
        """True once :meth:`close` ran."""
        return self._closed

    @property
    def failed(self):
        """The :class:`BagWriteError` that stopped writing, or None."""
        return self._failure

    @property
    def bytes_written(self):
        """Bytes of the MCAP file on disk (complete records only)."""
        return self._file.offset

    @property
    def topics(self):
        """``{topic: message count}`` written so far."""
        return {t.name: t.count for t in self._topics.values()}

    def has_topic(self, name):
        """True if ``name`` is registered."""
        return name in self._topics

    # -- topics ------------------------------------------------------------------------------

    def add_topic(self, name, msg_type, qos_profiles=None, type_hash=None):
        """
        Register a topic; registering it again with the same type is a no-op.

        Parameters
        ----------
        name : str
            Topic name as recorded, e.g. ``'/crane/joint_states'``.
        msg_type : str or message class
            ``'pkg/msg/Type'`` or the rclpy message class.
        qos_profiles : sequence of (rclpy.qos.QoSProfile or dict), or one of them, or None
            The offered profiles (one per publisher); None is :data:`DEFAULT_QOS`.
        type_hash : str or None
            ``RIHS01_...``; None looks it up in the installed type description.

        """
        self._check_writable()
        type_name = normalize_type_name(msg_type)
        if not isinstance(name, str) or not name:
            raise TopicError(f'topic name {name!r} must be a non-empty string')
        existing = self._topics.get(name)
        if existing is not None:
            if existing.type != type_name:
                raise TopicError(
                    f'topic {name!r} is registered as {existing.type}, not {type_name}')
            return
        if qos_profiles is None:
            profiles = [qos_profile_dict()]
        elif isinstance(qos_profiles, (list, tuple)):
            profiles = [qos_profile_dict(p) for p in qos_profiles]
        else:
            profiles = [qos_profile_dict(qos_profiles)]
        if type_hash is None:
            type_hash = type_description_hash(type_name)
        definition = None
        if type_name not in self._schemas:
            definition = message_definition(type_name).encode('utf-8')
        self._register(name, type_name, SCHEMA_ENCODING, definition,
                       _dump_yaml(profiles).rstrip('\n'), str(type_hash), MESSAGE_ENCODING,
                       profiles)

    def _add_raw_topic(self, name, type_name, schema_encoding, schema_data, qos_yaml,
                       type_hash, message_encoding=MESSAGE_ENCODING):
        """Register a topic from another file's records, as :func:`salvage` does."""
        try:
            profiles = _load_yaml(qos_yaml) if qos_yaml else []
        except yaml.YAMLError:
            profiles = []
        if not isinstance(profiles, list):
            profiles = []
        self._register(name, type_name, schema_encoding, schema_data, qos_yaml, type_hash,
                       message_encoding, profiles)

    def _register(self, name, type_name, schema_encoding, schema_data, qos_yaml, type_hash,
                  message_encoding, profiles):
        before = self._file.offset
        try:
            schema_id = self._schemas.get(type_name)
            if schema_id is None:
                schema_id = self._mcap.register_schema(
                    name=type_name, encoding=schema_encoding, data=schema_data)
                self._schemas[type_name] = schema_id
                self._schema_data[type_name] = (schema_encoding, schema_data)
            channel_id = self._mcap.register_channel(
                topic=name, message_encoding=message_encoding, schema_id=schema_id,
                metadata={'offered_qos_profiles': qos_yaml, 'topic_type_hash': type_hash})
        except OSError as exc:  # a full chunk may be written while registering
            raise self._fail(exc) from exc
        finally:
            self._topics_tried.setdefault(name, (type_name, profiles, qos_yaml, type_hash,
                                                 message_encoding))
        self._chunk_written_since(before)
        self._topics[name] = _Topic(name, type_name, profiles, qos_yaml, type_hash,
                                    message_encoding, channel_id)

    # -- messages ----------------------------------------------------------------------------

    def write(self, topic, message, log_time_ns, publish_time_ns=None, sequence=None):
        """
        Append one message.

        Parameters
        ----------
        topic : str
            A topic registered with :meth:`add_topic`.
        message : rclpy message or bytes
            A message of the topic's type (serialised here, CDR) or its serialised bytes.
        log_time_ns : int
            Receive time, ns since the epoch (or of the sim clock), >= 0.
        publish_time_ns : int or None
            Publish time; None is ``log_time_ns``.
        sequence : int or None
            Publisher sequence number; None counts the topic's messages from 1.

        Raises
        ------
        TopicError
            The topic is not registered.
        BagWriteError
            The file cannot be written; nothing more will be, see :meth:`close`.

        """
        self._check_writable()
        entry = self._topics.get(topic)
        if entry is None:
            raise TopicError(f'topic {topic!r} is not registered; call add_topic first')
        if not isinstance(log_time_ns, int) or log_time_ns < 0:
            raise ValueError(f'log_time_ns {log_time_ns!r} must be an integer >= 0 ns')
        if isinstance(message, (bytes, bytearray, memoryview)):
            data = bytes(message)
        else:
            if type(message) is not entry.cls:
                if type_name_of(message) != entry.type:
                    raise TopicError(
                        f'topic {topic!r} carries {entry.type}, not {type_name_of(message)}')
                entry.cls = type(message)
            data = _serializer()(message)
        entry.sequence = entry.sequence + 1 if sequence is None else int(sequence)
        # Counted before the MCAP writer sees it: after a failed chunk write the message is
        # still in the open chunk, and a successful close writes it.
        entry.count += 1
        self.message_count += 1
        self._start_ns = log_time_ns if self._start_ns is None else min(self._start_ns,
                                                                        log_time_ns)
        self._end_ns = log_time_ns if self._end_ns is None else max(self._end_ns, log_time_ns)
        publish_time_ns = log_time_ns if publish_time_ns is None else publish_time_ns
        self._pending.append((topic, data, log_time_ns, publish_time_ns, entry.sequence))
        before = self._file.offset
        try:
            self._mcap.add_message(
                channel_id=entry.channel_id, log_time=log_time_ns, data=data,
                publish_time=publish_time_ns, sequence=entry.sequence)
        except OSError as exc:
            raise self._fail(exc) from exc
        self._chunk_written_since(before)
        if self._clock() - self._last_flush >= self.flush_period:
            self.flush()

    def _chunk_written_since(self, offset):
        """A chunk holds every message handed over before it: forget them once on disk."""
        if self._file.offset != offset:
            self._pending.clear()
            self._consistent_offset = self._file.offset

    def flush_if_due(self):
        """Close the open chunk if ``flush_period`` has elapsed; True if it did."""
        if self._closed or self._failure is not None:
            return False
        now = self._clock()
        if now - self._last_flush < self.flush_period:
            return False
        if not self._pending:
            self._last_flush = now
            return False
        self.flush()
        return True

    def flush(self):
        """Write the open chunk now and fsync: everything written so far survives a crash."""
        self._check_writable()
        try:
            _close_chunk(self._mcap)
            self._file.sync()
        except OSError as exc:
            raise self._fail(exc) from exc
        self._pending.clear()
        self._consistent_offset = self._file.offset
        self._last_flush = self._clock()

    # -- closing -----------------------------------------------------------------------------

    def close(self):
        """
        Finish the MCAP (summary, footer) and write ``metadata.yaml``; idempotent.

        After a write failure the file is cut back to its last complete chunk and rewritten
        with the messages handed over since (a renamed copy is written, then replaces it).
        If that fails too (the disk is still full) the cut file is left for :func:`salvage`
        and :class:`BagWriteError` is raised.
        """
        if self._closed:
            return
        self._closed = True
        if self._failure is None:
            try:
                self._mcap.add_metadata('rosbag2', {
                    'serialized_metadata': _dump_yaml(self._metadata()).rstrip('\n'),
                    'ROS_DISTRO': ROS_DISTRO})
                self._mcap.finish()
                self._file.sync()
            except OSError as exc:
                self._fail(exc)
        if self._failure is None:
            self._file.close()
            if self._metadata_file:
                write_metadata(self.path, self._metadata())
            return
        if not self._recoverable:
            self._file.close()
            raise self._failure
        self._recover()

    def _recover(self):
        """Rewrite the bag from its complete chunks plus the pending messages."""
        try:
            self._file.truncate(self._consistent_offset)
        except OSError:
            pass  # the scan below stops at the first incomplete record anyway
        self._file.close()
        try:
            _, channels, messages, _, _, _, _ = _scan_records(self.mcap_path)
        except OSError as exc:
            raise _write_error('cannot read back', self.mcap_path, exc) from exc
        names = {channel_id: channel.topic for channel_id, channel in channels.items()}
        recovered = [(names[m.channel_id], m.data, m.log_time, m.publish_time, m.sequence)
                     for m in messages if m.channel_id in names]
        topics = []
        for name, (type_name, _, qos_yaml, type_hash, encoding) in self._topics_tried.items():
            schema_encoding, schema_data = self._schema_data.get(type_name, (None, None))
            if schema_data is not None:
                topics.append((name, type_name, schema_encoding, schema_data, qos_yaml,
                               type_hash, encoding))
        try:
            _replace_with_rewrite(self.mcap_path, topics, recovered + self._pending,
                                  self._metadata_file, keep_original=False,
                                  custom_data=self.custom_data)
        except BagError as exc:
            raise BagWriteError(
                f'{self._failure}; closing again failed too ({exc}); {self.mcap_path} keeps '
                f'its complete chunks: run salvage on {self.path} once the disk has room',
                errno=self._failure.errno) from exc

    def _metadata(self):
        start = self._start_ns or 0
        duration = (self._end_ns - self._start_ns) if self._start_ns is not None else 0
        return _bag_metadata(
            [self.mcap_path.name], start, duration,
            [(t.name, t.type, t.qos, t.type_hash, t.count) for t in self._topics.values()],
            self.custom_data)

    def _check_writable(self):
        if self._closed:
            raise BagWriteError(f'bag {self.path} is closed')
        if self._failure is not None:
            raise BagWriteError(f'bag {self.path} stopped writing after: {self._failure}',
                                errno=self._failure.errno)

    def _fail(self, exc):
        """Remember a write failure and cut the file back to its last complete record."""
        self._failure = _write_error('cannot write', self.mcap_path, exc)
        self._cut_to_last_record()
        return self._failure

    def _cut_to_last_record(self):
        try:
            self._file.truncate(self._file.offset)
        except OSError:
            pass  # the file stays longer than its last record; salvage skips the tail


def _close_chunk(writer):
    """
    Write the MCAP writer's open chunk, if it holds messages.

    ``mcap`` >= 1.2 has the public ``Writer.flush``; older versions only have the private
    ``Writer.__finalize_chunk`` (name-mangled), which is used where ``flush`` is missing.
    """
    if hasattr(writer, 'flush'):
        writer.flush()
    elif hasattr(writer, '_Writer__finalize_chunk'):  # pragma: no cover - old mcap
        writer._Writer__finalize_chunk()
    else:  # pragma: no cover - unknown mcap
        raise BagError('this mcap version can neither flush nor finalize a chunk; the crash '
                       'bound then is chunk_size bytes only')


def _bag_metadata(files, start_ns, duration_ns, topics, custom_data=None):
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
            stream.write(_dump_yaml({'rosbag2_bagfile_information': information}))
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except OSError as exc:
        try:
            temporary.unlink()
        except OSError:
            pass
        raise _write_error('cannot write', path, exc) from exc


# --------------------------------------------------------------------------------------------
# Reading


class TopicInfo(NamedTuple):
    """A recorded topic."""

    name: str
    type: str
    message_count: int
    serialization_format: str
    offered_qos_profiles: List[Dict[str, Any]]
    type_description_hash: str


class BagMessage(NamedTuple):
    """One recorded message; ``message`` is deserialised, or bytes when read raw."""

    topic: str
    type: str
    log_time_ns: int
    message: Any


def _file_has_footer(path):
    try:
        size = path.stat().st_size
        if size < len(_MAGIC):
            raise CorruptBagError(f'{path} is not an MCAP file: only {size} bytes')
        with open(path, 'rb') as stream:
            if stream.read(len(_MAGIC)) != _MAGIC:
                raise CorruptBagError(f'{path} is not an MCAP file: bad magic')
            if size < 2 * len(_MAGIC) + _FOOTER_RECORD_SIZE:
                return False
            stream.seek(-(len(_MAGIC) + _FOOTER_RECORD_SIZE), os.SEEK_END)
            tail = stream.read()
    except OSError as exc:
        raise BagError(f'cannot read {path}: {exc.strerror or exc}') from None
    return tail[-len(_MAGIC):] == _MAGIC and tail[0] == 0x02


def _resolve_mcap(path):
    """Return ``(bag directory or None, mcap file, metadata path or None)``."""
    path = Path(path)
    if not path.exists():
        raise BagNotFoundError(f'no bag at {path}')
    if path.is_file():
        if path.name == METADATA_FILE:
            return _resolve_mcap(path.parent)
        return None, path, None
    metadata = path / METADATA_FILE
    if metadata.is_file():
        information = _load_metadata(metadata)
        files = information.get('relative_file_paths') or []
        if len(files) != 1:
            raise UnsupportedBagError(
                f'{metadata} lists {len(files)} files; only single-file bags are supported')
        mcap_path = path / files[0]
        if not mcap_path.is_file():
            raise CorruptMetadataError(f'{metadata} names {files[0]}, which does not exist')
        return path, mcap_path, metadata
    candidates = sorted(path.glob('*.mcap'))
    if not candidates:
        raise BagNotFoundError(f'{path} holds neither {METADATA_FILE} nor an .mcap file')
    if len(candidates) > 1:
        raise UnsupportedBagError(
            f'{path} has no {METADATA_FILE} and {len(candidates)} .mcap files; open one file')
    return path, candidates[0], None


def _load_metadata(path):
    try:
        document = _load_yaml(path.read_text(encoding='utf-8'))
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


class BagReader:
    """
    Read a bag written by :class:`BagWriter`, ``ros2 bag record`` or any ros2 MCAP.

    Use :func:`open_bag`.  Attributes: ``path`` (the argument), ``mcap_path``,
    ``metadata_path`` (None when reading without ``metadata.yaml``), ``metadata`` (the
    ``rosbag2_bagfile_information`` mapping or None).
    """

    def __init__(self, path, require_metadata=False):
        self.path = Path(path)
        self.directory, self.mcap_path, self.metadata_path = _resolve_mcap(self.path)
        if require_metadata and self.metadata_path is None:
            raise MissingMetadataError(
                f'{self.path} has no {METADATA_FILE}: the recording was not closed; '
                f'run salvage on it')
        self.metadata = (_load_metadata(self.metadata_path)
                         if self.metadata_path is not None else None)
        if not _file_has_footer(self.mcap_path):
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
        except _DAMAGED_INPUT_ERRORS as exc:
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
                profiles = _load_yaml(qos) if qos else []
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
    def message_count(self):
        """Number of messages in the MCAP file."""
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
            except _DAMAGED_INPUT_ERRORS as exc:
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


# --------------------------------------------------------------------------------------------
# Salvage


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


def _scan_records(path):
    """
    Read the complete records of a possibly truncated MCAP.

    Returns ``(schemas, channels, messages, metadata, chunks, skipped, note)``; messages are
    in file order.  Reading stops at the first incomplete or invalid record.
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
            except _DAMAGED_INPUT_ERRORS as exc:
                note = f'stopped at byte {stream.tell()}: {exc or type(exc).__name__}'
                break
            if isinstance(record, Chunk):
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except _DAMAGED_INPUT_ERRORS:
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
            if isinstance(record, Footer):
                break
    return schemas, channels, messages, metadata, chunks, skipped, note


def _rewrite(mcap_path, topics, messages, metadata_file, custom_data=None):
    """
    Write a finished MCAP at ``mcap_path`` (must not exist); return topic counts.

    ``topics`` holds ``(name, type, schema encoding, schema data, QoS YAML, type hash,
    message encoding)``; ``messages`` ``(topic, data, log time, publish time, sequence)``.
    """
    writer = BagWriter(mcap_path.parent, file_name=mcap_path.name, exist_ok=True,
                       metadata_file=metadata_file, flush_period=3600.0,
                       custom_data=custom_data)
    writer._recoverable = False
    try:
        for name, type_name, schema_encoding, schema_data, qos_yaml, type_hash, encoding \
                in topics:
            writer._add_raw_topic(name, type_name, schema_encoding, schema_data, qos_yaml,
                                  type_hash, encoding)
        for topic, data, log_time, publish_time, sequence in messages:
            writer.write(topic, data, log_time, publish_time, sequence)
    finally:
        writer.close()
    return writer.topics


def _replace_with_rewrite(mcap_path, topics, messages, metadata_file, keep_original,
                          custom_data=None):
    """Move ``mcap_path`` to ``<name>.corrupt``, rewrite it; restore it if that fails."""
    original = mcap_path.with_name(mcap_path.name + CORRUPT_SUFFIX)
    if original.exists():
        raise BagExistsError(
            f'{original} already exists (an earlier salvage?); move it away and retry')
    try:
        os.replace(mcap_path, original)
    except OSError as exc:
        raise _write_error('cannot rename', mcap_path, exc) from exc
    try:
        counts = _rewrite(mcap_path, topics, messages, metadata_file, custom_data)
    except BagError:
        try:
            mcap_path.unlink()
        except FileNotFoundError:
            pass
        os.replace(original, mcap_path)
        raise
    if not keep_original:
        original.unlink()
    return counts, (original if keep_original else None)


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
    keep_original : bool
        Keep the damaged file as ``<file>.corrupt`` (default) or delete it after success.

    Raises
    ------
    BagError
        Nothing could be recovered, or the input is not an MCAP recording.

    """
    path = Path(path)
    if not path.exists():
        raise BagNotFoundError(f'no bag at {path}')
    if path.is_dir():
        candidates = sorted(path.glob('*.mcap'))
        if not candidates:
            raise BagNotFoundError(f'{path} holds no .mcap file to salvage')
        if len(candidates) > 1:
            raise UnsupportedBagError(
                f'{path} holds {len(candidates)} .mcap files; salvage them one at a time')
        mcap_path, directory = candidates[0], path
    else:
        mcap_path, directory = path, path.parent
        if len(list(directory.glob('*.mcap'))) > 1:
            directory = None  # not a bag directory of its own: write no metadata.yaml
    metadata_wanted = directory is not None

    if _file_has_footer(mcap_path):
        with BagReader(mcap_path) as reader:
            topics = reader.topics
            start, end = reader.start_time_ns, reader.end_time_ns
        counts = {name: info.message_count for name, info in topics.items()}
        if not metadata_wanted or (directory / METADATA_FILE).is_file():
            return SalvageReport(mcap_path, None, sum(counts.values()), 0, 0, counts,
                                 'already-complete', 'the MCAP file is finished')
        write_metadata(directory, _bag_metadata(
            [mcap_path.name], start, end - start,
            [(t.name, t.type, t.offered_qos_profiles, t.type_description_hash,
              t.message_count) for t in topics.values()]))
        return SalvageReport(mcap_path, None, sum(counts.values()), 0, 0, counts,
                             'metadata-written', f'wrote {METADATA_FILE} from the MCAP summary')

    schemas, channels, messages, _, chunks, skipped, note = _scan_records(mcap_path)
    if not channels:
        raise CorruptBagError(
            f'{mcap_path} holds no complete chunk with a channel; nothing can be recovered '
            f'({note})')
    topics = []
    names = {}
    for channel_id, channel in sorted(channels.items()):
        schema = schemas.get(channel.schema_id)
        if schema is None:
            continue
        names[channel_id] = channel.topic
        topics.append((channel.topic, schema.name, schema.encoding, schema.data,
                       channel.metadata.get('offered_qos_profiles', ''),
                       channel.metadata.get('topic_type_hash', ''), channel.message_encoding))
    recovered = ((names[m.channel_id], m.data, m.log_time, m.publish_time, m.sequence)
                 for m in messages if m.channel_id in names)
    counts, original = _replace_with_rewrite(mcap_path, topics, recovered, metadata_wanted,
                                             keep_original)
    return SalvageReport(mcap_path, original, sum(counts.values()), chunks, skipped, counts,
                         'rewritten', note)

