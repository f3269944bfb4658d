"""
Compiled (numba) kernels of the specialised right-hand sides: the batch engine and the stepper.

The kernels are not written by hand: their source is generated from
:mod:`crane_absorber.rhs` (itself generated from :func:`crane_absorber.dynamics.accelerations`)
and compiled by numba, an optional dependency (``python3-numba``; ``numba`` on PyPI, pinned in
``.ci/requirements*.txt``).

- :func:`steady_batch`: RK4 of a batch of cranes with the running peak of the payload's and
  the absorber's swing (the measurement of :func:`crane_absorber.studies.steady.
  steady_amplitudes`) inside the kernel, specialised to the batch's :class:`~crane_absorber.
  rhs.Spec`. The cranes are cut into tiles of :data:`TILE` (tile b: cranes b TILE ..
  (b + 1) TILE - 1), each integrated through all its steps while its state stays in the
  cache; threads take the next tile when they finish one (the kernel releases the GIL).
  Within a tile, each step is one straight-line loop over the cranes that the compiler
  vectorises (4 cranes per AVX2 instruction), the four RK4 stages in registers, with its own
  sin/cos (:func:`batch_trig`, within 1 ulp of libm's, sin and cos of one angle from one
  range reduction; the forcing's sin at the later RK4 stages by the addition theorem from
  the one at stage 1) because a call to libm stops vectorisation, and with FMA contraction
  (numba's fastmath ``contract`` only). (LLVM inlines them; numba 0.58, Ubuntu 24.04's,
  leaves the loop scalar, with the same results to rounding. Forcing numba's own inlining
  made 0.58 compile for minutes.) Each crane's arithmetic is its own and each crane is
  always in the same place of the same tile, so the result does not depend on the number of
  threads.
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

import ast
import fractions
import functools
import hashlib
import importlib.util
import math
import os
import re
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


def run_tiles(kernel, n, args, threads=None, tile=None):
    """
    Run ``kernel(lo, hi, *args)`` over items 0..n-1 in tiles (default :data:`TILE`), on threads.

    Tile b is always items b tile .. (b + 1) tile - 1, whichever thread runs it, so every item
    goes through the same code (vector body or remainder) at any thread count. The threads
    take the next tile when they are done with one: a thread whose core is busy with other
    work takes fewer tiles instead of holding up the others. The kernel must release the GIL
    (``nogil``) and write each item's results only. The first error of a thread is raised
    here once every thread has stopped.
    """
    tile = TILE if tile is None else int(tile)
    threads = default_threads() if threads is None else int(threads)
    tiles = -(-n // tile)
    workers = max(1, min(threads, tiles))
    if workers == 1:
        kernel(0, n, *args)
        return
    errors = []
    queue = iter(range(tiles))
    lock = threading.Lock()

    def run():
        try:
            while not errors:
                with lock:
                    b = next(queue, None)
                if b is None:
                    return
                kernel(b * tile, min(n, (b + 1) * tile), *args)
        except BaseException as exc:  # handed to the caller below
            errors.append(exc)

    pool = [threading.Thread(target=run) for _ in range(workers)]
    for worker in pool:
        worker.start()
    for worker in pool:
        worker.join()
    if errors:
        raise errors[0]


def load(source, tag):
    """Import generated numba ``source`` through the kernel cache (for other generators)."""
    return _load(source, tag)


def cached(source, tag):
    """
    Return True if numba's cache holds a compilation of ``source`` (what :func:`load` loads).

    A look at the file names only (the source and numba's index of it), nothing imported:
    False means that the first use compiles (seconds), True that it loads (a fraction).
    """
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    if digest in _MODULES:
        return True
    name = f'crane_kernel_{tag}_{digest}'
    directory = _cache_dir()
    if not os.path.isfile(os.path.join(directory, name + '.py')):
        return False
    try:
        entries = os.listdir(os.path.join(directory, '__pycache__'))
    except OSError:
        return False
    return any(e.startswith(name + '.') and e.endswith('.nbi') for e in entries)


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


_FMA = """
FMA = {'contract'}
"""

# pi to 50 digits: exact enough for the economised polynomials below (their fit is to 1e-17).
_PI = fractions.Fraction(314159265358979323846264338327950288419716939937510, 10 ** 50)


@functools.lru_cache(maxsize=None)
def trig_coefficients(kind, keep=6, terms=14):
    """
    Return the polynomial of the batch kernel's ``sin`` or ``cos`` on [-pi/4, pi/4].

    ``sin r = r + r z P(z)`` and ``cos r = 1 - z / 2 + z^2 Q(z)`` with ``z = r^2``: the
    Taylor series of P (or Q) to ``terms`` terms, *economised* to ``keep`` coefficients
    (written in Chebyshev polynomials of z over [0, (pi/4)^2], the higher ones dropped), in
    exact rational arithmetic. What is dropped bounds the error of P (Q): below 2.1e-17
    (1.3e-18) with the default 6 coefficients, under 0.1 ulp of sin r (cos r), where the
    Taylor polynomial of the same accuracy needs 8 (Q: 8) terms. Returns
    ``(coefficients of z^0, z^1, ... as floats, bound of the dropped part)``.
    """
    fraction = fractions.Fraction
    if kind == 'sin':
        coef = [fraction((-1) ** (k + 1), math.factorial(2 * k + 3)) for k in range(terms)]
    else:
        coef = [fraction((-1) ** k, math.factorial(2 * k + 4)) for k in range(terms)]
    half = (_PI / 4) ** 2 / 2            # z = half (x + 1), x in [-1, 1]
    # The polynomial in x, then its Chebyshev coefficients (x^j in T_0 .. T_j).
    in_x = [fraction(0)] * terms
    for k, value in enumerate(coef):
        for j in range(k + 1):
            in_x[j] += value * math.comb(k, j) * half ** k
    cheb = [[fraction(1)], [fraction(0), fraction(1)]]
    while len(cheb) < terms:
        shifted = [fraction(0)] + [2 * v for v in cheb[-1]]
        for i, v in enumerate(cheb[-2]):
            shifted[i] -= v
        cheb.append(shifted)
    series = [fraction(0)] * terms
    rest = list(in_x)
    for k in range(terms - 1, -1, -1):
        series[k] = rest[k] / cheb[k][k]
        for i, v in enumerate(cheb[k]):
            rest[i] -= series[k] * v
    kept_x = [fraction(0)] * keep
    for k in range(keep):
        for i, v in enumerate(cheb[k]):
            kept_x[i] += series[k] * v
    # Back to z: x = z / half - 1.
    in_z = [fraction(0)] * keep
    for j, value in enumerate(kept_x):
        for i in range(j + 1):
            in_z[i] += value * math.comb(j, i) * (-1) ** (j - i) / half ** i
    return tuple(float(v) for v in in_z), float(sum(abs(v) for v in series[keep:]))


def _horner(coefficients):
    """Python source of the polynomial in ``z`` with these coefficients, by Horner's rule."""
    text = repr(coefficients[-1])
    for value in coefficients[-2::-1]:
        text = f'{value!r} + z * ({text})'
    return text


def _trig_source():
    """Return the numba source of the batch kernel's sin and cos."""
    sin_p, _ = trig_coefficients('sin')
    cos_q, _ = trig_coefficients('cos')
    return f"""

# sin and cos for the batch kernel, written so that the loop over the cranes vectorises (no
# call, no branch, no float -> int conversion): reduction by pi/2 in three parts, polynomials
# on [-pi/4, pi/4] (crane_absorber.kernels.trig_coefficients: Taylor series economised, their
# error below 0.1 ulp), the quadrant by selects. Within 1 ulp of libm's; with both of one
# argument in one stage the compiler evaluates them once. The rounding is np.floor's (a
# float): math.floor returns an integer, and a vector double -> int64 conversion does not
# exist before AVX-512, so LLVM would convert each lane in scalar code. 'contract' lets LLVM
# fuse a * b + c into one FMA (one rounding instead of two); no other fast-math flag is set,
# so NaN, infinities and the order of the operations are kept.
TWO_OVER_PI = 0.6366197723675814
PIO2_1 = 1.5707963267341256
PIO2_2 = 6.077100506506192e-11
PIO2_3 = 2.0222662487959506e-21


@njit(error_model='numpy', fastmath=FMA)
def _sincos(x):
    k = np.floor(x * TWO_OVER_PI + 0.5)
    r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3
    z = r * r
    s = r + r * z * ({_horner(sin_p)})
    c = 1.0 + z * (-0.5 + z * ({_horner(cos_q)}))
    q = k - 4.0 * np.floor(k * 0.25)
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
    return [re.sub(r'\b(sin|cos)\(', lambda m: 'v' + m.group(1) + '(', line)
            for line in rhs.rk4_lines(spec)]


def _slope_in_t(node):
    """Return ``c`` (an AST free of ``t``) if ``node`` is ``c * t + (terms free of t)``."""
    names = {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}
    if 't' not in names:
        return ast.Constant(0.0)
    if isinstance(node, ast.Name):
        return ast.Constant(1.0)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        inner = _slope_in_t(node.operand)
        return None if inner is None else ast.UnaryOp(ast.USub(), inner)
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)):
        a, b = _slope_in_t(node.left), _slope_in_t(node.right)
        if a is None or b is None:
            return None
        return ast.BinOp(a, type(node.op)(), b)
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult):
        for this, other in ((node.left, node.right), (node.right, node.left)):
            if 't' not in {n.id for n in ast.walk(other) if isinstance(n, ast.Name)}:
                inner = _slope_in_t(this)
                return None if inner is None else ast.BinOp(other, ast.Mult(), inner)
    return None


def _phase_rotations(lines):
    """
    Rewrite the sin/cos of the time alone (the forcing phase) at the later RK4 stages.

    A call ``vsin(A(t))`` whose argument depends on the time and the fields only, and is
    linear in the time, is evaluated once per step, at stage 1, with its partner ``vcos``
    (one range reduction); at ``t + hh`` and ``t + h`` (stages 2 to 4) the addition theorem
    gives it from those two and ``cos``/``sin`` of ``slope * hh`` and ``slope * h``,
    per-crane constants computed once per tile. Returns ``(lines, rotations)``,
    ``rotations`` a list of the slope expressions (source text), the rewritten lines reading
    ``rot<m>_c_hh, rot<m>_s_hh, rot<m>_c_h, rot<m>_s_h``.
    """
    parsed = []
    for line in lines:
        target, _, expr = line.partition(' = ')
        node = ast.parse(expr, mode='eval').body if ',' not in target else None
        parsed.append((target, node))
    state_free = {'t', 'h', 'hh'}

    def time_call(node):
        if not (isinstance(node, ast.Call) and getattr(node.func, 'id', '') in
                ('vsin', 'vcos') and len(node.args) == 1):
            return None
        names = {n.id for n in ast.walk(node.args[0]) if isinstance(n, ast.Name)}
        if 't' not in names or not all(n in state_free or n.startswith('p_') for n in names):
            return None
        return node.func.id, node.args[0]

    def shifted(arg, delta):
        class Shift(ast.NodeTransformer):
            def visit_Name(self, node):
                if node.id == 't':
                    return ast.parse(f'(t + {delta})', mode='eval').body
                return node
        return ast.dump(Shift().visit(ast.parse(ast.unparse(arg), mode='eval').body))

    out, rotations, later = list(lines), [], {}
    for index, (target, node) in enumerate(parsed):
        call = time_call(node) if node is not None else None
        if call is None:
            continue
        kind, arg = call
        key = ast.dump(arg)
        if key in later:                      # a later stage of a rotated phase
            m, delta = later[key]
            c, s = f'rot{m}_c_{delta}', f'rot{m}_s_{delta}'
            out[index] = (f'{target} = _ph{m}_s * {c} + _ph{m}_c * {s}' if kind == 'vsin'
                          else f'{target} = _ph{m}_c * {c} - _ph{m}_s * {s}')
            continue
        names = {n.id for n in ast.walk(arg) if isinstance(n, ast.Name)}
        slope = _slope_in_t(arg)
        if names & {'h', 'hh'} or slope is None:
            continue
        m = len(rotations)
        rotations.append(ast.unparse(slope))
        text = ast.unparse(arg)
        out[index] = (f'_ph{m}_s = vsin({text})\n_ph{m}_c = vcos({text})\n'
                      f'{target} = _ph{m}_{kind[1]}')
        for delta in ('hh', 'h'):
            later[shifted(arg, delta)] = (m, delta)
    return [part for line in out for part in line.split('\n')], rotations


def steady_source(spec):
    """
    Return the generated numba source of the steady-amplitude batch kernel for ``spec``.

    Per step, one loop over the tile's cranes takes the RK4 step (straight-line code that
    the compiler vectorises; the forcing phase's sin at the later stages by
    :func:`_phase_rotations`), then, during the measurement, a second loop tracks the peaks;
    every ``check_every`` steps a third checks for divergence. Each crane's arithmetic is
    its own, so the result does not depend on which thread runs which tile.
    """
    fields = spec.variables
    load = [f'p_{f} = fields[{k}, i]' for k, f in enumerate(fields)]
    lines, rotations = _phase_rotations(_vector_lines(spec))
    turns = []
    for m, slope in enumerate(rotations):
        turns += [f'rot[{4 * m + 2 * d}, j] = vcos(({slope}) * {delta})'
                  for d, delta in enumerate(('hh', 'h'))]
        turns += [f'rot[{4 * m + 2 * d + 1}, j] = vsin(({slope}) * {delta})'
                  for d, delta in enumerate(('hh', 'h'))]
    turn = (f"""\
    rot = np.empty(({max(1, 4 * len(rotations))}, n))
    for j in range(n):
        i = lo + j
