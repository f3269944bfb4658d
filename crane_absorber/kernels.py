"""
Compiled (numba) kernels of the specialised right-hand sides: the batch engine and the stepper.

The kernels are not written by hand: their source is generated from
:mod:`crane_absorber.rhs` (itself generated from :func:`crane_absorber.dynamics.accelerations`)
and compiled by numba, an optional dependency (``python3-numba``; ``numba`` on PyPI, pinned in
``.ci/requirements*.txt``).

- :func:`steady_batch`: RK4 of a batch of cranes with the running peak of the payload's and
  the absorber's swing (the measurement of :func:`crane_absorber.studies.steady.
  steady_amplitudes`) inside the kernel, specialised to the batch's :class:`~crane_absorber.
  rhs.Spec`. The cranes are split into contiguous blocks run on threads (the kernel releases
  the GIL); within a block, each step is one straight-line loop over the cranes that the
  compiler vectorises (4 cranes per AVX2 instruction), with its own sin/cos
  (:func:`batch_trig`, within 2 ulp of libm's) because a call to libm stops vectorisation.
  (LLVM inlines them; numba 0.58, Ubuntu 24.04's, leaves the loop scalar, with the same
  results. Forcing numba's own inlining made 0.58 compile for minutes.)
  Each crane's arithmetic is its own, so the result does not depend on the number of threads
  nor on the blocks.
- :func:`stepper`: ``advance(n, t0, steps, h, th1, th2, w1, w2, fields)`` of the live
  stepper, the general right-hand side (every input may change between two steps, so nothing
  is baked in and one compilation serves every crane), in two variants: with the terms of
  moving absorber masses and without them (:data:`crane_absorber.rhs.STILL`, what runs while
  the masses are still).

Compilation: the generated source is written to a cache directory (``CRANE_ABSORBER_CACHE``,
default ``~/.cache/crane_absorber``) and compiled with numba's ``cache=True``, so a kernel is
compiled once per machine (a few seconds each) and loaded from disk afterwards (under a
second with numba's import; ``bench/bench_batch.py`` and ``bench/bench_integrate.py`` print
both delays). :func:`available`
is False when numba is missing or ``CRANE_ABSORBER_JIT=0``; the callers then use the numpy
path (same equations, same results to rounding).
"""

import hashlib
import importlib.util
import os
import sys
import tempfile
import threading

from crane_absorber import rhs

ENV_JIT = 'CRANE_ABSORBER_JIT'
"""Environment variable: ``0`` turns the compiled kernels off (the numpy path runs)."""

ENV_THREADS = 'CRANE_ABSORBER_THREADS'
"""Environment variable: threads of the batch kernel (default: the CPUs of this process)."""

ENV_CACHE = 'CRANE_ABSORBER_CACHE'
"""Environment variable: directory of the generated kernel sources and numba's cache."""

_LOCK = threading.RLock()
_MODULES = {}
_STATE = {}


def available():
    """Return True when numba can be imported and the kernels are not turned off."""
    if os.environ.get(ENV_JIT, '1').strip() in ('0', 'no', 'off', 'false'):
        return False
    if 'numba' not in _STATE:
        try:
            import numba
            _STATE['numba'] = numba.__version__
        except ImportError:
            _STATE['numba'] = None
    return _STATE['numba'] is not None


def numba_version():
    """Return numba's version, or None when it is not there."""
    available()
    return _STATE.get('numba')


def default_threads():
    """Return the batch kernel's thread count: ``CRANE_ABSORBER_THREADS`` or the CPUs."""
    text = os.environ.get(ENV_THREADS, '').strip()
    if text:
        try:
            value = int(text)
        except ValueError:
            value = 0
        if value >= 1:
            return value
        from crane_absorber.errors import ParameterError
        raise ParameterError(ENV_THREADS, text, 'a whole number >= 1 of threads')
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:      # not on Linux
        return max(1, os.cpu_count() or 1)


def _cache_dir():
    base = os.environ.get(ENV_CACHE) or os.path.join(
        os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache'),
        'crane_absorber')
    path = os.path.join(base, f'kernels-py{sys.version_info[0]}{sys.version_info[1]}-'
                              f'numba{numba_version()}')
    try:
        os.makedirs(path, exist_ok=True)
        probe = os.path.join(path, '.write-probe')
        with open(probe, 'w'):
            pass
        os.remove(probe)
    except OSError:
        path = tempfile.mkdtemp(prefix='crane_absorber-kernels-')
    return path


