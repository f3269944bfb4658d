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
:mod:`~crane_absorber.errors`, :mod:`~crane_absorber.progress` and
:mod:`~crane_absorber.kernels` of the package (``crane_absorber.studies.execution`` is its old
name, the same module).
"""

from collections.abc import Sequence
import contextlib
from dataclasses import dataclass
import functools
import hashlib
import logging
import math
import os
import platform
import threading
import time
import uuid

from crane_absorber import kernels, progress as progress_mod
from crane_absorber.errors import check_positive_int, ChunkDivergenceError, ChunkError
from crane_absorber.errors import ClusterError
from crane_absorber.errors import CraneAbsorberError, cut, ParameterError

IN_FLIGHT_PER_THREAD = 2
"""Chunks submitted and not yet gathered, per worker thread (what waits on the cluster)."""

AHEAD_PER_THREAD = 8
"""How far ahead of the next result to hand on an ordered study may run, in chunks per
worker thread: the results that arrived early wait here, so this bounds what is held
(a few MB for a map). A window as short as the in-flight limit would stall the workers
whenever one chunk runs late: the others finish the few after it and then idle until it
is done (test_distributed: a slow first chunk)."""

CONNECT_TIMEOUT = 10.0
"""Seconds for every wait on the scheduler itself: to reach it (the connection is tried
again until then), for its Dask handshake (as long again), and for each of its answers
later, while a study runs (a scheduler silent that long is given up)."""

CONNECT_TIMEOUT_VARIABLE = 'CRANE_ABSORBER_CONNECT_TIMEOUT'
"""Environment variable: seconds for :data:`CONNECT_TIMEOUT`."""

WORKERS_TIMEOUT = 30.0
"""Seconds for every wait on the workers: for a first worker of an existing scheduler, for
the workers' answers to the check of their code and to the arguments a study shares, that
a study waits on a cluster that lost every worker, and that a worker holding one of its
chunks may go without a heartbeat to the scheduler (hung, stopped or cut off) before the
study gives up (its chunks would wait for ever). A chunk on a worker that keeps sending
heartbeats has no time limit: a long chunk is not a hung one."""

WORKERS_TIMEOUT_VARIABLE = 'CRANE_ABSORBER_WORKERS_TIMEOUT'
"""Environment variable: seconds for :data:`WORKERS_TIMEOUT` (e.g. on a cluster whose
workers come from a batch queue, or one that scales to zero and back)."""

QUIET_LOGGERS = ('distributed', 'tornado')
"""Loggers (and the ones under them that have a level of their own) raised to CRITICAL
while a :class:`DaskExecutor` is open: a failure of the cluster is the study's one error
(:class:`~crane_absorber.errors.ClusterError`), not also Dask's log lines and tracebacks."""

NAMED_LIMIT = 3
"""Workers named in a message about the workers (then 'and N more')."""

REASON_LIMIT = 300
"""Longest error text of a failed chunk in a :class:`ChunkError`, characters."""

SCHEDULER_VARIABLE = 'DASK_SCHEDULER_ADDRESS'
"""Environment variable read for the scheduler address when ``--scheduler`` is not given."""

LOCAL_WORKER_ENV = {kernels.ENV_THREADS: '1'}
"""Environment of the workers of a local cluster: the batch kernel on one thread (a worker
has one thread; without it each worker's kernel would start a thread per core)."""

LOCAL_CLUSTER_CONFIG = {
    'distributed.worker.profile.enabled': False,
    'distributed.admin.tick.interval': '1s',
    'distributed.admin.system-monitor.interval': '10s',
    'distributed.worker.memory.monitor-interval': '1s',
    'distributed.scheduler.worker-saturation': 1.0,
}
"""Dask settings of a local cluster (its scheduler, nannies and workers take them at start):
the background work of every process on the cores the chunks run on, made rarer.

- No statistical profiler (the dashboard's Profile page). It samples the running chunk's
  stack every 10 ms in each worker's event loop, on the cores the chunks run on.
- The event-loop watchdog tick (it only warns of a blocked loop) every 1 s, not 20 ms; the
  system monitor (the dashboard's CPU and memory plots) every 10 s, not 0.5 s; the nannies'
  memory check of their worker every 1 s, not 0.1 s.
- A worker is sent its next chunk when it has finished one (worker saturation 1.0), not
  one more to queue behind the running one (Dask's 1.1 on a one-thread worker): a chunk
  queued behind a slow one waited there while the other worker ran out of work. A study's
  chunks are long, so the round trip this adds (a few ms a chunk) is small.

bench/bench_distributed.py also runs the map on a cluster with Dask's own settings, and
measures both clusters idle: in five runs an idle local cluster of 2 workers used 44-60 ms
of CPU a second in this process (the scheduler and the nannies run here) and 18-46 ms in
each worker with Dask's settings, 8-12 and 2-6 ms with these. The map's time did not
differ beyond this machine's noise (medians 1.61x and 1.62x the serial map)."""

