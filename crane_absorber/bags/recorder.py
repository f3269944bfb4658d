"""
Non-blocking recording of the simulator's messages into a crash-safe bag.

The node hands messages to :meth:`Recorder.record` from its timer.  ``record`` serialises the
message at once (CDR, about 10 us each; the caller may reuse or change the message object
afterwards) and puts the bytes in a bounded queue that feeds a writer thread owning the
:class:`~crane_absorber.bags.writer.BagWriter`.  ``record`` never blocks and never raises: when the
queue is full the message is dropped and counted; a message that cannot be serialised or has
the wrong type for its topic is rejected and counted.  A write error
(disk full, I/O error) stops the recording with state ``'error'`` and its message kept; the
bag written so far stays readable (closed properly where possible, else repaired by
``salvage``).

Typical use from a node::

    recorder = Recorder()
    recorder.add_topic(publisher.topic_name, 'sensor_msgs/msg/JointState', publisher.qos_profile)
    path = recorder.start('bags')           # raises BagError with a message on failure
    recorder.record(publisher.topic_name, msg, stamp_ns)  # from the timer, every step
    recorder.stats()                        # for diagnostics
    recorder.stop()                         # finishes the MCAP and metadata.yaml

Budget: a topic declared with a :class:`RecordBudget` (the node gives one to each command
topic it subscribes to) is stored at most at that rate, :data:`BUDGET_MESSAGES` messages and
:data:`BUDGET_BYTES` bytes per second by default, with a burst of one second of it; the excess
is not stored, counted per topic in ``budget_dropped`` (not in ``dropped``, which counts what
should have been stored). Topics without a budget (the node's own telemetry) are never held
back by one. The disk rate of a recording is then bounded by its telemetry and the budgets
whatever arrives on the command topics.

Crash bound: what :class:`~crane_absorber.bags.writer.BagWriter` states (at most ``flush_period``
seconds and ``chunk_size`` bytes of messages) plus the messages still queued, which the
writer thread drains within milliseconds at telemetry rates.
"""

import atexit
import datetime
import errno
from pathlib import Path
import queue
import re
import threading
import time
from typing import NamedTuple, Optional

from crane_absorber.bags import writer as bag_writer
from crane_absorber.bags.qos import qos_profile_dict
from crane_absorber.bags.schema import normalize_type_name, serialize, type_name_of
from crane_absorber.bags.writer import BagWriter, DEFAULT_CHUNK_SIZE, DEFAULT_FLUSH_PERIOD
from crane_absorber.errors import (  # noqa: F401 (RecorderError re-exported)
    BagError, BagExistsError, BagOptionError, BagWriteError, RecorderError, TopicError,
)

__all__ = ['Recorder', 'RecorderError', 'RecorderStats', 'RecordBudget', 'IDLE', 'RECORDING',
           'ERROR']

IDLE = 'idle'
RECORDING = 'recording'
ERROR = 'error'

DEFAULT_QUEUE_SIZE = 2000
#: Free bytes :meth:`Recorder.start` requires: four chunks, room for a few seconds of the
#: default telemetry and for finishing the bag (summary, footer, ``metadata.yaml``).
MIN_FREE_BYTES = 4 * DEFAULT_CHUNK_SIZE
_MAX_SUFFIX = 1000
_STOP = object()

BUDGET_MESSAGES = 1000
"""Messages per second a budgeted topic stores at most by default (10 a tick at 100 Hz)."""

BUDGET_BYTES = 256 * 1024
"""Serialised bytes per second a budgeted topic stores at most by default."""


