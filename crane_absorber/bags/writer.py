"""
Crash-safe writing of rosbag2 (Jazzy, metadata version 9) bags in MCAP.

A bag is a directory ``<name>/`` holding ``metadata.yaml`` and ``<name>_0.mcap``, the layout
``ros2 bag record -s mcap`` produces, so ``ros2 bag info/play``, Foxglove, PlotJuggler and the
``rosbags`` library open it:

* profile ``ros2``; one schema per type (:mod:`crane_absorber.bags.schema`);
* one channel per topic, messages in ``cdr``, channel metadata ``offered_qos_profiles`` (the
  YAML list of QoS profiles as a string, :mod:`crane_absorber.bags.qos`) and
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
Everything before is in complete chunks that :func:`~crane_absorber.bags.salvage` turns back
into a finished bag.

While it writes, :class:`BagWriter` holds an exclusive ``flock`` on ``<file>.mcap.lock`` next to
the file (:mod:`crane_absorber.bags.lock`), released by the kernel however the process ends;
:func:`~crane_absorber.bags.salvage` refuses a bag whose lock is held, and a clean close
removes the lock file.

Write failures (``ENOSPC``, ``EIO`` ...) never leave a half record behind: the file is cut back
to its last complete record and nothing more is written.  :meth:`BagWriter.close` then tries
once to finish the bag properly, rewriting the complete chunks plus the messages of the chunk
that failed; if that fails too (the disk is still full) the file stays a clean prefix for
:func:`~crane_absorber.bags.salvage`.
"""

import errno
import os
from pathlib import Path
import shutil
import time
from typing import Dict, Optional

from crane_absorber.bags import lock as bag_lock
from crane_absorber.bags.metadata import (
    bag_metadata, dump_yaml, load_metadata, load_yaml, METADATA_FILE, ROS_DISTRO,
    write_metadata,
)
from crane_absorber.bags.qos import qos_profile_dict
from crane_absorber.bags.records import (
    recovered_messages, scan_records, scanned_topics, write_error, zstandard,
)
from crane_absorber.bags.schema import (
    message_definition, MESSAGE_ENCODING, normalize_type_name, PROFILE, SCHEMA_ENCODING,
    serializer, type_description_hash, type_name_of,
)
from crane_absorber.errors import BagError, BagExistsError, BagOptionError, BagWriteError
from crane_absorber.errors import TopicError
import mcap
from mcap.writer import CompressionType, Writer
import yaml

#: Uncompressed bytes after which a chunk is closed: about 1 s of the default telemetry
#: (JointState, four Float64 and PointStamped at 100 Hz, markers at 10 Hz, diagnostics at
#: 1 Hz: about 58 kB/s uncompressed, with MCAP record overhead).
DEFAULT_CHUNK_SIZE = 64 * 1024
#: Wall-clock seconds after which the open chunk is closed and the file fsynced.
DEFAULT_FLUSH_PERIOD = 1.0

CORRUPT_SUFFIX = '.corrupt'
"""Suffix of the damaged original that a rewrite keeps next to the new file."""


def write_fd(fd, data):
    """
    Write to a file descriptor; the single place where bag bytes reach the file.

    Tests replace it to simulate a full disk or an I/O error.
    """
    return os.write(fd, data)


def free_bytes(path):
    """
    Return the bytes free for an unprivileged writer on the file system holding ``path``.

    ``path`` need not exist: its nearest existing parent is asked.  Tests replace it to
    simulate an almost full disk.
    """
    path = Path(path).absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    stats = os.statvfs(path)
    return stats.f_bavail * stats.f_frsize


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
                written += write_fd(self._fd, view[written:])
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

    def deleted(self):
        """Return True if the file was unlinked (its bag directory deleted) while open."""
        if self._fd is None:
            return False
        try:
            return os.fstat(self._fd).st_nlink == 0
        except OSError:
            return False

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