CLUSTER_HELP = """\
where it runs: in this process by default (nothing started; the compiled kernel on every
core, CRANE_ABSORBER_THREADS to change). --workers N starts a local Dask cluster of N
worker processes (one thread each, each running the kernel on one thread; 2 uses both
cores of a 2-core machine; its start-up took 1.1-5.8 s here). --scheduler tcp://HOST:PORT
(or $DASK_SCHEDULER_ADDRESS) runs on an existing cluster:

    dask scheduler --host 10.0.0.5 --port 8786 --no-dashboard       # one machine
    CRANE_ABSORBER_THREADS=1 dask worker tcp://10.0.0.5:8786 --nworkers 2 --nthreads 1 \\
        --no-dashboard              # on each node: a worker a core, the kernel on 1 thread

The workers need the same crane_absorber (and numpy/scipy) installed: --scheduler waits up
to 30 s for a first worker, then refuses workers without crane_absorber or with other code
(a digest of its source, also sent back with every chunk's result) and warns of other
numpy/scipy/numba. Every wait on a cluster is bounded, and ends the study with one ERROR
line (exit status 1): on the scheduler 10 s ($CRANE_ABSORBER_CONNECT_TIMEOUT) to reach it,
as long again for its Dask handshake (what listens there may be something else), and for
each of its answers during the study; on the workers 30 s ($CRANE_ABSORBER_WORKERS_TIMEOUT)
for a first one, for their answers to the checks, with no worker at all, or with no
heartbeat from a worker that holds one of the study's chunks (a hung worker; a chunk that
merely runs long has no time limit). Dask's own log lines are silenced meanwhile. What
travels to them is one chunk at a time: for a map its builder, the two axes and the
settings (each chunk builds its own points on the worker), for the other studies the
parameter arrays of its realisations or curves, a few hundred kB at most, and its result
back. A map's results come back in chunk order and its CSV is written as they arrive: no
whole map is held. The result is the same bit for bit whatever the chunk size and wherever
it runs. Chunk size: large enough that the few ms of client and scheduler CPU a chunk costs
are small against its own time (a round trip with data took 7-13 ms on a local cluster,
bench/bench_distributed.py), small enough that there are several chunks per worker thread
(for balance and for the progress bar); a 200 x 200 map on 2 local workers ran fastest in
chunks of 2500-5000 points (0.15-0.3 s each).
Ctrl-C cancels the chunks on the cluster; a worker lost mid-study is replaced by Dask
re-running its chunks."""
"""The ``--help`` text of the execution options, appended to every study command's."""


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


@dataclass(frozen=True)
class Failure:
    """
    A chunk that raised an error of the package: what and, if known, at which of its points.

    Attributes
    ----------
    kind : str
        The exception's class name.
    message : str
        Its message, at most :data:`REASON_LIMIT` characters.
    point : int or None
        Index of the failing point inside the chunk (``exc.point`` when the chunk function
        located it), else None.

    """

    kind: str
    message: str
    point: object = None


def call_chunk(function, args):
    """Return ``function(*args)``, or a :class:`Failure` for a CraneAbsorberError."""
    try:
        return function(*args)
    except CraneAbsorberError as exc:
        return Failure(type(exc).__name__, cut(exc, REASON_LIMIT), getattr(exc, 'point', None))


def call_chunk_with(function, shared, args):
    """Return :func:`call_chunk` of ``function(*shared, *args)`` (shared: sent once)."""
    return call_chunk(function, tuple(shared) + tuple(args))


def call_chunk_on_worker(function, shared, args):
    """
    Return ``(source, worker, result)``: :func:`call_chunk_with` and who computed it.

    ``source`` is :func:`source_digest` of the crane_absorber that ran the chunk and
    ``worker`` the address of the Dask worker (None outside one): a chunk computed by other
    code, e.g. on a worker that joined after :meth:`DaskExecutor.check_workers`, is caught
    by the result it sends back.
    """
    try:
        from distributed import get_worker

        worker = get_worker().address
    except (ImportError, ValueError):
        worker = None
    return source_digest(), worker, call_chunk_with(function, shared, args)