class RecordBudget:
    """
    How much of one topic a recording stores: a token bucket of messages and bytes.

    Parameters
    ----------
    messages_per_s, bytes_per_s : float
        The rates stored at most, > 0.
    burst : float
        Seconds of those rates that may be stored at once after a quiet spell, > 0.
    clock : callable
        Monotonic clock, s (tests hand in their own).

    """

    def __init__(self, messages_per_s=BUDGET_MESSAGES, bytes_per_s=BUDGET_BYTES, burst=1.0,
                 clock=time.monotonic):
        for name, value in (('messages_per_s', messages_per_s), ('bytes_per_s', bytes_per_s),
                            ('burst', burst)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not value > 0 or value == float('inf'):
                raise BagOptionError(name, value, 'a finite number > 0')
        self.messages_per_s = float(messages_per_s)
        self.bytes_per_s = float(bytes_per_s)
        self.burst = float(burst)
        self.clock = clock
        self._messages = self.messages_per_s * self.burst
        self._bytes = self.bytes_per_s * self.burst
        self._last = clock()

    def _refill(self):
        now = self.clock()
        elapsed = max(now - self._last, 0.0)
        self._last = now
        self._messages = min(self._messages + elapsed * self.messages_per_s,
                             self.messages_per_s * self.burst)
        self._bytes = min(self._bytes + elapsed * self.bytes_per_s,
                          self.bytes_per_s * self.burst)

    def has_room(self):
        """Return True if a message may fit now (checked before serialising it)."""
        self._refill()
        return self._messages >= 1.0 and self._bytes > 0.0

    def admit(self, size):
        """Return True and count a message of ``size`` bytes if it fits, else False."""
        self._refill()
        if self._messages < 1.0 or self._bytes < size:
            return False
        self._messages -= 1.0
        self._bytes -= size
        return True


class RecorderStats(NamedTuple):
    """
    A snapshot of the recorder, for diagnostics.

    ``written`` counts messages that reached the MCAP file in complete chunks (after a
    clean finish: every message of the bag; after a failure: those a salvage recovers),
    ``buffered`` messages handed to the MCAP writer but still in its open chunk (at most
    ``chunk_size`` bytes or ``flush_period`` seconds of them), ``dropped`` messages lost
    because the queue was full or recording had failed, ``rejected`` messages that could not
    be serialised or had the wrong type (``last_error`` says why), ``bytes`` the bytes of
    complete records in the MCAP file, ``queued`` messages waiting for the writer thread,
    ``budget_dropped`` messages of budgeted topics not stored because they were over their
    :class:`RecordBudget`, ``budget_dropped_by_topic`` those counts as ``((topic, count),
    ...)``.
    """

    state: str
    path: Optional[str]
    written: int
    dropped: int
    rejected: int
    bytes: int  # noqa: A003 (public field name)
    queued: int
    last_error: str
    buffered: int = 0
    budget_dropped: int = 0
    budget_dropped_by_topic: tuple = ()


class _Session:
    """One recording: its queue, writer thread and counters."""

    def __init__(self, writer, queue_size):
        self.writer = writer
        self.queue = queue.Queue(maxsize=queue_size)
        self.accepting = True
        self.stopped = False
        self.error = ''
        self.dropped = 0
        self.rejected = 0
        self.rejection = ''
        self.over_budget = {}
        self.thread = None


class Recorder:
    """
    Record messages into a bag on a writer thread behind a bounded queue.

    Parameters
    ----------
    queue_size : int
        Messages the queue holds before ``record`` drops, >= 1 (default 2000, 10 s of the
        default telemetry).
    name_prefix : str
        Bags are named ``<name_prefix>_YYYYmmdd_HHMMSS`` from the local start time, with
        ``_1``, ``_2`` ... appended when that name is taken (also by another process starting
        at the same moment); characters other than letters, digits, ``-`` and ``_`` become
        ``_``.
    min_free_bytes : int
        :meth:`start` refuses to record when the file system has less room than this
        (default :data:`MIN_FREE_BYTES`), rather than leave a bag that cannot be finished.
    chunk_size, flush_period, compression :
        Passed to :class:`~crane_absorber.bags.writer.BagWriter`; they set the crash bound.
    writer_factory : callable
        ``writer_factory(path, **options)`` returning a BagWriter (tests inject faults).

    """

    def __init__(self, queue_size=DEFAULT_QUEUE_SIZE, name_prefix='crane_absorber', *,
                 chunk_size=DEFAULT_CHUNK_SIZE, flush_period=DEFAULT_FLUSH_PERIOD,
                 compression=None, writer_factory=BagWriter, min_free_bytes=None):
        if not isinstance(queue_size, int) or queue_size < 1:
            raise BagOptionError('queue_size', queue_size, 'an integer >= 1')
        self._queue_size = queue_size
        self._name_prefix = re.sub(r'[^A-Za-z0-9_-]', '_', str(name_prefix)).strip('_') or 'bag'
        self._min_free = MIN_FREE_BYTES if min_free_bytes is None else int(min_free_bytes)
        self._options = {'chunk_size': chunk_size, 'flush_period': flush_period,
                         'compression': compression}
        self._writer_factory = writer_factory
        self._topics = {}
        self._classes = {}  # topic -> message class seen and checked by record()
        self._recorded_types = {}  # topic -> type name of undeclared topics
        self._budgets = {}  # topic -> RecordBudget
        self._lock = threading.Lock()  # start/stop/add_topic; never held during I/O
        self._count_lock = threading.Lock()  # counters shared by producers
        self._session: Optional[_Session] = None
        self._last_path: Optional[Path] = None
        self._last_error = ''
        self._state = IDLE

    # -- topics ------------------------------------------------------------------------------

    def add_topic(self, name, msg_type, qos_profiles=None, type_hash=None, budget=None):
        """
        Declare a topic's type and offered QoS; call before its first :meth:`record`.

        ``budget``: a :class:`RecordBudget` of its own (one per topic), or None to store
        everything recorded on it.

        Topics persist across recordings.  A topic recorded without being declared is
        registered with its message's type and :data:`~crane_absorber.bags.qos.DEFAULT_QOS`.
        While recording, a declaration counts if the topic has not been recorded yet.
        """
        type_name = normalize_type_name(msg_type)
        if qos_profiles is None:
            profiles = None
        elif isinstance(qos_profiles, (list, tuple)):
            profiles = [qos_profile_dict(p) for p in qos_profiles]
        else:
            profiles = [qos_profile_dict(qos_profiles)]
        with self._lock:
            self._topics[name] = (type_name, profiles, type_hash)
            self._classes.pop(name, None)
            if budget is None:
                self._budgets.pop(name, None)
            else:
                self._budgets[name] = budget

    # -- recording ---------------------------------------------------------------------------

    def start(self, directory, name=None):
        """
        Start recording into a new bag ``<directory>/<name>``; return its path.

        Raises
        ------
        RecorderError
            Already recording.
        BagError
            The bag cannot be created (the state becomes ``'error'`` with the message).

        """
        with self._lock:
            if self._session is not None and self._state == RECORDING:
                raise RecorderError(f'already recording into {self._last_path}')
            self._join_session_locked()
            if name is None:
                stamp = datetime.datetime.now().strftime('%Y%m%d_%H%M%S')
                name = f'{self._name_prefix}_{stamp}'
            path = Path(directory) / name
            writer = None
            try:
                self._check_room(directory)
                path, writer = self._claim(Path(directory), name)
                for topic, (type_name, profiles, type_hash) in self._topics.items():
                    writer.add_topic(topic, type_name, profiles, type_hash)
            except (BagError, OSError, ValueError) as exc:
                if writer is not None:
                    writer.discard()
                self._state = ERROR
                self._last_error = f'cannot start recording in {path}: {exc}'
                raise BagWriteError(self._last_error,
                                    errno=getattr(exc, 'errno', None)) from exc
            session = _Session(writer, self._queue_size)
            session.thread = threading.Thread(
                target=self._run, args=(session,), name='crane_absorber_recorder', daemon=True)
            self._last_path = path
            self._last_error = ''
            self._state = RECORDING
            self._session = session
            session.thread.start()
            # Safety net: a normal interpreter exit finishes the bag even without stop().
            atexit.register(self.stop)
            return path

    def _check_room(self, directory):
        """Refuse to start on a file system with less than ``min_free_bytes`` free."""
        if self._min_free <= 0:
            return
        free = bag_writer.free_bytes(directory)
        if free < self._min_free:
            raise BagWriteError(
                f'only {free} bytes free in {directory}; recording needs at least '
                f'{self._min_free} bytes free to write and finish a bag',
                errno=errno.ENOSPC)

    def _claim(self, directory, name):
        """Create the writer of the first free name among ``name``, ``name_1`` ..."""
        for suffix in range(_MAX_SUFFIX):
            path = directory / (name if suffix == 0 else f'{name}_{suffix}')
            if path.exists():
                continue
            try:
                return path, self._writer_factory(path, **self._options)
            except BagExistsError:
                continue          # taken between the check and the creation
            except BagWriteError as exc:
                if exc.errno != errno.EEXIST:
                    raise
        raise BagExistsError(f'{directory / name} and its {_MAX_SUFFIX - 1} suffixed names '
                             f'are all taken')

    def record(self, topic, msg, stamp_ns):
        """
        Serialise one message and queue it for the bag; never blocks, never raises.

        Parameters
        ----------
        topic : str
            Topic name as it should appear in the bag (fully qualified, e.g.
            ``publisher.topic_name``).
        msg : rclpy message or bytes
            The message (serialised here, so the caller may reuse it), or CDR bytes of a
            topic declared with :meth:`add_topic`.
        stamp_ns : int
            Log time, ns (sim or wall clock, as the node publishes it), >= 0.

        Returns
        -------
        bool
            True if queued; False if not recording, dropped, over the topic's budget or
            rejected (each counted).

        """
        session = self._session
        if session is None or session.stopped:
            return False
        if session.accepting:
            budget = self._budgets.get(topic)
            if budget is not None and not budget.has_room():
                self._count_over_budget(session, topic)
                return False
            try:
                data = self._serialize(topic, msg, stamp_ns)
            except (BagError, TypeError, ValueError, RuntimeError) as exc:
                with self._count_lock:
                    session.rejected += 1
                    session.rejection = f'rejected a message on {topic!r}: {exc}'
                return False
            if budget is not None and not budget.admit(len(data)):
                self._count_over_budget(session, topic)
                return False
            try:
                session.queue.put_nowait((topic, data, stamp_ns))
                return True
            except queue.Full:
                pass
        with self._count_lock:
            session.dropped += 1
        return False

    def _count_over_budget(self, session, topic):
        with self._count_lock:
            session.over_budget[topic] = session.over_budget.get(topic, 0) + 1

    def _serialize(self, topic, msg, stamp_ns):
        if not isinstance(stamp_ns, int) or stamp_ns < 0:
            raise BagOptionError('stamp_ns', stamp_ns, 'an integer >= 0 ns')
        declared = self._topics.get(topic)
        if isinstance(msg, (bytes, bytearray)):
            if declared is None:
                raise TopicError(f'CDR bytes for {topic!r}, which was not declared with '
                                 f'add_topic')
            return bytes(msg)
        cls = type(msg)
        if self._classes.get(topic) is not cls:
            type_name = type_name_of(msg)
            expected = declared[0] if declared else self._recorded_types.get(topic)
            if expected is not None and expected != type_name:
                raise TopicError(f'topic {topic!r} carries {expected}, not {type_name}')
            if declared is None:
                self._recorded_types[topic] = type_name
            self._classes[topic] = cls
        return serialize(msg)

    def stop(self, timeout=10.0):
        """
        Finish the bag (MCAP summary and ``metadata.yaml``); return the final stats.

        Idempotent.  Waits up to ``timeout`` s for the writer thread to drain the queue.
        A recording that did not end whole (a write failure before or while closing, the
        bag deleted) keeps the state ``'error'`` and ``last_error`` the reason (with what
        is left and whether ``salvage`` can recover it) until the next :meth:`start`;
        a clean finish returns to ``'idle'``.
        """
        with self._lock:
            session = self._session
            if session is None:
                return self.stats()
            atexit.unregister(self.stop)
            session.accepting = False
            if session.thread.is_alive():
                try:
                    session.queue.put(_STOP, timeout=timeout)
                except queue.Full:
                    pass
                session.thread.join(timeout)
            if session.thread.is_alive():
                self._last_error = (f'writer thread did not finish within {timeout} s; '
                                    f'{self._last_path} may need salvage')
                self._state = ERROR
                return self.stats()
            session.stopped = True
            self._count_leftovers(session)
            self._state = ERROR if session.error else IDLE
            return self.stats()

    close = stop

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, traceback):
        self.stop()

    def stats(self):
        """Return a :class:`RecorderStats` snapshot; cheap, any thread."""
        session = self._session
        if session is None:
            return RecorderStats(self._state, None, 0, 0, 0, 0, 0, self._last_error)
        writer = session.writer
        on_disk = writer.messages_on_disk
        buffered = 0 if session.error else max(writer.message_count - on_disk, 0)
        with self._count_lock:
            over_budget = tuple(sorted(session.over_budget.items()))
        return RecorderStats(
            self._state, str(self._last_path), on_disk, session.dropped,
            session.rejected, writer.bytes_written, session.queue.qsize(),
            session.error or self._last_error or session.rejection, buffered,
            sum(count for _, count in over_budget), over_budget)

    @property
    def state(self):
        """``'idle'``, ``'recording'`` or ``'error'``."""
        return self._state

    # -- writer thread -----------------------------------------------------------------------

    def _join_session_locked(self):
        session = self._session
        if session is not None:
            session.accepting = False
            if session.thread.is_alive():
                try:
                    session.queue.put(_STOP, timeout=5.0)
                except queue.Full:
                    pass
                session.thread.join(5.0)
            session.stopped = True

    def _count_leftovers(self, session):
        """Count messages still queued when the writer thread ended as dropped."""
        with self._count_lock:
            while True:
                try:
                    item = session.queue.get_nowait()
                except queue.Empty:
                    break
                if item is not _STOP:
                    session.dropped += 1

    def _run(self, session):
        writer = session.writer
        wait = min(0.1, writer.flush_period / 4.0)
        try:
            while True:
                try:
                    item = session.queue.get(timeout=wait)
                except queue.Empty:
                    writer.flush_if_due()
                    continue
                if item is _STOP:
                    break
                topic, data, stamp_ns = item
                if not writer.has_topic(topic):
                    self._register_on_first_record(writer, topic)
                writer.write(topic, data, stamp_ns)
            writer.close()
        except (BagError, OSError, ValueError, TypeError) as exc:
            self._fail(session, exc)
        except Exception as exc:  # last resort: a dead thread must not look like recording
            self._fail(session, RecorderError(f'{type(exc).__name__}: {exc}'))

    def _register_on_first_record(self, writer, topic):
        declared = self._topics.get(topic)
        if declared is not None:
            writer.add_topic(topic, *declared)
        else:
            writer.add_topic(topic, self._recorded_types[topic])

    def _fail(self, session, exc):
        """Stop accepting, keep the message, close what was written as well as possible."""
        session.accepting = False
        writer = session.writer
        message = f'recording stopped: {exc}'
        if not writer.closed:
            try:
                writer.close()
            except BagError as close_exc:
                text = str(close_exc)     # it repeats the first failure's reason: say it once
                message = f'recording stopped: {text}' if text.startswith(str(exc)) else \
                    f'{message}; {text}'
        if writer.finished:
            message += (f'; the {writer.messages_on_disk} messages before it are in the '
                        f'finished bag {self._last_path}')
        self._count_leftovers(session)
        session.error = message
        self._last_error = message
        self._state = ERROR