def _load(source, tag):
    """Write ``source`` to the cache directory (once) and import it as a module."""
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    with _LOCK:
        if digest in _MODULES:
            return _MODULES[digest]
        directory = _cache_dir()
        name = f'crane_kernel_{tag}_{digest}'
        path = os.path.join(directory, name + '.py')
        if not os.path.isfile(path):
            part = f'{path}.{os.getpid()}.tmp'
            with open(part, 'w') as stream:
                stream.write(source)
            os.replace(part, path)
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module      # numba's cache finds the module by its name
        spec.loader.exec_module(module)
        _MODULES[digest] = module
        return module


_HEADER = """\
# Generated by crane_absorber.kernels from crane_absorber.dynamics.accelerations: do not edit.
from math import cos, fabs, isfinite, sin, sqrt

from numba import njit
import numpy as np


@njit(cache=True, nogil=True)
def crest(theta_a, rate_a, theta_b, rate_b, h):
    # Largest |angle| of the cubic Hermite interpolant over a step whose rate turns
    # (amplitude.hermite_coefficients / hermite_peak_float, on floats).
    delta = theta_b - theta_a
    va = h * rate_a
    vb = h * rate_b
    c2 = 3.0 * delta - 2.0 * va - vb
    c3 = -2.0 * delta + va + vb
    qa = 3.0 * c3
    qb = 2.0 * c2
    qc = va
    best = max(fabs(theta_a), fabs(theta_b))
    r1 = -1.0
    r2 = -1.0
    if qa == 0.0:
        if qb != 0.0:
            r1 = -qc / qb
    else:
        disc = qb * qb - 4.0 * qa * qc
        if disc < 0.0:
            return best
        q = -0.5 * (qb + (sqrt(disc) if qb >= 0.0 else -sqrt(disc)))
        if q != 0.0:
            r1 = q / qa
            r2 = qc / q
        else:
            r1 = -qb / (2.0 * qa)
    for s in (r1, r2):
        if 0.0 <= s <= 1.0:
            value = fabs(theta_a + s * (va + s * (c2 + s * c3)))
            if value > best:
                best = value
    return best
"""


def _indent(lines, depth):
    pad = '    ' * depth
    return ''.join(f'{pad}{line}\n' for line in lines)


_TRIG = """

# sin and cos for the batch kernel, written so that the loop over the cranes vectorises (no
# call, no branch): reduction by pi/2 in three parts, Taylor polynomials on [-pi/4, pi/4]
# (terms to x^17 and x^18, below half an ulp there), the quadrant by selects. Within 1 ulp of
# libm's; with both of one argument in one stage the compiler evaluates them once.
TWO_OVER_PI = 0.6366197723675814
PIO2_1 = 1.5707963267341256
PIO2_2 = 6.077100506506192e-11
PIO2_3 = 2.0222662487959506e-21


@njit(error_model='numpy')
def _sincos(x):
    k = floor(x * TWO_OVER_PI + 0.5)
    r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3
    z = r * r
    s = r + r * z * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0 + z * (
        1.0 / 362880.0 + z * (-1.0 / 39916800.0 + z * (1.0 / 6227020800.0 + z * (
            -1.0 / 1307674368000.0 + z * (1.0 / 355687428096000.0))))))))
    c = 1.0 + z * (-0.5 + z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40320.0 + z * (
        -1.0 / 3628800.0 + z * (1.0 / 479001600.0 + z * (-1.0 / 87178291200.0 + z * (
            1.0 / 20922789888000.0 + z * (-1.0 / 6402373705728000.0)))))))))
    q = k - 4.0 * floor(k * 0.25)
    odd = q == 1.0 or q == 3.0
    a = c if odd else s
    b = s if odd else c
    return (-a if q >= 2.0 else a), (-b if q == 1.0 or q == 2.0 else b)


@njit
def vsin(x):
    return _sincos(x)[0]


@njit
def vcos(x):
    return _sincos(x)[1]
"""


TILE = 256
"""Cranes integrated together through all their steps (their state fits the L1/L2 cache)."""


def _vector_lines(spec):
    """RK4 lines of ``spec`` with the vectorisable sin/cos."""
    import re

    return [re.sub(r'\b(sin|cos)\(', lambda m: 'v' + m.group(1) + '(', line)
            for line in rhs.rk4_lines(spec)]