def tree_digest(root):
    """
    Return a digest of the Python source under the folder ``root`` (16 hex digits).

    The relative path and the bytes of every ``.py`` file, in path order: two copies of the
    same code give the same digest wherever they lie.
    """
    files = []
    for folder, dirs, names in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != '__pycache__')
        files += [os.path.join(folder, n) for n in names if n.endswith('.py')]
    digest = hashlib.sha256()
    for path in sorted(files, key=lambda f: os.path.relpath(f, root)):
        digest.update(os.path.relpath(path, root).replace(os.sep, '/').encode() + b'\0')
        with open(path, 'rb') as stream:
            digest.update(stream.read() + b'\0')
    return digest.hexdigest()[:16]


@functools.lru_cache(maxsize=1)
def source_digest():
    """Return :func:`tree_digest` of crane_absorber as imported in this process (once)."""
    import crane_absorber

    return tree_digest(os.path.dirname(os.path.abspath(crane_absorber.__file__)))


def worker_identity():
    """
    Return what a study's results depend on in this process (run on every worker at connect).

    crane_absorber's version, source digest (:func:`source_digest`) and folder, and the
    versions of Python and of the numeric libraries (numba None when it is missing or the
    kernels are off: the numpy path runs).
    """
    import crane_absorber
    import numpy
    import scipy

    return {'crane_absorber': crane_absorber.__version__, 'source': source_digest(),
            'folder': os.path.dirname(os.path.abspath(crane_absorber.__file__)),
            'python': platform.python_version(), 'numpy': numpy.__version__,
            'scipy': scipy.__version__,
            'numba': kernels.numba_version() if kernels.available() else None}


IDENTITY_WARNED = ('python', 'numpy', 'scipy', 'numba')
"""Parts of :func:`worker_identity` that may differ between here and a worker, with a
warning: the results may then differ from this process's in the last bits."""


def _reason(exc):
    """Return an exception as ``Kind: text`` (only the text of Dask's plain Exception)."""
    kind = type(exc).__name__
    return cut(exc) if kind == 'Exception' else f'{kind}: {cut(exc)}'


def _named(workers):
    """Return up to :data:`NAMED_LIMIT` worker addresses, then how many more."""
    workers = sorted(workers)
    shown = ', '.join(workers[:NAMED_LIMIT])
    more = len(workers) - NAMED_LIMIT
    return shown + (f' and {more} more' if more > 0 else '')


def compare_workers(here, identities):
    """
    Return the warnings about the workers' :func:`worker_identity` against ``here``.

    Parameters
    ----------
    here : dict
        :func:`worker_identity` of this process.
    identities : dict
        Worker address -> its identity, or the exception its call raised (a worker that
        cannot import crane_absorber cannot even load the function).

    Raises
    ------
    ClusterError
        A worker cannot run crane_absorber's chunks, or runs other crane_absorber code.

    """
    broken = {w: r for w, r in identities.items() if not isinstance(r, dict)}
    if broken:
        reason = broken[min(broken)]
        raise ClusterError(f'{len(broken)} of {len(identities)} workers cannot run '
                           f"crane_absorber's chunks ({_named(broken)}): "
                           f'{_reason(reason)}; install the same '
                           f'crane_absorber {here["crane_absorber"]} on every worker')
    other = {w: r for w, r in identities.items()
             if (r.get('crane_absorber'), r.get('source')) !=
             (here['crane_absorber'], here['source'])}
    if other:
        worker, theirs = sorted(other.items())[0]
        raise ClusterError(
            f'{len(other)} of {len(identities)} workers run other crane_absorber code than '
            f'this process ({_named(other)}): {worker} has {theirs.get("crane_absorber")} '
            f'(source {theirs.get("source")}) in {cut(theirs.get("folder"), 120)}, here '
            f'{here["crane_absorber"]} (source {here["source"]}) in '
            f'{cut(here["folder"], 120)}: install the same code on every worker')
    notes = []
    for part in IDENTITY_WARNED:
        differ = {w: r.get(part) for w, r in identities.items() if r.get(part) != here[part]}
        if differ:
            seen = ', '.join(sorted({str(v) for v in differ.values()}))
            notes.append(f'{len(differ)} of {len(identities)} workers have {part} {seen}, '
                         f'this process {here[part]} ({_named(differ)}): results may differ '
                         "from this process's in the last bits")
    return notes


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


