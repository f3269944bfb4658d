"""
Where the chunks of a study run: in this process (the default) or on a Dask cluster.

A study (a map, a continuation sweep over many curves, the broadband Monte Carlo, the design
chart) splits its work into chunks: grid points, realisations, curves. Each chunk is a pure
function of its inputs: a module-level function of this package and plain arguments (numpy
arrays, floats, frozen dataclasses), so that it runs the same wherever the same
crane_absorber is installed. An executor runs the chunks and hands each result back as it
arrives; the study writes it into its output arrays at once and drops it, so what is held
beyond the outputs is bounded by the chunk size times the chunks in flight.

Executors::

    InProcess()                                the default: one chunk after another, here
    DaskExecutor.local(workers=2)              a LocalCluster of worker processes
    DaskExecutor.connect('tcp://host:8786')    an existing ``dask scheduler``

:func:`open_executor` picks one from the command-line options (``--workers``,
``--scheduler``). Chunking never changes a result: a chunk's result depends on its own
points only (the studies see to that, e.g. one step and one simulated time for every chunk
of a map), and results are put back by chunk index whatever order they arrive in.

A chunk that raises an error of the package (:class:`~crane_absorber.errors.CraneAbsorberError`)
comes back as a :class:`Failure` (on a worker too, without pickling the exception) and
:func:`run` raises :class:`~crane_absorber.errors.ChunkError` naming the study, the chunk and
the point. Any other exception is a bug and propagates with its traceback. When the caller
stops (an error, Ctrl-C), the chunks not yet gathered are cancelled on the cluster.

Every wait on a cluster is bounded (:data:`CONNECT_TIMEOUT` on the scheduler,
:data:`WORKERS_TIMEOUT` on the workers): a scheduler address where something else listens,
a scheduler that dies or stops answering mid-study, a cluster without workers and a hung
worker holding a chunk (no heartbeat) each end the study with a
:class:`~crane_absorber.errors.ClusterError`, Dask's own log lines silenced meanwhile.

Dask (dask + distributed) is imported only by :class:`DaskExecutor`: the in-process default
starts nothing and needs neither. No matplotlib, no rclpy. A core module: it imports only
:mod:`~crane_absorber.errors`, :mod:`~crane_absorber.progress`,
:mod:`~crane_absorber.cluster` (:class:`DaskExecutor`, its waits and timeouts) and
:mod:`~crane_absorber.worker_calls` (the chunk calls, the workers' identity) of the package,
and names theirs here too (``crane_absorber.studies.execution`` is its old name, the same
module).
"""

from collections.abc import Sequence
import contextlib
from dataclasses import dataclass
import math
import os

from crane_absorber import progress as progress_mod
from crane_absorber.cluster import AHEAD_PER_THREAD, CONNECT_TIMEOUT, CONNECT_TIMEOUT_VARIABLE
from crane_absorber.cluster import DaskExecutor, IN_FLIGHT_PER_THREAD, LOCAL_CLUSTER_CONFIG
from crane_absorber.cluster import LOCAL_WORKER_ENV, QUIET_LOGGERS, WORKERS_TIMEOUT
from crane_absorber.cluster import WORKERS_TIMEOUT_VARIABLE
from crane_absorber.errors import check_positive_int, ChunkDivergenceError, ChunkError
from crane_absorber.errors import ParameterError
from crane_absorber.worker_calls import call_chunk, call_chunk_on_worker, call_chunk_with
from crane_absorber.worker_calls import compare_workers, Failure, IDENTITY_WARNED, NAMED_LIMIT
from crane_absorber.worker_calls import REASON_LIMIT, source_digest, tree_digest
from crane_absorber.worker_calls import worker_identity

SCHEDULER_VARIABLE = 'DASK_SCHEDULER_ADDRESS'
"""Environment variable read for the scheduler address when ``--scheduler`` is not given."""

CLUSTER_HELP = """\
Cluster use: --workers N or --scheduler ADDR (they need dask and distributed, an optional
install); see docs/cluster.md: setting up a cluster, the checks and time limits, chunk sizes."""
"""The two lines that end every study command's ``--help``: where cluster use is described."""