def steady_source(spec):
    """
    Return the generated numba source of the steady-amplitude batch kernel for ``spec``.

    Per step, one loop over the block's cranes takes the RK4 step (straight-line code that
    the compiler vectorises), then, during the measurement, a second loop tracks the peaks;
    every ``check_every`` steps a third checks for divergence. Each crane's arithmetic is
    its own, so the result does not depend on how the cranes are split into blocks.
    """
    fields = spec.variables
    load = [f'p_{f} = fields[{k}, i]' for k, f in enumerate(fields)]
    step = _indent(load, 3) + """\
            th1 = sv[0, j]
            th2 = sv[1, j]
            w1 = sv[2, j]
            w2 = sv[3, j]
""" + _indent(_vector_lines(spec), 3) + """\
            sv[0, j] = th1
            sv[1, j] = th2
            sv[2, j] = w1
            sv[3, j] = w2
"""
    return _HEADER.replace('from math import cos, fabs, isfinite, sin, sqrt',
                           'from math import fabs, floor, isfinite, sqrt') + _TRIG + f"""

@njit(cache=True, nogil=True, error_model='numpy')
def tile(lo, hi, x0, fields, start, on_body2, first, steps, h, check_every, max_rate,
         out_peak, out_state, bad):
    # Cranes lo..hi-1: RK4 from t = 0 in `steps` steps of h, peaks tracked after step `first`.
    n = hi - lo
    if n <= 0:
        return
    sv = np.empty((4, n))
    s1 = sv[0]
    s2 = sv[1]
    s3 = sv[2]
    s4 = sv[3]
    peak_p = np.zeros(n)
    peak_a = np.zeros(n)
    prev = np.zeros((n, 4))
    act_prev = np.zeros(n, dtype=np.bool_)
    alive = np.ones(n, dtype=np.bool_)
    for j in range(n):
        for c in range(4):
            sv[c, j] = x0[lo + j, c]
    hh = 0.5 * h
    for k in range(steps):
        t = k * h
        for j in range(n):
            i = lo + j
{step}        done = k + 1
        if done % check_every == 0 or done == steps:
            for j in range(n):
                if alive[j]:
                    th1 = s1[j]
                    th2 = s2[j]
                    w1 = s3[j]
                    w2 = s4[j]
                    if not (isfinite(th1) and isfinite(th2) and isfinite(w1)
                            and isfinite(w2) and fabs(w1) <= max_rate
                            and fabs(w2) <= max_rate):
                        alive[j] = False
                        bad[lo + j] = done
                        out_state[lo + j, 0] = th1
                        out_state[lo + j, 1] = th2
                        out_state[lo + j, 2] = w1
                        out_state[lo + j, 3] = w2
        if k < first:
            continue
        tn = done * h
        for j in range(n):
            if on_body2[lo + j]:
                tp, rp, ta, ra = s2[j], s4[j], s1[j], s3[j]
            else:
                tp, rp, ta, ra = s1[j], s3[j], s2[j], s4[j]
            active = tn >= start[lo + j] - 1e-9 * max(1.0, fabs(tn))
            if active:
                peak_p[j] = max(peak_p[j], fabs(tp))
                peak_a[j] = max(peak_a[j], fabs(ta))
            if k > first and act_prev[j]:
                if prev[j, 1] * rp <= 0.0:
                    peak_p[j] = max(peak_p[j], crest(prev[j, 0], prev[j, 1], tp, rp, h))
                if prev[j, 3] * ra <= 0.0:
                    peak_a[j] = max(peak_a[j], crest(prev[j, 2], prev[j, 3], ta, ra, h))
            act_prev[j] = active
            prev[j, 0] = tp
            prev[j, 1] = rp
            prev[j, 2] = ta
            prev[j, 3] = ra
    for j in range(n):
        out_peak[lo + j, 0] = peak_p[j]
        out_peak[lo + j, 1] = peak_a[j]
        if alive[j]:
            out_state[lo + j, 0] = s1[j]
            out_state[lo + j, 1] = s2[j]
            out_state[lo + j, 2] = s3[j]
            out_state[lo + j, 3] = s4[j]


@njit(cache=True, nogil=True)
def steady(lo, hi, x0, fields, start, on_body2, first, steps, h, check_every, max_rate,
           out_peak, out_state, bad):
    # Tiles of {TILE} cranes, each through all its steps: the tile's state stays in cache.
    for b in range(lo, hi, {TILE}):
        tile(b, min(b + {TILE}, hi), x0, fields, start, on_body2, first, steps, h,
             check_every, max_rate, out_peak, out_state, bad)
"""