def _within(seconds, call, *args, **kwargs):
    """
    Return ``call(*args, **kwargs)`` made on a helper thread, waiting at most ``seconds``.

    For the client's calls that take no timeout of their own. The exception of the call is
    raised here; after ``seconds`` a TimeoutError is (the call is left to end with the
    client).
    """
    box = {}

    def target():
        try:
            box['value'] = call(*args, **kwargs)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller as it is
            box['error'] = exc

    thread = threading.Thread(target=target, daemon=True, name='crane_absorber-bounded-call')
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        raise TimeoutError(f'no answer within {seconds:g} s')
    if 'error' in box:
        raise box['error']
    return box['value']


@contextlib.contextmanager
def _quiet_loggers(names=QUIET_LOGGERS):
    """Raise the loggers ``names`` and those under them with a level to CRITICAL, then back."""
    loggers = [logging.getLogger(name) for name in names]
    loggers += [logger for name, logger in list(logging.root.manager.loggerDict.items())
                if isinstance(logger, logging.Logger) and logger.level != logging.NOTSET
                and any(name.startswith(root + '.') for root in names)]
    saved = [(logger, logger.level) for logger in loggers]
    for logger, level in saved:
        logger.setLevel(max(level, logging.CRITICAL))
    try:
        yield
    finally:
        for logger, level in saved:
            logger.setLevel(level)


def _heartbeat_every(workers):
    """Return the seconds between a worker's heartbeats that a Dask scheduler asks for."""
    return 0.5 if workers <= 10 else 1.0 if workers < 50 else 2.0 if workers < 200 \
        else workers / 200.0 + 1.0


class _NoHandshake(Exception):
    """What listens at the address sent no Dask handshake, or something else."""


def _handshake(address, timeout):
    """
    Open one connection to ``address`` and read its Dask handshake; close it.

    The connection is tried again until ``timeout`` s have passed (OSError then); the
    handshake must come within ``timeout`` s more (else :class:`_NoHandshake`). Dask's own
    connect waits for the handshake for ever: a silent listener (or one that answers a
    little of something else) would hang the client.
    """
    import asyncio

    from distributed.comm.addressing import parse_address
    from distributed.comm.registry import get_backend
    from distributed.security import Security

    scheme, location = parse_address(address)
    connector = get_backend(scheme).get_connector()
    arguments = Security().get_connection_args('client')

    async def probe():
        end = time.monotonic() + timeout
        wait = 0.01
        while True:
            try:
                comm = await asyncio.wait_for(
                    connector.connect(location, deserialize=True, **arguments),
                    max(0.01, end - time.monotonic()))
                break
            except (OSError, asyncio.TimeoutError) as exc:
                left = end - time.monotonic()
                if left <= 0.0:
                    cause = exc.__cause__ or exc       # Dask's CommClosedError wraps it
                    raise OSError(_reason(cause) if str(cause)
                                  else 'no connection in time') from None
                await asyncio.sleep(min(wait, left))
                wait = min(1.0, 2.0 * wait)
        try:
            await comm.write(comm.handshake_info())
            answer = await asyncio.wait_for(comm.read(), timeout)
        except asyncio.TimeoutError:
            raise _NoHandshake(f'it accepted the connection but sent nothing in {timeout:g} '
                               's') from None
        except Exception as exc:  # noqa: BLE001 - anything but a Dask message
            raise _NoHandshake(f'it sent something else, not a Dask message '
                               f'({_reason(exc)})') from None
        finally:
            comm.abort()
        if not (isinstance(answer, dict) and 'compression' in answer):
            raise _NoHandshake(f'it sent something else, not a Dask handshake '
                               f'({cut(answer)})')

    _within(3.0 * timeout + 5.0, asyncio.run, probe())


