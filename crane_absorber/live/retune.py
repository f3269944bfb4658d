"""
The retune grid: what a retune mode sets on the absorber at a cable length, cached.

A retune mode ('den_hartog', 'optimal', 'paper_den_hartog') is evaluated on a grid of cable
lengths ``origin + k step`` (each grid length once per crane and mode) and interpolated
linearly in between, so the target of the absorber moves continuously with the cable.
'optimal' costs a fraction of a second for the first grid length and a few milliseconds for
each next one, warm-started from its neighbour. The live engine and the offline descent share
one :class:`RetuneGrid` each; no ROS in here.
"""

import collections
import math
import queue
import sys
import threading
import time

from crane_absorber import cases
from crane_absorber.errors import ModelError, RetunePending
from crane_absorber.live.child import Child, ChildDied

RETUNE_FAILURES = (ModelError, ValueError, ArithmeticError)
"""What a retune rule raises when it has no answer for a crane at a cable length."""

SWITCH_INTERVAL = 0.001
"""Python's thread switch interval while a retune worker exists, s."""

CACHE_LIMIT = 1000
"""Grid values kept; the cache starts afresh beyond this."""

PREFETCH_LIMIT = 200
"""Most grid lengths queued ahead of the hoist at once (background grids)."""

CHILD_PROCESS = True
"""Whether a :class:`RetuneWorker` computes in a child process by default (else its thread)."""

RESTART_DELAYS = (0.0, 1.0, 2.0, 4.0, 8.0, 16.0, 30.0)
"""Wait before a new child after the n-th death in a row, s (the last value repeats)."""

THREAD_AFTER = 4
"""Deaths in a row after which a job that would wait for a new child runs in the thread."""

THREAD_PAUSE = 0.005
"""
Sleep of the thread's tuning search before each frequency response it builds, s.

One response costs about 1 ms, so the search holds the GIL about a sixth of its time (and
takes about six times as long); ``bench/bench_retune_child.py`` measures the loop beside it.
"""

WATCH_INTERVAL = 0.5
"""How often an idle worker checks that its child is alive, s."""

DEATH_HOLD = 60.0
"""How long after a death of the child :meth:`RetuneWorker.degraded` stays True, s."""


