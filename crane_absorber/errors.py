"""
The one error tree of the package and the one set of value validators.

Everything the package raises on purpose derives from :class:`CraneAbsorberError`; a caller
that wants "any refusal of crane_absorber" catches that one class. The tree::

    CraneAbsorberError
    ├── ModelError (ValueError)              an invalid crane, absorber or study input
    │   ├── ParameterError                   one named value outside what is allowed
    │   │   └── BagOptionError               ... of the bag layer (a BagError too)
    │   ├── TuningError                      a tuning rule that has no answer here
    │   └── SignalError                      a sampled record an estimator cannot use
    ├── IntegrationError (RuntimeError)
    │   └── DivergenceError                  non-finite or runaway state
    ├── BagError                             the bag layer (reading, writing, salvage)
    │   ├── BagNotFoundError, BagExistsError, MissingMetadataError, CorruptMetadataError
    │   ├── CorruptBagError
    │   │   ├── UnfinishedBagError           no footer: the recorder was killed; salvage it
    │   │   └── ChunkDamageError             a chunk that does not decompress or fails its CRC
    │   ├── UnsupportedBagError, MessageTypeError, TopicError
    │   ├── CdrError (ValueError)            a message that is not plain CDR, or cut short
    │   ├── BagWriteError                    disk full, I/O error (``errno`` kept)
    │   └── RecorderError                    the recorder cannot start or go on
    ├── AnalysisError                        a bag that holds nothing to analyse
    │   └── NoJointStateError
    ├── IdentificationError                  a sway record modes cannot be identified from
    ├── ConfigError                          the node or a command cannot start with its settings
    │   ├── OverrideError, ConfigFileError (ValueError)   a parameter or config file refused
    │   └── MissingDependencyError (RuntimeError)         an optional package not installed
    ├── StudyError                           a study that cannot run to its end
    │   ├── ChunkError                       one chunk of a study failed (names the point)
    │   │   └── ChunkDivergenceError         ... by a divergence (a DivergenceError too)
    │   └── ClusterError                     no Dask cluster to run on (start or connect)
    ├── InputError                           a command-line input that cannot be used
    ├── ChildDied                            the retune child process ended before answering
    └── RetunePending                        a background retune value not ready yet (no failure)

Every exception class of the package is defined here (the modules that raise one import it,
and the old names, e.g. ``crane_absorber.live.child.ChildDied``, are these same classes);
``test/test_error_tree.py`` checks that, and that nothing public raises a builtin exception.

The command-line tools print every one of them as one ``ERROR: <message>`` line and exit
with status 1 (2 for argument syntax, from argparse); see ``crane_absorber.tools``.

Messages echo the rejected value through :func:`shown` (a name or text through :func:`cut`),
bounded to :data:`ECHO_LIMIT` characters with the true length of what was cut, so that a
hostile 1 MB string never turns into a 1 MB log line: ``'aaaa...' (1000000 characters)``.
"""

import math

ECHO_LIMIT = 80
"""Longest echo of a rejected value in a message, in characters, its true length included."""


def _size_note(size):
    return f' ({size} characters)'


def cut(text, limit=ECHO_LIMIT, size=None):
    """
    Return ``str(text)`` whole if it has at most ``limit`` characters, else cut to ``limit``.

    A cut text ends with ``...`` and its true length, e.g. ``'aaaa... (100000 characters)'``,
    all within ``limit`` characters (a ``limit`` too small for the length note gives
    ``text[:limit - 3] + '...'``). ``size``: the length to report when it is not the text's
    own (the value whose escaped form ``text`` is).
    """
    text = str(text)
    if len(text) <= limit:
        return text
    note = _size_note(len(text) if size is None else size)
    if limit - len(note) < 4:
        return text[:max(limit - 3, 0)] + '...'
    return text[:limit - len(note) - 3] + '...' + note