def _compression(name):
    if name is None:
        name = 'zstd' if zstandard is not None else 'none'
    choices = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
               'none': CompressionType.NONE}
    if name not in choices:
        raise BagOptionError('compression', name, f'one of {sorted(choices)}')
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
        Used by :func:`rewrite_mcap` (salvage) to rewrite a file inside an existing
        directory, with or without writing ``metadata.yaml`` next to it.
    lock : bool
        Hold the bag's lock (``<file>.lock``, :mod:`crane_absorber.bags.lock`) from before
        the file exists until :meth:`close`, so that :func:`salvage` refuses the bag while
        this process writes it; False for the rewrites of a process that holds it already.

    Examples
    --------
    >>> with BagWriter('bags/run1') as bag:  # doctest: +SKIP
    ...     bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    ...     bag.write('/joint_states', msg, time.time_ns())

    """

    def __init__(self, path, *, chunk_size=DEFAULT_CHUNK_SIZE,
                 flush_period=DEFAULT_FLUSH_PERIOD, compression=None, fsync=True,
                 clock=time.monotonic, custom_data=None, file_name=None, exist_ok=False,
                 metadata_file=True, lock=True):
        if not isinstance(chunk_size, int) or chunk_size < 1024:
            raise BagOptionError('chunk_size', chunk_size, 'an integer >= 1024 bytes')
        if not flush_period > 0:
            raise BagOptionError('flush_period', flush_period, 'a number > 0 s')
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
        self._created_dir = False
        self._file = None
        self._lock = None
        try:
            self._create_file(fsync, lock)
        except OSError as exc:
            self._remove_leftovers()
            raise write_error('cannot create bag', self.mcap_path, exc) from exc
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=compression_type)
        self._consistent_offset = 0
        self._durable_count = 0  # messages in complete records on disk
        self._finished = False
        self._last_flush = clock()
        try:
            library = (f'crane_absorber; mcap {mcap.__version__}'
                       if hasattr(mcap, '__version__') else 'crane_absorber')
            self._mcap.start(profile=PROFILE, library=library)
        except OSError as exc:
            self._file.close()
            self._remove_leftovers()
            raise write_error('cannot write', self.mcap_path, exc) from exc
        self._consistent_offset = self._file.offset

    def discard(self):
        """Close without finishing and remove what this writer created (a refused start)."""
        self._closed = True
        self._remove_leftovers()

    def _create_file(self, fsync, lock):
        """Create the directory (noting whether it is ours), the lock, the MCAP file."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.path.mkdir()
            self._created_dir = True
        except FileExistsError:
            if not self.path.is_dir():
                raise
        if lock:  # before the file: no moment with a file being written and no lock held
            self._lock = bag_lock.create(self.mcap_path)
        self._file = _DurableFile(self.mcap_path, fsync=fsync)

    def _remove_leftovers(self):
        """Remove the file and directory this writer created (nothing else); never raises."""
        if self._file is not None:
            self._file.close()
            try:
                self.mcap_path.unlink()
            except OSError:
                pass
        self._release_lock()
        if self._created_dir:
            try:
                self.path.rmdir()  # only if empty: never another writer's files
            except OSError:
                pass

    # -- context manager -------------------------------------------------------------------

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, traceback):
        self.close()

    # -- properties --------------------------------------------------------------------------

    @property
    def closed(self):
        """Return True once :meth:`close` ran."""
        return self._closed

    @property
    def failed(self):
        """Return the :class:`BagWriteError` that stopped writing, or None."""
        return self._failure

    @property
    def finished(self):
        """Return True once :meth:`close` finished the bag (footer, ``metadata.yaml``)."""
        return self._finished

    @property
    def messages_on_disk(self):
        """
        Messages that reached the file in complete records.

        Messages of the open chunk (handed to :meth:`write`, not yet written as a chunk) are
        not counted; after a successful :meth:`close` this is :attr:`message_count`.
        """
        return self._durable_count

    @property
    def bytes_written(self):
        """Bytes of the MCAP file on disk (complete records only)."""
        return self._file.offset

    @property
    def topics(self):
        """``{topic: message count}`` written so far."""
        return {t.name: t.count for t in self._topics.values()}

    def has_topic(self, name):
        """Return True if ``name`` is registered."""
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
                       dump_yaml(profiles).rstrip('\n'), str(type_hash), MESSAGE_ENCODING,
                       profiles)

    def _add_raw_topic(self, name, type_name, schema_encoding, schema_data, qos_yaml,
                       type_hash, message_encoding=MESSAGE_ENCODING):
        """Register a topic from another file's records, as :func:`salvage` does."""
        try:
            profiles = load_yaml(qos_yaml) if qos_yaml else []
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
            raise BagOptionError('log_time_ns', log_time_ns, 'an integer >= 0 ns')
        if isinstance(message, (bytes, bytearray, memoryview)):
            data = bytes(message)
        else:
            if type(message) is not entry.cls:
                if type_name_of(message) != entry.type:
                    raise TopicError(
                        f'topic {topic!r} carries {entry.type}, not {type_name_of(message)}')
                entry.cls = type(message)
            data = serializer()(message)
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
        """Forget the pending messages once a chunk (which holds them all) is on disk."""
        if self._file.offset != offset:
            self._pending.clear()
            self._consistent_offset = self._file.offset
            self._durable_count = self.message_count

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
        self._durable_count = self.message_count
        self._last_flush = self._clock()
        if self._file.deleted():
            raise self._deleted()

    def _deleted(self):
        """Fail for a file unlinked while open (its bag directory deleted): nothing is left."""
        self._failure = BagWriteError(
            f'{self.mcap_path} was deleted while recording (its bag directory removed?): '
            f'its {self.message_count} messages are lost; nothing is left to salvage',
            errno=errno.ENOENT)
        self._durable_count = 0
        return self._failure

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
        try:
            self._close()
        finally:
            self._release_lock()  # this process writes no more, whatever the outcome

    def _release_lock(self):
        if self._lock is not None:
            self._lock.release()

    def _close(self):
        self._closed = True
        if self._file.deleted():
            if self._failure is None or self._failure.errno != errno.ENOENT:
                self._deleted()
            self._file.close()
            raise self._failure
        if self._failure is None:
            try:
                self._mcap.add_metadata('rosbag2', {
                    'serialized_metadata': dump_yaml(self._metadata()).rstrip('\n'),
                    'ROS_DISTRO': ROS_DISTRO})
                self._mcap.finish()
                self._file.sync()
            except OSError as exc:
                self._fail(exc)
        if self._failure is None:
            self._file.close()
            if self._metadata_file:
                try:
                    write_metadata(self.path, self._metadata())
                except BagError as exc:
                    raise BagWriteError(
                        f'{exc}; {self.mcap_path} is finished: run salvage on {self.path} '
                        f'once the disk has room to add metadata.yaml',
                        errno=getattr(exc, 'errno', None)) from exc
            self._durable_count = self.message_count
            self._finished = True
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
            _, channels, messages, _, _, _, _ = scan_records(self.mcap_path)
        except OSError as exc:
            raise write_error('cannot read back', self.mcap_path, exc) from exc
        names = {channel_id: channel.topic for channel_id, channel in channels.items()}
        recovered = [*recovered_messages(names, messages), *self._pending]
        topics = []
        for name, (type_name, _, qos_yaml, type_hash, encoding) in self._topics_tried.items():
            schema_encoding, schema_data = self._schema_data.get(type_name, (None, None))
            if schema_data is not None:
                topics.append((name, type_name, schema_encoding, schema_data, qos_yaml,
                               type_hash, encoding))
        try:
            replace_with_rewrite(self.mcap_path, topics, recovered,
                                 self._metadata_file, keep_original=False,
                                 custom_data=self.custom_data)
        except BagError as exc:
            same = getattr(exc, 'errno', None) == self._failure.errno
            again = 'closing it failed the same way' if same else f'closing it failed ({exc})'
            if self._durable_count == 0:
                self._remove_leftovers()
                raise BagWriteError(
                    f'{self._failure}; {again}; no message had reached the disk, so the '
                    f'unusable bag {self.path} was removed', errno=self._failure.errno) from exc
            raise BagWriteError(
                f'{self._failure}; {again}; the file keeps the '
                f'{self._durable_count} messages of its complete chunks: run salvage on '
                f'{self.path} once the disk has room', errno=self._failure.errno
            ) from exc
        self._durable_count = self.message_count
        self._finished = True

    def _metadata(self):
        start = self._start_ns or 0
        duration = (self._end_ns - self._start_ns) if self._start_ns is not None else 0
        return bag_metadata(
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
        self._failure = write_error('cannot write', self.mcap_path, exc)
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


def rewrite_mcap(mcap_path, topics, messages, metadata_file, custom_data=None):
    """
    Write a finished MCAP at ``mcap_path`` (must not exist); return topic counts.

    ``topics`` holds ``(name, type, schema encoding, schema data, QoS YAML, type hash,
    message encoding)``; ``messages`` ``(topic, data, log time, publish time, sequence)``.
    """
    writer = BagWriter(mcap_path.parent, file_name=mcap_path.name, exist_ok=True,
                       metadata_file=metadata_file, flush_period=3600.0,
                       custom_data=custom_data, lock=False)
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


def replace_with_rewrite(mcap_path, topics, messages, metadata_file, keep_original,
                         custom_data=None):
    """Move ``mcap_path`` to ``<name>.corrupt``, rewrite it; restore it if that fails."""
    original = mcap_path.with_name(mcap_path.name + CORRUPT_SUFFIX)
    if original.exists():
        raise BagExistsError(
            f'{original} already exists (an earlier salvage?); move it away and retry')
    try:
        os.replace(mcap_path, original)
    except OSError as exc:
        raise write_error('cannot rename', mcap_path, exc) from exc
    try:
        counts = rewrite_mcap(mcap_path, topics, messages, metadata_file, custom_data)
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


def rewrite_in_place(mcap_path, custom_data=None):
    """
    Rewrite a finished MCAP under its own name, with ``metadata.yaml`` next to it.

    The messages, channels and schemas are kept; the embedded ``rosbag2`` record and
    ``metadata.yaml`` then name the file as it is now called (see :func:`move_bag`).
    """
    mcap_path = Path(mcap_path)
    schemas, channels, messages, _, _, _, _ = scan_records(mcap_path)
    topics, names = scanned_topics(schemas, channels)
    counts, _ = replace_with_rewrite(mcap_path, topics, recovered_messages(names, messages),
                                     True, keep_original=False, custom_data=custom_data)
    return counts


def move_bag(directory, target):
    """
    Move a finished bag directory to ``target`` and name its MCAP file after it.

    The file becomes ``<target>/<target name>_0.mcap``; it is rewritten (same messages) so
    that the ``rosbag2`` metadata record embedded in it names the new file, as
    ``metadata.yaml`` does.  Returns the new MCAP path.

    Raises
    ------
    BagError
        ``directory`` is not a finished single-file bag (exactly one ``.mcap`` and a
        ``metadata.yaml``).

    """
    directory, target = Path(directory), Path(target)
    mcap_files = list(directory.glob('*.mcap'))
    if len(mcap_files) != 1 or not (directory / METADATA_FILE).is_file():
        raise BagError(f'{directory} is not a finished bag (files: '
                       f'{sorted(p.name for p in directory.iterdir())})')
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(str(directory), str(target))
    new = target / f'{target.name}_0.mcap'
    (target / mcap_files[0].name).rename(new)
    information = load_metadata(target / METADATA_FILE)
    rewrite_in_place(new, custom_data=information.get('custom_data'))
    return new
