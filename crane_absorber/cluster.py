"""
The Dask cluster a study's chunks may run on: :class:`DaskExecutor` and its bounded waits.

:meth:`DaskExecutor.local` starts a LocalCluster, :meth:`DaskExecutor.connect` reaches an
existing ``dask scheduler`` (after probing its Dask handshake) and checks its workers' code
(:func:`~crane_absorber.worker_calls.compare_workers`); :meth:`DaskExecutor.results` runs the
chunks there while a watchdog thread gives up on a lost scheduler, a cluster without workers
or a hung worker that holds a chunk. Every wait on the cluster is bounded
(:data:`CONNECT_TIMEOUT` on the scheduler, :data:`WORKERS_TIMEOUT` on the workers); what does
not come in time is a :class:`~crane_absorber.errors.ClusterError`.

Dask (dask + distributed) is imported only inside :class:`DaskExecutor` and
:func:`_handshake`. No matplotlib, no rclpy. A core module: it imports only
:mod:`~crane_absorber.errors`, :mod:`~crane_absorber.kernels` and
:mod:`~crane_absorber.worker_calls` of the package. Its public names are also those of
:mod:`crane_absorber.execution` (which picks an executor and runs a study); the timeouts are
read here, so patch them here.
"""

from collections.abc import Sequence
import contextlib
import logging
import threading
import time
import uuid

from crane_absorber import kernels
from crane_absorber.errors import check_positive_int, ClusterError, cut, ParameterError
from crane_absorber.worker_calls import _reason, call_chunk_on_worker, compare_workers
from crane_absorber.worker_calls import source_digest, worker_identity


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

DASK_INSTALL = ('sudo apt install python3-dask python3-distributed (Ubuntu 24.04), or '
                'pip install dask distributed')
"""How to install Dask, an optional dependency (no rosdep key): what --workers and --scheduler
say when it is missing. The cluster tests run with the versions of .ci/requirements.txt and,
in .ci/compat, with Ubuntu 24.04's (2023.12.1)."""


def missing_dask(option, exc):
    """Return the :class:`ClusterError` of ``option`` (--workers, --scheduler) without Dask."""
    return ClusterError(f'{option} needs dask and distributed, which are not installed '
                        f'({cut(exc)}): install them with {DASK_INSTALL}')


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
            raise missing_dask('--workers', exc) from None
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
            raise missing_dask('--scheduler', exc) from None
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


__all__ = ['AHEAD_PER_THREAD', 'CONNECT_TIMEOUT', 'CONNECT_TIMEOUT_VARIABLE', 'DASK_INSTALL',
           'DaskExecutor', 'IN_FLIGHT_PER_THREAD', 'LOCAL_CLUSTER_CONFIG', 'LOCAL_WORKER_ENV',
           'QUIET_LOGGERS', 'WORKERS_TIMEOUT', 'WORKERS_TIMEOUT_VARIABLE', 'missing_dask']