def shown(value, limit=ECHO_LIMIT):
    """
    ``repr(value)`` for a message, at most ``limit`` characters (see :func:`cut`).

    A cut string keeps its closing quote and gives its own length:
    ``"'aaaa...' (100000 characters)"``; any other value the length of its ``repr``.
    """
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001 - a broken __repr__ must not hide the real error
        text = '<{} without a usable repr>'.format(type(value).__name__)
    if len(text) <= limit:
        return text
    if isinstance(value, str) and text[:1] in '\'"' and text[-1:] == text[:1]:
        note = _size_note(len(value))
        keep = limit - len(note) - 4
        if keep >= 1:
            return text[:keep] + '...' + text[0] + note
    return cut(text, limit)


class CraneAbsorberError(Exception):
    """Base class of everything crane_absorber raises on purpose."""


# --- model and inputs ---------------------------------------------------------------------


class ModelError(CraneAbsorberError, ValueError):
    """Base class of invalid-model and invalid-input errors."""


class ParameterError(ModelError):
    """
    A parameter outside its allowed range.

    Attributes
    ----------
    name : str
        Name of the parameter.
    value : object
        The rejected value (kept whole; the message shows at most :data:`ECHO_LIMIT`
        characters of it).
    allowed : str
        Human-readable description of the allowed values.

    """

    def __init__(self, name, value, allowed):
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f'{cut(name)} = {shown(value)} is not allowed: expected {allowed}')

    def __reduce__(self):
        """Pickle with the constructor's arguments (raised in a worker process)."""
        return type(self), (self.name, self.value, self.allowed)


class TuningError(ModelError):
    """
    An absorber that cannot be tuned as asked.

    Attributes
    ----------
    name : str
        The quantity that makes it impossible.
    value : object
        Its value.
    reason : str
        Why, with the allowed range where there is one.

    """

    def __init__(self, name, value, reason):
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(f'{cut(name)} = {shown(value)}: {reason}')

    def __reduce__(self):
        """Pickle with the constructor's arguments (raised in a worker process)."""
        return type(self), (self.name, self.value, self.reason)


class SignalError(ModelError):
    """
    A sampled record (times and values) that an amplitude estimator cannot use.

    Mismatched shapes, a non-finite sample, time going back, too few samples, or a part
    missing (the swing rate, the span to select); the message names the samples.
    """


# --- integration --------------------------------------------------------------------------


class IntegrationError(CraneAbsorberError, RuntimeError):
    """Base class of integration failures."""


class DivergenceError(IntegrationError):
    """
    The state became non-finite or ran away (|rate| beyond the integrator's guard).

    Attributes: ``t`` (time of the last good step), ``state`` (the offending state, a tuple)
    and ``reason``.
    """

    def __init__(self, t, state, reason):
        self.t = t
        self.state = tuple(state)
        self.reason = reason
        super().__init__(f'integration diverged at t = {t:.6g} s: {reason}; '
                         f'state = {tuple(float(v) for v in state)}')

    def __reduce__(self):
        """Pickle with the constructor's arguments (raised in a worker process)."""
        return type(self), (self.t, self.state, self.reason)


# --- bags ---------------------------------------------------------------------------------


class BagError(CraneAbsorberError):
    """Base class of every error raised by the bag layer."""


class BagNotFoundError(BagError):
    """The path does not exist or holds no MCAP file."""


class BagExistsError(BagError):
    """The bag directory to create already exists and is not empty."""


class MissingMetadataError(BagError):
    """A bag directory has no ``metadata.yaml`` where one is required."""


class CorruptMetadataError(BagError):
    """``metadata.yaml`` cannot be parsed or contradicts the MCAP file."""


class CorruptBagError(BagError):
    """The MCAP file is not valid: bad magic, broken records, failed checksum."""


class UnfinishedBagError(CorruptBagError):
    """The MCAP file has no footer: the recorder was killed; ``salvage`` repairs it."""