""" + _indent(load + turns, 2)) if rotations else ''
    for m in range(len(rotations)):
        load += [f'rot{m}_{part}_{delta} = rot[{4 * m + 2 * d + k}, j]'
                 for d, delta in enumerate(('hh', 'h')) for k, part in enumerate('cs')]
    step = _indent(load, 3) + """\
            th1 = sv[0, j]
            th2 = sv[1, j]
            w1 = sv[2, j]
            w2 = sv[3, j]
""" + _indent(lines, 3) + """\
            sv[0, j] = th1
            sv[1, j] = th2
            sv[2, j] = w1
            sv[3, j] = w2
"""
    return _HEADER.replace('from math import cos, fabs, isfinite, sin, sqrt',
                           'from math import fabs, isfinite, sqrt') + _FMA + _trig_source() + f"""

@njit(cache=True, nogil=True, error_model='numpy', fastmath=FMA)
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
{turn}    for k in range(steps):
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
                              'from math import fabs, sqrt') + _FMA + _trig_source())
    module = _load(source, 'trig')
    return module.vsin, module.vcos


@functools.lru_cache(maxsize=256)
def steady_kernel(spec):
    """
    Return the compiled batch kernel for ``spec`` (compiled or loaded on first use).

    Kept per ``spec``: generating the source again costs milliseconds, a map's every chunk.
    """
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
    args = (x0, fields, start, on_body2, int(first), int(steps), float(h), int(check_every),
            float(max_rate), peak, state, bad)
    kernel(0, 0, *args)  # compile (or load) once, before any thread starts
    run_tiles(kernel, n, args, threads)
    return peak, state, bad