class _Watchdog:
    """
    Cancel a study's chunks when its cluster cannot finish them; say why in :attr:`reason`.

    Dask keeps a task waiting while no worker can run it, waits on a worker that holds a
    chunk until the scheduler drops it (``distributed.scheduler.worker-ttl``, 5 minutes by
    default), and on a scheduler that does not answer for as long as it does not; the study
    would wait as long. This thread asks the scheduler for its workers every second (each
    answer within :attr:`DaskExecutor.timeout`) and gives up when

    - the client lost its connection to the scheduler;
    - the scheduler did not answer for :attr:`DaskExecutor.timeout`;
    - the cluster had no worker for :attr:`DaskExecutor.workers_timeout`;
    - a worker that holds one of the pending chunks (running it, or its result) sent the
      scheduler no heartbeat for :attr:`DaskExecutor.workers_timeout` (a hung worker: one
      whose chunk merely runs long goes on sending them).

    The chunks it cancels come back to the study as cancelled, and the study reads
    :attr:`reason` (None while all is well) and :attr:`chunk` (the chunk index concerned,
    or None).
    """

    def __init__(self, runner, pending, lock):
        self.client, self.pending, self.lock = runner.client, pending, lock
        self.address = runner.client.scheduler.address
        self.timeout = float(runner.timeout)
        self.workers_timeout = float(runner.workers_timeout)
        self.every = min(1.0, self.timeout / 4.0, self.workers_timeout / 4.0)
        self.reason = None
        self.chunk = None
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._watch, daemon=True,
                                       name='crane_absorber-cluster-watchdog')
        self.thread.start()

    @property
    def fired(self):
        """Return True once the study's chunks were given up (:attr:`reason` says why)."""
        return self.reason is not None

    def _fire(self, reason, chunk=None):
        self.reason, self.chunk = reason, chunk
        with self.lock:
            futures = [future for _, future in self.pending.values()]
        with contextlib.suppress(Exception):
            self.client.cancel(futures, force=True)

    def _watch(self):
        empty = None
        heard = {}          # worker -> (its last heartbeat, when that value was first seen)
        while not self.stopping.wait(self.every):
            if self.client.status != 'running':
                self._fire(f'the connection to the scheduler at {self.address} was lost '
                           '(the scheduler stopped or the network failed)')
                return
            try:
                workers = _within(self.timeout, self.client.scheduler_info,
                                  n_workers=-1)['workers']
            except TimeoutError:
                self._fire(f'the scheduler at {self.address} did not answer for '
                           f'{self.timeout:g} s (stopped, overloaded or cut off)')
                return
            except Exception:  # noqa: BLE001 - a lost scheduler: the status above tells
                continue
            now = time.monotonic()
            if not workers:
                empty = now if empty is None else empty
                if now - empty >= self.workers_timeout:
                    self._fire(f'the cluster had no worker for {self.workers_timeout:g} s '
                               '(the last one left or died; its log tells why)')
                    return
                continue
            empty = None
            heard = {w: (info.get('last_seen'), now) if heard.get(w, (None,))[0] !=
                     info.get('last_seen') else heard[w] for w, info in workers.items()}
            allowed = max(self.workers_timeout, 5.0 * _heartbeat_every(len(workers)))
            silent = sorted(w for w, (_, since) in heard.items() if now - since >= allowed)
            if silent and self._held(silent, allowed):
                return

    def _held(self, silent, allowed):
        """Fire and return True if a silent worker holds one of the pending chunks."""
        with self.lock:
            chunks = {key: index for key, (index, _) in self.pending.items()}
            futures = [future for _, future in self.pending.values()]
        try:
            running = _within(self.timeout, self.client.processing, silent)
            stored = _within(self.timeout, self.client.who_has, futures)
        except Exception:  # noqa: BLE001 - asked again in a second
            return False
        holds = {w: {chunks[k] for k in running.get(w, ()) if k in chunks} for w in silent}
        for key, where in stored.items():
            for worker in set(where) & set(silent):
                holds[worker].add(chunks.get(key))
        holds = {w: sorted(i for i in held if i is not None) for w, held in holds.items()}
        for worker in silent:
            if holds[worker]:
                self._fire(f'the worker {worker} sent the scheduler no heartbeat for '
                           f'{allowed:g} s while it held chunk '
                           f'{holds[worker][0]} (hung, stopped or cut off; its log may tell '
                           'why)', holds[worker][0])
                return True
        return False

    def stop(self):
        """Stop watching (and wait for the thread)."""
        self.stopping.set()
        self.thread.join()