def stepper_source(spec=rhs.GENERAL):
    """
    Return the generated numba source of the live stepper's ``advance``.

    ``spec`` is :data:`~crane_absorber.rhs.GENERAL` (every field a variable) or
    :data:`~crane_absorber.rhs.STILL` (the same with the absorber masses still); either way
    ``fields`` holds every :class:`~crane_absorber.dynamics.Params` field in its order.
    """
    load = [f'p_{f} = fields[{rhs.FIELDS.index(f)}]' for f in spec.variables]
    check = '        if not (isfinite(th1) and isfinite(th2) and isfinite(w1) and isfinite(w2)):'
    return _HEADER + f"""

@njit(cache=True, nogil=True)
def advance(n, t0, k0, h, th1, th2, w1, w2, fields, max_rate):
    # n RK4 steps from step k0 (t = t0 + k h); stops at the first non-finite or runaway state.
    # Returns the last good state, the bad state, the steps taken and a status
    # (0 ok, 1 non-finite, 2 runaway).
{_indent(load, 1)}    for j in range(n):
        t = t0 + (k0 + j) * h
        g1 = th1
        g2 = th2
        g3 = w1
        g4 = w2
{_indent(rhs.rk4_lines(spec), 2)}{check}
            return g1, g2, g3, g4, th1, th2, w1, w2, j, 1
        if fabs(w1) > max_rate or fabs(w2) > max_rate:
            return g1, g2, g3, g4, th1, th2, w1, w2, j, 2
    return th1, th2, w1, w2, th1, th2, w1, w2, n, 0
"""


def batch_trig():
    """Return ``(sin, cos)`` of the batch kernel, compiled (for tests and comparisons)."""
    source = (_HEADER.replace('from math import cos, fabs, isfinite, sin, sqrt',
                              'from math import floor') + _TRIG)
    module = _load(source, 'trig')
    return module.vsin, module.vcos


def steady_kernel(spec):
    """Return the compiled batch kernel for ``spec`` (compiled or loaded on first use)."""
    return _load(steady_source(spec), 'steady').steady


def stepper(spec=rhs.GENERAL):
    """Return the live stepper's compiled ``advance`` for ``spec`` (compiled or loaded once)."""
    return _load(stepper_source(spec), 'stepper').advance


def warm_stepper(spec=rhs.GENERAL):
    """Compile (or load) a stepper kernel now, e.g. before a live loop's first tick."""
    func = stepper(spec)
    func(0, 0.0, 0, 0.01, 0.0, 0.0, 0.0, 0.0, tuple(0.0 for _ in rhs.FIELDS), 1.0)
    return func


def steady_batch(spec, x0, fields, start, on_body2, first, steps, h, check_every, max_rate,
                 threads=None):
    """
    Run the batch kernel of ``spec`` over every crane, split over ``threads`` threads.

    Parameters
    ----------
    spec : rhs.Spec
        What the right-hand side knows in advance (:func:`crane_absorber.rhs.spec_of`).
    x0 : ndarray, shape (n, 4)
        Initial states.
    fields : ndarray, shape (len(spec.variables), n)
        The variable fields of every crane.
    start : ndarray, shape (n,)
        Start of each crane's measurement, s.
    on_body2 : ndarray of bool, shape (n,)
        The payload is body 2 (th2).
    first, steps : int
        Tracking begins after step ``first``; ``steps`` steps from t = 0.
    h : float
        Step, s.
    check_every : int
        Steps between divergence checks (and at the end).
    max_rate : float
        Runaway rate, rad/s.
    threads : int, optional
        Default :func:`default_threads`.

    Returns
    -------
    peak : ndarray, shape (n, 2)
        Payload and absorber max |angle| over the measurement, rad.
    state : ndarray, shape (n, 4)
        Final state (the state at the failed check for a diverged crane).
    bad : ndarray of int, shape (n,)
        Step of the check at which a crane diverged, -1 when it did not.

    """
    import numpy as np

    kernel = steady_kernel(spec)
    n = x0.shape[0]
    peak = np.zeros((n, 2))
    state = np.zeros((n, 4))
    bad = np.full(n, -1, dtype=np.int64)
    threads = default_threads() if threads is None else int(threads)
    blocks = max(1, min(threads, n))
    edges = [n * b // blocks for b in range(blocks + 1)]
    args = (x0, fields, start, on_body2, int(first), int(steps), float(h), int(check_every),
            float(max_rate), peak, state, bad)
    if blocks == 1:
        kernel(0, n, *args)
    else:
        errors = []

        def run(lo, hi):
            try:
                kernel(lo, hi, *args)
            except BaseException as exc:  # handed to the caller below
                errors.append(exc)

        kernel(0, 0, *args)  # compile (or load) once, before the threads start
        workers = [threading.Thread(target=run, args=(edges[b], edges[b + 1]))
                   for b in range(blocks)]
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join()
        if errors:
            raise errors[0]
    return peak, state, bad