class ChunkDamageError(CorruptBagError):
    """A chunk does not decompress or fails its CRC; ``reason`` says how, ``offset`` where."""

    def __init__(self, path, offset, reason):
        super().__init__(f'{path}: the chunk at byte {offset} is damaged: {reason}')
        self.path = path
        self.offset = offset
        self.reason = reason

    def __reduce__(self):
        """Pickle with the constructor's arguments (raised in a worker process)."""
        return type(self), (self.path, self.offset, self.reason)


class BagInUseError(BagError):
    """A live process still writes the bag (it holds the bag's lock); ``salvage`` refuses it."""


class UnsupportedBagError(BagError):
    """The file is valid MCAP but not a rosbag2 recording this package can read."""


class MessageTypeError(BagError):
    """A message type name is malformed, not installed, or its definition is missing."""


class TopicError(BagError):
    """A topic is unknown, or registered again with a different type."""


class BagWriteError(BagError):
    """
    Writing the bag failed (disk full, I/O error, unwritable directory).

    ``errno`` holds the operating system's error number when there is one.
    """

    def __init__(self, message, errno=None):
        super().__init__(message)
        self.errno = errno

    def __reduce__(self):
        """Pickle with the constructor's arguments (raised in a worker process)."""
        return type(self), (str(self), self.errno)


class RecorderError(BagError):
    """A recorder request is not possible in its current state."""


class BagOptionError(ParameterError, BagError):
    """
    An option of the bag layer outside what is allowed: a QoS profile, a chunk size, a time.

    A :class:`ParameterError` (so a ``ValueError``, with ``name``, ``value`` and ``allowed``)
    and a :class:`BagError`.
    """


class CdrError(BagError, ValueError):
    """
    A message that cannot be read or written as plain CDR.

    Not CDR (a bad encapsulation header), cut short, or a field type without a CDR writer.
    """


# --- analysis, configuration, command line -----------------------------------------------


class AnalysisError(CraneAbsorberError):
    """The bag cannot be analysed (no suitable topic, too few samples, bad options)."""


class NoJointStateError(AnalysisError):
    """The bag holds no ``sensor_msgs/msg/JointState`` topic (or not the one asked for)."""


class IdentificationError(CraneAbsorberError):
    """
    A measured sway record that modes cannot be identified from.

    Too short, NaNs, gaps, clipped, no oscillation, a forced harmonic only, or an option
    outside what the method allows (:mod:`crane_absorber.identification`); the message names
    what is wrong and what record would do.
    """


class ConfigError(CraneAbsorberError):
    """The node (or a command) cannot start with these settings; the message names them."""


class InputError(CraneAbsorberError):
    """A command-line input that cannot be used (printed as ``ERROR: ...``, exit 1)."""


class OverrideError(ConfigError, ValueError):
    """
    A parameter override that cannot apply; the message starts with ``parameter NAME:``.

    Raised by :mod:`crane_absorber.ros.overrides` (also importable from there).
    """


class ConfigFileError(ConfigError, ValueError):
    """A config file of ``sim`` that cannot be used; the message says why."""


class MissingDependencyError(ConfigError, RuntimeError):
    """An optional package that an asked-for feature needs is not installed (e.g. numba)."""


# --- studies on many cores ----------------------------------------------------------------


class StudyError(CraneAbsorberError):
    """A study that cannot run to its end (see :mod:`crane_absorber.execution`)."""


class ChunkError(StudyError):
    """
    One chunk of a study raised: the message names the study, the chunk and the point.

    Attributes
    ----------
    label : str
        The study ('map', 'sweep', ...).
    index : int
        The chunk, from 0.
    where : str
        The point (or the range of points) that failed, in the study's terms.
    reason : str
        The error of the point, as ``Type: message`` (bounded).

    """

    def __init__(self, label, index, where, reason):
        self.label, self.index, self.where, self.reason = label, index, where, reason
        # Exception's own __init__: a subclass may also derive from an error whose
        # __init__ takes other arguments (ChunkDivergenceError).
        Exception.__init__(self, f'{label}: chunk {index} failed at {where}: {reason}')

    def __reduce__(self):
        return (type(self), (self.label, self.index, self.where, self.reason))