class DaskExecutor:
    """
    Run the chunks on a Dask cluster through a ``distributed.Client``.

    Chunks are submitted a few per worker thread ahead (:data:`IN_FLIGHT_PER_THREAD`) and
    gathered as they complete (in order: no more than :data:`AHEAD_PER_THREAD` a thread
    beyond the next one to hand on); each future is released once its result is here. Dask
    re-runs the tasks of a worker that dies (up to its ``allowed-failures``); as the chunk
    functions are pure, the result is the same.

    Every wait on the cluster is bounded: on the scheduler by :attr:`timeout`, on the
    workers by :attr:`workers_timeout` (:data:`CONNECT_TIMEOUT`, :data:`WORKERS_TIMEOUT`);
    what does not come in time is a :class:`~crane_absorber.errors.ClusterError`. While the
    executor is open, Dask's loggers print only what is critical (:data:`QUIET_LOGGERS`).

    Parameters
    ----------
    client : distributed.Client
    cluster : distributed.LocalCluster, optional
        A cluster this executor started and stops in :meth:`close`.
    workers_timeout : float, optional
        Seconds of :data:`WORKERS_TIMEOUT`.
    timeout : float, optional
        Seconds of :data:`CONNECT_TIMEOUT`.

    """

    def __init__(self, client, cluster=None, workers_timeout=None, timeout=None):
        self.client = client
        self.cluster = cluster
        self.warnings = []
        self.workers_timeout = WORKERS_TIMEOUT if workers_timeout is None else workers_timeout
        self.timeout = CONNECT_TIMEOUT if timeout is None else timeout
        self._quiet = contextlib.ExitStack()
        self._quiet.enter_context(_quiet_loggers())

    @classmethod
    def local(cls, workers, config=None, workers_timeout=None, timeout=None):
        """
        Start a LocalCluster of ``workers`` processes (one thread each) on 127.0.0.1.

        Each worker runs the compiled batch kernel on one thread (:data:`LOCAL_WORKER_ENV`),
        so that N workers use N cores and do not oversubscribe them. The cluster takes the
        Dask settings ``config`` (default :data:`LOCAL_CLUSTER_CONFIG`: no statistical
        profiler, rarer background work).
        """
        config = LOCAL_CLUSTER_CONFIG if config is None else config
        workers = check_positive_int('workers', workers)
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError as exc:
            raise ClusterError(f'--workers needs dask and distributed: {exc}') from None
        try:
            with dask.config.set(config):   # the scheduler, nannies and workers take it
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                       processes=True, host='127.0.0.1',
                                       dashboard_address='127.0.0.1:0',
                                       silence_logs=logging.ERROR, env=dict(LOCAL_WORKER_ENV))
        except (OSError, RuntimeError) as exc:
            raise ClusterError(f'cannot start a local cluster of {workers} workers: '
                               f'{cut(exc)}') from None
        return cls(Client(cluster), cluster, workers_timeout, timeout)

    @classmethod
    def connect(cls, address, timeout=None, workers_timeout=None):
        """
        Connect to the scheduler at ``address`` (``tcp://HOST:PORT``) and check its workers.

        The scheduler must be reached within ``timeout`` s (:data:`CONNECT_TIMEOUT`), send
        its Dask handshake within as long again (:func:`_handshake`: what listens there may
        be something else) and have a worker within ``workers_timeout`` s
        (:data:`WORKERS_TIMEOUT`); every worker must run the same crane_absorber code as
        this process (:func:`compare_workers`; differing numeric libraries go to
        :attr:`warnings`).
        """
        timeout = CONNECT_TIMEOUT if timeout is None else timeout
        address = str(address).strip()
        if not address:
            raise ParameterError('scheduler', address, 'a scheduler address such as '
                                 'tcp://HOST:PORT')
        try:
            from distributed import Client
        except ImportError as exc:
            raise ClusterError(f'--scheduler needs dask and distributed: {exc}') from None
        with _quiet_loggers():
            try:
                _handshake(address, timeout)
            except (OSError, ValueError, TypeError) as exc:
                raise ClusterError(f'cannot reach the Dask scheduler at {cut(address)} within '
                                   f'{timeout:g} s: {cut(exc)}') from None
            except _NoHandshake as exc:
                raise ClusterError(f'no Dask scheduler answered at {cut(address)} within '
                                   f'{timeout:g} s: {exc}; is it the address and port of a '
                                   f'dask scheduler? (${CONNECT_TIMEOUT_VARIABLE} to wait '
                                   'longer)') from None
            try:
                client = Client(address, timeout=timeout)
            except OSError as exc:
                raise ClusterError(f'cannot reach the Dask scheduler at {cut(address)} within '
                                   f'{timeout:g} s: {cut(exc)}') from None
            except Exception as exc:  # noqa: BLE001 - what answers is not a scheduler
                raise ClusterError(f'what answers at {cut(address)} speaks Dask but is no '
                                   f'scheduler that takes a client (a worker?): '
                                   f'{_reason(exc)}') from None
        runner = cls(client, workers_timeout=workers_timeout, timeout=timeout)
        try:
            runner.check_workers()
        except BaseException:
            client.close()
            raise
        return runner

    def check_workers(self, timeout=None):
        """
        Wait up to ``timeout`` s for a first worker, then check every worker's code.

        ``timeout`` defaults to this executor's :attr:`workers_timeout`.

        Raises
        ------
        ClusterError
            No worker in time, or one that cannot run or runs other crane_absorber code.

        """
        timeout = self.workers_timeout if timeout is None else timeout
        address = self.client.scheduler.address
        end = time.monotonic() + timeout
        while not self._threads():
            if time.monotonic() >= end:
                raise ClusterError(f'the Dask scheduler at {address} has no workers after '
                                   f'{timeout:g} s: start some, e.g. dask worker {address} '
                                   '--nthreads 1')
            time.sleep(min(0.1, timeout / 10.0))
        try:
            identities = self.client.run(worker_identity, on_error='return',
                                         callback_timeout=timeout)
        except TimeoutError:
            raise ClusterError(f'the workers of the Dask scheduler at {address} did not all '
                               f'answer the check of their code within {timeout:g} s (a hung '
                               f'worker? ${WORKERS_TIMEOUT_VARIABLE} to wait longer)') from None
        except OSError:
            raise ClusterError(f'the connection to the scheduler at {address} was lost (the '
                               'scheduler stopped or the network failed)') from None
        self.warnings = compare_workers(worker_identity(), identities)

    def _threads(self):
        """
        Return the scheduler's worker -> threads, asked within :attr:`timeout`.

        Raises
        ------
        ClusterError
            The connection to the scheduler is lost, or it did not answer in time.

        """
        address = self.client.scheduler.address
        lost = ClusterError(f'the connection to the scheduler at {address} was lost (the '
                            'scheduler stopped or the network failed)')
        if self.client.status != 'running':
            raise lost
        try:
            return self.client.nthreads(callback_timeout=self.timeout)
        except TimeoutError:
            raise ClusterError(f'the scheduler at {address} did not answer for '
                               f'{self.timeout:g} s (stopped, overloaded or cut off)') from None
        except OSError:
            raise lost from None

    @property
    def workers(self):
        """Return the number of workers the scheduler knows now."""
        return len(self._threads())

    def describe(self):
        """Return where the chunks run, as one phrase."""
        where = ('a local cluster' if self.cluster is not None
                 else f'the scheduler {self.client.scheduler.address}')
        threads = self._threads()
        return f'{where}: {len(threads)} workers, {sum(threads.values())} threads'

    def results(self, function, chunks, label, ordered=False, shared=()):
        """
        Yield ``(index, result)`` of every chunk as it completes; cancel the rest on exit.

        With ``ordered`` the results come in chunk order: one that completes early waits
        here for those before it, and no chunk is submitted more than
        :data:`AHEAD_PER_THREAD` chunks a worker thread ahead of the next one to hand on,
        so at most that many results are held.
        ``shared`` arguments are scattered to every worker once (each task refers to them:
        the scheduler keeps a finished task's arguments for a while, so a copy per task
        would cost memory per task).
        """
        from distributed import as_completed, KilledWorker

        token = uuid.uuid4().hex[:12]
        here = source_digest()
        threads = sum(self._threads().values())
        limit = max(2, IN_FLIGHT_PER_THREAD * threads)
        ahead = max(limit, AHEAD_PER_THREAD * threads)
        chunks = chunks if isinstance(chunks, Sequence) else list(chunks)
        state = {'submitted': 0, 'next': 0}
        pending = {}
        lock = threading.Lock()
        ready = {}
        # The results are fetched on the client's event loop as the chunks complete, not
        # by one blocking round trip per chunk from here; on this client's loop, not the
        # default client's (the last one made in this process: a map on the first of two
        # clusters hung there).
        queue = as_completed(loop=self.client.loop, with_results=True, raise_errors=False)
        try:
            sent = (_within(self.workers_timeout, self.client.scatter, list(shared),
                            broadcast=True, hash=False) if shared else [])
        except TimeoutError:
            raise ClusterError(f'{label}: the workers did not take the arguments every chunk '
                               f'shares within {self.workers_timeout:g} s (a hung worker? '
                               f'${WORKERS_TIMEOUT_VARIABLE} to wait longer)') from None
        except Exception as exc:  # noqa: BLE001 - Dask sends a worker's failure as text
            raise ClusterError(f'{label}: the workers did not take the arguments every chunk '
                               f'shares ({_reason(exc)}); every worker needs the same '
                               'crane_absorber as this process') from None

        def submit():
            while state['submitted'] < len(chunks) and len(pending) < limit and (
                    not ordered or state['submitted'] < state['next'] + ahead):
                index = state['submitted']
                future = self.client.submit(call_chunk_on_worker, function, sent,
                                            chunks[index].args,
                                            key=f'{label}-{token}-{index}', pure=False)
                with lock:
                    pending[future.key] = (index, future)
                queue.add(future)
                state['submitted'] += 1

        submit()
        watchdog = _Watchdog(self, pending, lock)

        def gave_up(index=None):
            if watchdog.chunk is not None:
                return ClusterError(f'{label}: {watchdog.reason}, so that chunk and the '
                                    'others not done were cancelled')
            with lock:
                index = min((i for i, _ in pending.values()), default=index)
            return ClusterError(f'{label}: {watchdog.reason}, so chunk {index} and the others '
                                'not done were cancelled')

        try:
            while True:
                # As as_completed's own iteration, but it also stops when the watchdog gave
                # up: a result fetched from a hung worker would not come back cancelled.
                while not (queue.has_ready() or queue.is_empty() or watchdog.fired):
                    with queue.thread_condition:
                        queue.thread_condition.wait(0.1)
                if watchdog.fired:
                    raise gave_up()
                if not queue.has_ready():
                    break
                future, result = next(queue)
                with lock:
                    index, _ = pending.pop(future.key)
                status = future.status
                future.release()            # the result is here: the scheduler may forget it
                if status == 'error':
                    exc = result[1]
                    if isinstance(exc, KilledWorker):
                        raise ClusterError(f'{label}: chunk {index} ended the worker that ran '
                                           f'it too often: {cut(exc)}') from None
                    if not isinstance(exc, OSError):
                        raise exc.with_traceback(result[2])     # a bug: as it is
                    result = exc
                if status != 'finished' and watchdog.fired:
                    raise gave_up(index)
                if status != 'finished' and self.client.status != 'running':
                    raise ClusterError(f'{label}: the connection to the scheduler at '
                                       f'{watchdog.address} was lost (the scheduler stopped '
                                       f'or the network failed), so chunk {index} and the '
                                       'others not done were cancelled') from None
                if status != 'finished':
                    # Cancelled by the scheduler (e.g. the connection to it was lost) or a
                    # comm failure: not the chunk's doing.
                    raise ClusterError(f'{label}: chunk {index} was lost with the cluster '
                                       f'({type(result).__name__}: {cut(result)})') from None
                source, worker, result = result
                if source != here:
                    raise ClusterError(f'{label}: chunk {index} was computed by other '
                                       f"crane_absorber code than this process's, on the "
                                       f'worker {worker} (source {source}, here {here}; one '
                                       'that joined after the check?): install the same code '
                                       'on every worker') from None
                if not ordered:
                    submit()
                    yield index, result
                    continue
                ready[index] = result
                while state['next'] in ready:
                    state['next'] += 1
                    submit()
                    yield state['next'] - 1, ready.pop(state['next'] - 1)
                submit()
        finally:
            watchdog.stop()
            ready.clear()
            if pending:
                self.client.cancel([future for _, future in pending.values()], force=True)
                pending.clear()
            for future in sent:
                future.release()

    def close(self):
        """
        Close the client (and stop the cluster this executor started); Dask's loggers back.

        The client waits at most :attr:`timeout` for the scheduler to take note (a lost
        scheduler does not).
        """
        try:
            with contextlib.suppress(Exception):     # lost with the cluster: nothing to do
                self.client.close(timeout=self.timeout)
            if self.cluster is not None:
                self.cluster.close()
                self.cluster = None
        finally:
            self._quiet.close()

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