@dataclass(frozen=True)
class Chunk:
    """
    One piece of a study: the arguments of its function and where it lies in the study.

    Attributes
    ----------
    args : tuple
        Positional arguments of the study's chunk function (they travel to the worker).
    size : int
        Units of work (points, realisations, curves) for the progress bar.
    start : int
        Index of its first unit in the study (for messages).

    """

    args: tuple
    size: int = 1
    start: int = 0


class InProcess:
    """Run the chunks here, one after another (the default; starts nothing)."""

    workers = 1
    warnings = ()

    def describe(self):
        """Return where the chunks run, as one phrase."""
        return 'in this process'

    def results(self, function, chunks, label, ordered=True, shared=()):
        """Yield ``(index, result)`` of every chunk, in order (whatever ``ordered``)."""
        for index, chunk in enumerate(chunks):
            yield index, call_chunk_with(function, shared, chunk.args)

    def close(self):
        """Nothing to stop."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def seconds_of(variable, environ=None):
    """
    Return the seconds of the environment variable ``variable``, or None if unset.

    Raises
    ------
    ParameterError
        Not a number of seconds > 0.

    """
    environ = os.environ if environ is None else environ
    text = environ.get(variable, '').strip()
    if not text:
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(variable, text, 'a number of seconds > 0')
    return value


def workers_timeout_of(environ=None):
    """Return :func:`seconds_of` :data:`WORKERS_TIMEOUT_VARIABLE` (None if unset)."""
    return seconds_of(WORKERS_TIMEOUT_VARIABLE, environ)


def connect_timeout_of(environ=None):
    """Return :func:`seconds_of` :data:`CONNECT_TIMEOUT_VARIABLE` (None if unset)."""
    return seconds_of(CONNECT_TIMEOUT_VARIABLE, environ)


def open_executor(workers=None, scheduler=None, workers_timeout=None, connect_timeout=None):
    """
    Return the executor of the options: in-process, a local cluster, or a scheduler.

    Parameters
    ----------
    workers : int, optional
        Start a local cluster of this many worker processes.
    scheduler : str, optional
        Connect to this scheduler (``tcp://HOST:PORT``).
    workers_timeout : float, optional
        Seconds to wait for the workers (default :data:`WORKERS_TIMEOUT`).
    connect_timeout : float, optional
        Seconds to wait for the scheduler (default :data:`CONNECT_TIMEOUT`).

    Raises
    ------
    ParameterError
        Both given, or a bad count.
    ClusterError
        The cluster cannot be started or reached (or dask is missing).

    """
    if workers is not None and scheduler:
        raise ParameterError('workers', workers, 'no worker count with a scheduler (the '
                             "scheduler's workers run the study)")
    if scheduler:
        return DaskExecutor.connect(scheduler, timeout=connect_timeout,
                                    workers_timeout=workers_timeout)
    if workers is not None:
        return DaskExecutor.local(workers, workers_timeout=workers_timeout,
                                  timeout=connect_timeout)
    return InProcess()


def is_local(executor):
    """Return True for the in-process default (None or :class:`InProcess`)."""
    return executor is None or isinstance(executor, InProcess)


@contextlib.contextmanager
def opened(workers=None, scheduler=None, environ=None, err=None):
    """
    Yield :func:`open_executor` of the options and close it after.

    Without ``workers`` and ``scheduler`` the scheduler address comes from
    :data:`SCHEDULER_VARIABLE` in ``environ`` (default ``os.environ``) when it is set; the
    seconds to wait for the workers from :data:`WORKERS_TIMEOUT_VARIABLE` and for the
    scheduler from :data:`CONNECT_TIMEOUT_VARIABLE` when they are set. With
    a stream ``err`` (a command's), what the executor found odd about the workers
    (``runner.warnings``) is written there first, a ``WARNING:`` line each.
    """
    environ = os.environ if environ is None else environ
    if workers is None and not scheduler:
        scheduler = environ.get(SCHEDULER_VARIABLE) or None
    cluster = workers is not None or bool(scheduler)
    timeout = workers_timeout_of(environ) if cluster else None
    connect_timeout = connect_timeout_of(environ) if cluster else None
    runner = open_executor(workers, scheduler, workers_timeout=timeout,
                           connect_timeout=connect_timeout)
    try:
        for text in (runner.warnings if err is not None else ()):
            print(f'WARNING: {text}', file=err)
        yield runner
    finally:
        runner.close()


def _where(where, index, chunk, point):
    """Return the text naming the failed point (or chunk) of a study."""
    if where is not None:
        return where(index, chunk, point)
    if point is not None:
        return f'point {chunk.start + int(point)}'
    return f'points {chunk.start}..{chunk.start + chunk.size - 1}'


def run(function, chunks, *, executor=None, label='study', on_result=None, progress=None,
        where=None, ordered=False, shared=()):
    """
    Run ``function(*chunk.args)`` for every chunk; hand back the results by chunk index.

    Parameters
    ----------
    function : callable
        A module-level function (it travels to the workers by name).
    chunks : sequence of Chunk
        The pieces of the study, in their order (a :class:`collections.abc.Sequence` is
        used as it is: one that makes its chunks when indexed holds none of them).
    executor : InProcess or DaskExecutor, optional
        Default: in this process.
    label : str
        The study's name, in task keys and messages.
    on_result : callable, optional
        ``on_result(index, result)`` as each chunk arrives (the results are then not kept).
    progress : callable, optional
        ``progress(done, total)`` in units of :attr:`Chunk.size`, after each chunk.
    where : callable, optional
        ``where(index, chunk, point) -> str``: the failed point in the study's terms.
    ordered : bool
        Hand the results to ``on_result`` in chunk order (to stream them into a file); on a
        cluster at most a few chunks per worker thread are then held or submitted ahead of
        the next one in order. Otherwise in the order they complete.
    shared : tuple
        Leading arguments of every chunk, ``function(*shared, *chunk.args)``, sent to each
        worker once rather than with every chunk.

    Returns
    -------
    list or None
        The results in chunk order (None with ``on_result``).

    Raises
    ------
    crane_absorber.errors.ChunkError
        A chunk raised an error of the package (:class:`~crane_absorber.errors.
        ChunkDivergenceError`, a DivergenceError too, when its integration diverged).
    crane_absorber.errors.ClusterError
        A chunk was lost with its workers more often than the cluster allows.

    """
    executor = InProcess() if executor is None else executor
    chunks = chunks if isinstance(chunks, Sequence) else list(chunks)
    total = sum(chunk.size for chunk in chunks)
    kept = None if on_result is not None else [None] * len(chunks)
    done = 0
    stream = executor.results(function, chunks, label, ordered=ordered,
                              shared=tuple(shared))
    try:
        for index, result in stream:
            if isinstance(result, Failure):
                chunk = chunks[index]
                error = ChunkDivergenceError if result.kind == 'DivergenceError' \
                    else ChunkError
                raise error(label, index, _where(where, index, chunk, result.point),
                            f'{result.kind}: {result.message}')
            if kept is None:
                on_result(index, result)
            else:
                kept[index] = result
            done += chunks[index].size
            progress_mod.report(progress, done, total)
    finally:
        stream.close()
    return kept


def split(total, size):
    """Return the slices of ``range(total)`` in pieces of ``size`` (the last one shorter)."""
    size = check_positive_int('chunk', size)
    return [slice(start, min(total, start + size)) for start in range(0, total, size)]


__all__ = ['AHEAD_PER_THREAD', 'CLUSTER_HELP', 'CONNECT_TIMEOUT', 'CONNECT_TIMEOUT_VARIABLE',
           'Chunk', 'DaskExecutor', 'Failure', 'IDENTITY_WARNED', 'IN_FLIGHT_PER_THREAD',
           'InProcess', 'LOCAL_CLUSTER_CONFIG', 'LOCAL_WORKER_ENV', 'NAMED_LIMIT',
           'QUIET_LOGGERS', 'REASON_LIMIT', 'SCHEDULER_VARIABLE', 'WORKERS_TIMEOUT',
           'WORKERS_TIMEOUT_VARIABLE', 'call_chunk', 'call_chunk_on_worker', 'call_chunk_with',
           'compare_workers', 'connect_timeout_of', 'is_local', 'open_executor', 'opened',
           'run', 'seconds_of', 'source_digest', 'split', 'tree_digest', 'worker_identity',
           'workers_timeout_of']