class RetuneWorker:
    """
    One daemon thread that computes grid values for a background :class:`RetuneGrid`.

    Jobs run in the order they were asked for; each grid length is queued once. The thread
    starts with the first job; :meth:`close` ends it after the job in hand.

    With ``processes`` (the default) the thread hands the computation of the default retune
    rule to one child process (:meth:`run`) and waits for it without holding the GIL: a
    tuning search in a thread of the live process held the GIL for most of its time, and
    a 10 ms loop beside it woke 1.1 ms late at the median and 11 ms at the 99th percentile,
    against 0.15 ms with the search in the child (``bench/bench_retune_child.py``). The
    child (:mod:`crane_absorber.live.child`) is started with the first job (about a second,
    to import scipy) and ends with :meth:`close` or with the parent. It computes exactly
    what the thread would (the same function on the same arguments).

    A child that dies (during a job, or idle: checked every :data:`WATCH_INTERVAL`) is
    reported at once: counted (:attr:`process_failures`), described (:attr:`last_death`: the
    exit signal or status and what happens next) and queued as one line in :attr:`events`
    for the log (one per death; the restart delays bound their rate). A new child is started
    after :data:`RESTART_DELAYS` (at once after a first death, then 1, 2, 4 ... 30 s while it
    keeps dying); the job in hand waits for it (the live loop never waits for a retune).
    After :data:`THREAD_AFTER` deaths in a row, a job that would wait is computed in the
    thread instead, its search sleeping :data:`THREAD_PAUSE` before each frequency response
    so that it never holds the GIL long; the next job after the delay tries a new child
    again, and an answer from a child ends the run of deaths.
    """

    def __init__(self, processes=None):
        """
        Start with no thread, no child process and no jobs.

        ``processes`` None: :data:`CHILD_PROCESS`.

        The worker shares the GIL with the live loop while it books its results: the
        process's thread switch interval is shortened to at most :data:`SWITCH_INTERVAL`.
        """
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL))
        self._jobs = queue.Queue()
        self._thread = None
        self._closed = False
        self._closing = threading.Event()
        self.busy = False
        self.processes = CHILD_PROCESS if processes is None else processes
        self._child = Child()
        self.process_jobs = 0
        self.process_failures = 0
        self.thread_jobs = 0
        self.pauses = 0
        self.deaths_in_a_row = 0
        self.last_death = ''
        self.events = collections.deque(maxlen=20)
        self._next_start = -math.inf
        self.died_at = -math.inf

    def run(self, function, *args):
        """
        Return ``function(*args)``, computed in the child process when there is one.

        Called on the worker thread; ``function`` and its arguments must pickle. What
        ``function`` raises is raised here. Raises :class:`ChildDied` when the worker is
        closed while the job waits for a new child.
        """
        while self.processes:
            if self._child.ended():
                self._died(idle=True)
            wait = self._next_start - time.monotonic()
            if wait > 0.0:
                if self.deaths_in_a_row >= THREAD_AFTER:
                    break                   # the thread, until a new child may start
                if self._closing.wait(wait):
                    raise ChildDied('the retune worker closed while waiting for a new process')
            try:
                result = self._child.call(function, *args)
            except ChildDied:
                self._died()
                continue
            except Exception:
                self.deaths_in_a_row = 0        # it answered: what the function raised
                raise
            self.process_jobs += 1
            self.deaths_in_a_row = 0
            return result
        self.thread_jobs += 1
        if not self.processes:
            return function(*args)          # the thread by choice: no pause
        from crane_absorber.tuning import spectrum
        with spectrum.paced(self._pause):
            return function(*args)

    def _pause(self):
        """Let the live loop have the GIL for a while (between two frequency responses)."""
        self.pauses += 1
        time.sleep(THREAD_PAUSE)

    def _died(self, idle=False):
        """Count, describe and report a death of the child; set when the next may start."""
        self.process_failures += 1
        self.deaths_in_a_row += 1
        n = self.deaths_in_a_row
        delay = RESTART_DELAYS[min(n, len(RESTART_DELAYS)) - 1]
        now = time.monotonic()
        self.died_at = now
        self._next_start = now + delay
        start = self._child.starts + 1
        if idle:
            then = 'a new one starts with the next retune' + \
                (f', in {delay:g} s at the earliest' if delay else '')
        elif not delay:
            then = f'restarted at once (start {start})'
        elif n < THREAD_AFTER:
            then = f'the retune waits for a new one in {delay:g} s (start {start})'
        else:
            then = f'{n} deaths in a row: searching in a thread (paced) until a new one ' \
                f'in {delay:g} s'
        self.last_death = (f'retune process {self._child.last_exit} '
                           f'{"while idle" if idle else "during a retune"} '
                           f'(death {self.process_failures}); {then}')
        self.events.append(self.last_death)

    @property
    def fallback(self):
        """Return where the next job is computed, for the diagnostics (a short text)."""
        if not self.processes:
            return 'in a thread'
        wait = self._next_start - time.monotonic()
        if wait > 0.0:
            if self.deaths_in_a_row >= THREAD_AFTER:
                return f'in a thread (paced), a new process in {math.ceil(wait)} s'
            return f'a new process in {math.ceil(wait)} s'
        pid = self._child.pid
        return f'child process {pid}' if pid is not None else 'child process (not started)'

    def degraded(self):
        """
        Return True from a death of the child until a child answered and :data:`DEATH_HOLD`.

        That is: while no child has answered since the last death, and for
        :data:`DEATH_HOLD` s after it whatever happened since.
        """
        return bool(self.processes) and (
            self.deaths_in_a_row > 0 or time.monotonic() - self.died_at < DEATH_HOLD)

    @property
    def child_pid(self):
        """Return the process id of the child (None: none running)."""
        return self._child.pid

    def submit(self, job):
        """Run ``job()`` on the worker thread, after the jobs already queued."""
        if self._closed:
            return
        self._jobs.put(job)
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name='crane_absorber retune',
                                            daemon=True)
            self._thread.start()

    def _run(self):
        while True:
            try:
                job = self._jobs.get(timeout=WATCH_INTERVAL if self._child.pid else None)
            except queue.Empty:
                if self._child.ended():     # died while idle: reported now, not at the next job
                    self._died(idle=True)
                continue
            if job is None:
                self._child.stop()
                return
            self.busy = True
            try:
                job()
            finally:
                self.busy = False

    @property
    def queued(self):
        """Return how many jobs wait (the one in hand not counted)."""
        return self._jobs.qsize()

    def wait(self, timeout=None):
        """Wait until every queued job is done (tests, benchmarks); return True if so."""
        done = threading.Event()
        self.submit(done.set)
        return done.wait(timeout)

    def close(self):
        """Stop taking jobs; the thread (and the child) end after the job in hand."""
        if not self._closed:
            self._closed = True
            self._closing.set()
            self._jobs.put(None)
            if self._thread is None:
                self._child.stop()