class ChunkDivergenceError(ChunkError, DivergenceError):
    """
    A chunk whose integration diverged: caught by ``except DivergenceError`` as before.

    Its ``t`` is NaN and its ``state`` empty (the worker's values are in the message).
    """

    def __init__(self, label, index, where, reason):
        super().__init__(label, index, where, reason)
        self.t, self.state = math.nan, ()


class ClusterError(StudyError):
    """No Dask cluster to run on: it cannot be started, reached, or lost every worker."""


# --- the live loop's background work ------------------------------------------------------


class ChildDied(CraneAbsorberError):
    """The child process ended (or could not start) before it answered."""


class RetunePending(CraneAbsorberError):
    """A grid value is being computed in the background: ask again later (not a failure)."""


# --- validators ---------------------------------------------------------------------------


def check_finite(name, value, allowed='a finite number'):
    """Return ``value`` as float if it is a finite number, else raise :class:`ParameterError`."""
    if isinstance(value, bool):
        raise ParameterError(name, value, allowed)
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(name, value, allowed) from None
    if not math.isfinite(number):
        raise ParameterError(name, value, allowed)
    return number


def check_positive(name, value, unit=''):
    """
    Return ``value`` as float if finite and > 0, else raise :class:`ParameterError`.

    ``unit`` (e.g. ``' s'``) ends the allowed range in the message.
    """
    allowed = 'a finite number > 0' + unit
    number = check_finite(name, value, allowed)
    if number <= 0.0:
        raise ParameterError(name, value, allowed)
    return number


def check_non_negative(name, value, unit=''):
    """Return ``value`` as float if finite and >= 0, else raise :class:`ParameterError`."""
    allowed = 'a finite number >= 0' + unit
    number = check_finite(name, value, allowed)
    if number < 0.0:
        raise ParameterError(name, value, allowed)
    return number


def check_range(name, value, low, high, low_open=False, high_open=False):
    """Return ``value`` as float if inside the interval, else raise :class:`ParameterError`."""
    interval = '{}{}, {}{}'.format('(' if low_open else '[', low, high,
                                   ')' if high_open else ']')
    number = check_finite(name, value, f'a finite number in {interval}')
    below = number <= low if low_open else number < low
    above = number >= high if high_open else number > high
    if below or above:
        raise ParameterError(name, value, f'a number in {interval}')
    return number


def check_choice(name, value, choices):
    """Return ``value`` if it is one of ``choices``, else raise :class:`ParameterError`."""
    try:
        known = value in choices
    except TypeError:
        known = False
    if not known:
        raise ParameterError(name, value, 'one of ' + ', '.join(repr(c) for c in choices))
    return value


def check_positive_int(name, value, minimum=1):
    """Return ``value`` as int if it is an integer >= ``minimum``, else raise."""
    allowed = f'an integer >= {minimum}'
    if isinstance(value, bool):
        raise ParameterError(name, value, allowed)
    try:
        number = int(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(name, value, allowed) from None
    if number != value and not (isinstance(value, str) and str(number) == value.strip()):
        raise ParameterError(name, value, allowed)
    if number < minimum:
        raise ParameterError(name, value, allowed)
    return number


def check_band(name, band, positive=True):
    """
    Return ``(low, high)`` as floats for a frequency (or any) band with ``low < high``.

    The one band rule of the package: both ends finite (and > 0 when ``positive``), the
    lower end strictly below the upper one.
    """
    try:
        low, high = band
    except (TypeError, ValueError):
        raise ParameterError(name, band, 'a pair (low, high)') from None
    check = check_positive if positive else check_finite
    low = check(name + ' low', low)
    high = check(name + ' high', high)
    if not low < high:
        raise ParameterError(name, band, 'a pair (low, high) with low < high')
    return low, high