def default_retune(crane, mode, cable_length, start=None):
    """Call :func:`crane_absorber.tuning.retune`, imported on first use (it pulls in scipy)."""
    from crane_absorber import tuning
    if start is None:
        return tuning.retune(crane, mode, cable_length)
    return tuning.retune(crane, mode, cable_length, start=start)


class RetuneGrid:
    """
    Tuned absorber fields of a retune mode on a grid of cable lengths, cached.

    Parameters
    ----------
    retune : callable, optional
        ``retune(crane, mode, cable_length) -> Crane``; default :func:`default_retune`
        (:func:`crane_absorber.tuning.retune`). Only the default is warm-started.
    worker : RetuneWorker, optional
        None (default): a missing grid value is computed at once, the caller waits (offline
        descent, an external clock: deterministic). A worker: a missing value is queued on
        it and :meth:`at` raises :class:`RetunePending` until it is ready (the live loop
        never waits); :attr:`background` switches between the two.

    Attributes
    ----------
    retunes : int
        Grid values computed.
    failures : int
        Grid values for which the rule had no answer (each is remembered and raised again).
    errors : list of str
        The first five failures, with their grid length.

    """

    def __init__(self, retune=None, worker=None):
        """Start with an empty cache."""
        self.retune = default_retune if retune is None else retune
        self.retunes = 0
        self.failures = 0
        self.errors = []
        self._cache = {}
        self._pending = set()
        self.worker = worker
        self.background = worker is not None

    def cached(self, crane, mode, length, step, origin):
        """
        Return True if the grid values that :meth:`target` needs at ``length`` are known.

        Known answers and known failures count; nothing is computed or queued.
        """
        position = max(0.0, (length - origin) / step)
        index = math.floor(position + 1e-9)
        indices = (index,) if position - index < 1e-9 else (index, index + 1)
        return all((mode, origin + i * step, crane) in self._cache for i in indices)

    def prefetch(self, crane, mode, start, end, step, origin):
        """
        Queue the grid values between cable lengths ``start`` and ``end`` (m), in that order.

        Background grids only (nothing happens otherwise); at most :data:`PREFETCH_LIMIT`
        lengths are queued by one call. The values are then ready when the hoist gets there.
        """
        if not self.background or mode == 'manual':
            return
        first = max(0, math.floor(max(0.0, (start - origin) / step) + 1e-9))
        last = max(0, math.ceil(max(0.0, (end - origin) / step) - 1e-9))
        way = 1 if last >= first else -1
        for index in range(first, last + way, way)[:PREFETCH_LIMIT]:
            self._queue(crane, mode, index, step, origin)

    def _queue(self, crane, mode, index, step, origin):
        """Queue one grid value on the worker unless it is known or queued; return its key."""
        key = (mode, origin + index * step, crane)
        if key not in self._cache and key not in self._pending:
            self._pending.add(key)
            self.worker.submit(lambda: self._fill(key, crane, mode, index, step, origin))
        return key

    def _fill(self, key, crane, mode, index, step, origin):
        """Compute one grid value on the worker thread (a bug is stored as a failure)."""
        try:
            if key not in self._cache:
                self._evaluate(key, crane, mode, index, step, origin, self.worker.run)
        except RETUNE_FAILURES:
            pass                            # remembered by _evaluate
        except Exception as exc:  # noqa: BLE001 - the loop must see it as a failure
            self._remember(key, ModelError(f'retune ({mode}) crashed: {exc!r}'))
        finally:
            self._pending.discard(key)

    def at(self, crane, mode, index, step, origin):
        """
        Return the absorber fields that ``mode`` sets at grid length ``origin + index step``.

        The fields are the kind's retuned field (:data:`crane_absorber.cases.RETUNED_FIELDS`)
        and, for 'den_hartog' and 'optimal', ``damping``. 'optimal' with the default rule
        starts its local search from the cached optimum at index - 1, else index + 1 (the
        global search when neither is cached): the start depends only on which grid lengths
        were computed before, never on time. Raises what the rule raised when it has no
        answer there (remembered: the rule is not asked again). A background grid raises
        :class:`RetunePending` for a value it has not got yet and queues it.
        """
        length = origin + index * step
        key = (mode, length, crane)
        cached = self._cache.get(key)
        if isinstance(cached, Exception):
            raise cached
        if cached is not None:
            return cached
        if self.background:
            self._queue(crane, mode, index, step, origin)
            raise RetunePending(f'retune ({mode}) at l = {length:.3f} m is being computed')
        return self._evaluate(key, crane, mode, index, step, origin)

    def _evaluate(self, key, crane, mode, index, step, origin, run=None):
        """
        Compute, count and remember one grid value; raise what the rule raised.

        ``run(function, *args)`` computes the default rule (the worker's child process);
        None: here.
        """
        length = key[1]
        try:
            tuned = self._compute(crane, mode, length, index, step, origin, run)
        except RETUNE_FAILURES as exc:
            self.failures += 1
            if len(self.errors) < 5:
                self.errors.append(f'retune ({mode}) at l = {length:.3f} m failed: {exc}')
            self._remember(key, exc)
            raise
        field = cases.RETUNED_FIELDS[crane.kind]
        fields = {field: float(getattr(tuned, field))}
        if mode in ('den_hartog', 'optimal'):
            fields['damping'] = float(tuned.damping)
        self._remember(key, fields)
        self.retunes += 1
        return fields

    def _compute(self, crane, mode, length, index, step, origin, run=None):
        """Return the retuned absorber at ``length``, warm-started where that is possible."""
        if self.retune is not default_retune:
            return self.retune(crane, mode, length).absorber
        start = None
        if mode == 'optimal':
            for near in (index - 1, index + 1):
                known = self._cache.get((mode, origin + near * step, crane))
                if known is not None and not isinstance(known, Exception):
                    start = crane.with_payload(cable_length=origin + near * step)
                    start = start.with_absorber(**known)
                    break
        if run is None:
            return default_retune(crane, mode, length, start=start).absorber
        return run(default_retune, crane, mode, length, start).absorber

    def _remember(self, key, value):
        if len(self._cache) > CACHE_LIMIT:
            self._cache.clear()
        self._cache[key] = value

    def target(self, crane, mode, length, step, origin):
        """
        Return the absorber fields of ``mode`` at cable length ``length``, m.

        The grid values at the lengths either side, interpolated linearly (one grid value
        when ``length`` is on the grid). Raises what the rule raised at either of them.
        """
        position = max(0.0, (length - origin) / step)
        index = math.floor(position + 1e-9)
        weight = position - index
        below = self.at(crane, mode, index, step, origin)
        if weight < 1e-9:
            return dict(below)
        above = self.at(crane, mode, index + 1, step, origin)
        return {k: below[k] + weight * (above[k] - below[k]) for k in below}
