"""
The spatial steady engine's vectorised kernel, generated from the one spatial model.

The planar batch kernel (:func:`crane_absorber.kernels.steady_batch`) made for the spatial
equations: the source of :func:`crane_absorber.spatial.dynamics.system`,
:func:`~crane_absorber.spatial.dynamics.solve_symmetric` (the 4x4 mass matrix solved by the
symmetric elimination the model itself uses, unrolled per lane) and the measurement
:func:`crane_absorber.spatial.swing.swing_key` is read and executed symbolically for a
:class:`Spec` (the fields uniform at 0, and the 0/1 flags, become constants; the branches on
``spherical`` and ``moving`` are taken; helpers are inlined; constants folded and dead code
removed with the rules of :mod:`crane_absorber.rhs`), into straight-line code of one RK4 step:

- tiles of :data:`crane_absorber.kernels.TILE` cranes in lanes, each tile through all its steps
  while its state stays in the cache, threads over the tiles (``CRANE_ABSORBER_THREADS``);
- the package's call-free sin/cos (:func:`crane_absorber.kernels.batch_trig`, within 1 ulp of
  libm's), FMA contraction and no other fast-math flag; the forcing's sin at the later stages
  by the addition theorem (:func:`crane_absorber.kernels._phase_rotations`);
- what depends on a crane's parameters alone (the sin/cos of the headings, products of
  fields) computed once per tile, not at every stage;
- the swing measurement of :func:`crane_absorber.spatial.steady.steady_amplitudes` once a
  step from the sin/cos that the first stage computes anyway: the swing key of a cable or
  link (radial), the angle of a tri-pendulum unit (per axis), their rates, and the crest of
  the cubic Hermite interpolant between two steps where a rate turns.

Each crane's arithmetic is its own and always in the same lane of the same tile, so the
result does not depend on the threads. :func:`c_rk4_source` emits the same RK4 lines as C
(the benchmarks' reference, ``bench/reference_spatial_rk4.py``).
"""

import ast
import functools
import textwrap
from typing import NamedTuple

from crane_absorber import kernels, rhs
from crane_absorber.errors import ParameterError
from crane_absorber.spatial import dynamics, model, swing

FIELDS = model.SpatialParams._fields

FLAGS = ('has_a', 'has_b', 'spherical', 'relative', 'payload_on_body2', 'follower', 'moving')
"""Fields that hold 0.0 / 1.0 switches: baked in with either value."""

STATE = ('q0', 'q1', 'q2', 'q3', 'r0', 'r1', 'r2', 'r3')
"""The kernel's names of (th1, ps1, qa, qb) and their rates."""

_HELPERS = {'body2_state': model.body2_state, 'hoist_state': model.hoist_state}


class Spec(NamedTuple):
    """
    What a specialised spatial right-hand side knows in advance.

    Attributes
    ----------
    constants : tuple of (str, float)
        Fields fixed at a value, sorted by name: uniform zeros of any field, and the flags.

    """

    constants: tuple

    @property
    def variables(self):
        """Return the fields that stay variables, in :class:`SpatialParams` order."""
        known = {name for name, _ in self.constants}
        return tuple(f for f in FIELDS if f not in known)


def spec_of(params):
    """
    Return the :class:`Spec` of a batch: its uniform zero fields and its uniform flags.

    ``spherical`` and ``moving`` are always known (one value per batch, as
    :func:`crane_absorber.spatial.model.stack_params` makes them).
    """
    import numpy as np

    constants = []
    for name, value in zip(FIELDS, params):
        values = np.asarray(value, dtype=float)
        if values.size == 0:
            continue
        first = float(values.flat[0])
        if not np.all(values == first):
            if name == 'spherical':
                raise ParameterError('spherical', 'mixed', 'one kind of body 2 in a batch: '
                                     'all spherical or all planar')
            if name != 'moving':
                continue
            first = 1.0             # some crane's masses move: their terms are evaluated
        if first == 0.0 or (name in FLAGS and first == 1.0):
            constants.append((name, first))
    return Spec(tuple(sorted(constants)))


# --------------------------------------------------------------------------------------------
# Symbolic execution of the model's straight-line source


def _names(node):
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


class _Flat:
    """Straight-line code of model functions run on symbolic inputs, for one :class:`Spec`."""

    def __init__(self, spec):
        self.known = dict(spec.constants)
        self.code = []          # [(name, expr)]
        self.seen = {}          # sin/cos call dump -> name (rhs._Trig)
        self.exprs = {}         # expr dump -> name (the same expression is computed once)
        self.count = 0

    def expr(self, node, env):
        """Substitute ``env`` into ``node``, fold, and hoist its sin/cos; return the expr."""
        class Sub(ast.NodeTransformer):
            def visit_Name(self, name):
                value = env.get(name.id)
                if value is None:
                    return name
                if isinstance(value, list):
                    raise TypeError(f'{name.id} is a tuple where a number is needed')
                return rhs._copy(value)
        node = rhs._Simplify({}, self.known).visit(Sub().visit(rhs._copy(node)))
        pre = []
        node = rhs._Trig(self.seen, pre).visit(node)
        for var, call in pre:
            self.code.append((var, call))
        return node

    def bind(self, name, node):
        """Return a constant, a name, or a new variable holding ``node``."""
        if rhs._const(node) or isinstance(node, ast.Name):
            return node
        key = ast.dump(node)
        if key not in self.exprs:
            self.count += 1
            var = f'{name}_{self.count}'
            self.code.append((var, node))
            self.exprs[key] = var
        return ast.Name(self.exprs[key], ast.Load())

    def values(self, node, env):
        if isinstance(node, ast.Tuple):
            return [self.values(e, env) for e in node.elts]
        if isinstance(node, ast.Name) and isinstance(env.get(node.id), list):
            return env[node.id]
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) in _HELPERS:
            helper = _HELPERS[node.func.id]
            names, _ = rhs._function_ast(helper)
            bind = {n: self.values(a, env) for n, a in zip(names, node.args)
                    if not (isinstance(a, ast.Name) and a.id == 'p')}
            return self.run(helper, bind)
        return self.expr(node, env)

    def assign(self, target, value, env):
        if isinstance(target, ast.Tuple):
            if not isinstance(value, list) or len(value) != len(target.elts):
                raise TypeError(f'cannot unpack into {ast.unparse(target)}')
            for t, v in zip(target.elts, value):
                self.assign(t, v, env)
        elif isinstance(value, list):
            env[target.id] = [v if isinstance(v, list) else self.bind(target.id, v)
                              for v in value]
        else:
            env[target.id] = self.bind(target.id, value)

    def block(self, body, env):
        for stmt in body:
            if isinstance(stmt, ast.Return):
                return self.values(stmt.value, env)
            if isinstance(stmt, ast.Assign):
                value = self.values(stmt.value, env)
                if len(stmt.targets) > 1 and not isinstance(value, list):
                    value = self.bind('v', value)
                for target in stmt.targets:
                    self.assign(target, value, env)
            elif isinstance(stmt, ast.If):
                test = self.expr(stmt.test, env)
                if not rhs._const(test):
                    raise TypeError(f'the branch on {ast.unparse(stmt.test)} is not known '
                                    'in advance')
                out = self.block(stmt.body if test.value else stmt.orelse, env)
                if out is not None:
                    return out
            elif not (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant)):
                raise TypeError(f'cannot specialise {ast.dump(stmt)[:60]}')
        return None

    def run(self, func, bind):
        """Run ``func`` on the symbolic arguments ``bind`` (name -> expr or list)."""
        _, body = rhs._function_ast(func)
        env = dict(bind)
        out = self.block(body, env)
        if out is None:
            raise TypeError(f'{func.__name__}: no return statement')
        return out


def _name(text):
    return ast.Name(text, ast.Load())


def _accelerations(flat, t, q, w):
    """Return the accelerations at (t, q, w) (exprs): system, then solve_symmetric."""
    args = dict(zip(('t', 'th1', 'ps1', 'qa', 'qb', 'w1', 'v1', 'wa', 'wb'), [t, *q, *w]))
    mass, rhs_ = flat.run(dynamics.system, args)
    return flat.run(dynamics.solve_symmetric, {'mass': mass, 'rhs': rhs_})


def _pick(on2, body, cable):
    """Return ``body`` where the payload is on body 2, else ``cable`` (exprs, elementwise)."""
    if on2 is not None:
        return list(body) if on2 else list(cable)
    return [ast.IfExp(ast.Compare(_name('p_payload_on_body2'), [ast.Gt()],
                                  [ast.Constant(0.5)]), b, c) for b, c in zip(body, cable)]


def _measure(flat, spec, q, w, axes=False):
    """
    Return the trackers' (value, rate) exprs at (q, w): payload, absorber, second unit.

    With ``axes``, two more: the payload's measures along x and along y
    (:func:`crane_absorber.spatial.swing.axis_measure`).
    """
    known = dict(spec.constants)
    cable = flat.run(swing.swing_key, {'th': q[0], 'ps': q[1], 'w': w[0], 'v': w[1]})
    extra = []
    if axes:
        along = flat.run(swing.axis_measure, {'th': q[0], 'ps': q[1], 'w': w[0], 'v': w[1]})
        extra = [list(along[:2]), list(along[2:])]
    if known['spherical']:
        body = flat.run(swing.swing_key, {'th': q[2], 'ps': q[3], 'w': w[2], 'v': w[3]})
        on2 = known.get('payload_on_body2')
        if axes:
            link = flat.run(swing.axis_measure, {'th': q[2], 'ps': q[3], 'w': w[2], 'v': w[3]})
            picked = _pick(on2, link, along)
            extra = [picked[:2], picked[2:]]
        return [_pick(on2, body, cable), _pick(on2, cable, body)] + extra
    return [cable, [q[2], w[2]], [q[3], w[3]]] + extra


class _Code(NamedTuple):
    const: tuple        # lines computed once per crane (parameters only)
    step: tuple         # lines of one RK4 step (and the measurement of its start)
    measure: tuple      # lines of the measurement alone (of the final state)
    trackers: int


def _lines(code, outs):
    """Live lines (dead-code elimination backwards from the output exprs), as text."""
    live = set().union(*(_names(e) for e in outs))
    kept = []
    for name, expr in reversed(code):
        if name in live:
            kept.append((name, expr))
            live |= _names(expr)
    return kept[::-1]


def _text(name, expr, trig='v'):
    class Rename(ast.NodeTransformer):
        def visit_Call(self, node):
            self.generic_visit(node)
            if getattr(node.func, 'id', None) in ('sin', 'cos'):
                node.func = _name(trig + node.func.id)
            return node
    return f'{name} = {ast.unparse(Rename().visit(rhs._copy(expr)))}'


@functools.lru_cache(maxsize=None)
def generated(spec, measure=True, axes=False):
    """
    Return the straight-line code of one RK4 step of ``spec`` (a :class:`_Code`).

    The stages as :func:`crane_absorber.spatial.integrate.rk4_components` (the same
    operations in the same order); with ``measure``, the trackers' values ``mv<k>`` of the
    state at the step's start from the first stage's sin/cos (with ``axes``, the payload's
    per-axis trackers too).
    """
    flat = _Flat(spec)
    t, h, hh = _name('t'), _name('h'), _name('hh')
    q = [_name(s) for s in STATE[:4]]
    w = [_name(s) for s in STATE[4:]]

    def lin(prefix, a, c, b):
        return [flat.bind(prefix, flat.expr(
            ast.BinOp(ai, ast.Add(), ast.BinOp(c, ast.Mult(), bi)), {})) for ai, bi in zip(a, b)]

    k1 = _accelerations(flat, t, q, w)
    outs = []
    tracked = 0
    if measure:
        trackers = _measure(flat, spec, q, w, axes)
        tracked = len(trackers)
        for m, (value, rate) in enumerate(trackers):
            flat.code += [(f'mv{2 * m}', value), (f'mv{2 * m + 1}', rate)]
            outs += [_name(f'mv{2 * m}'), _name(f'mv{2 * m + 1}')]
    u1 = lin('u1', w, hh, k1)
    t2 = ast.BinOp(t, ast.Add(), hh)
    k2 = _accelerations(flat, t2, lin('a2', q, hh, w), u1)
    u2 = lin('u2', w, hh, k2)
    k3 = _accelerations(flat, rhs._copy(t2), lin('a3', q, hh, u1), u2)
    u3 = lin('u3', w, h, k3)
    k4 = _accelerations(flat, ast.BinOp(t, ast.Add(), h), lin('a4', q, h, u2), u3)
    flat.code.append(('sixth', ast.BinOp(h, ast.Div(), ast.Constant(6.0))))
    six = _name('sixth')
    two = ast.Constant(2.0)

    def combine(x, a, b, c, d):
        inner = ast.BinOp(two, ast.Mult(), ast.BinOp(b, ast.Add(), c))
        total = ast.BinOp(ast.BinOp(a, ast.Add(), inner), ast.Add(), d)
        return flat.expr(ast.BinOp(x, ast.Add(), ast.BinOp(six, ast.Mult(), total)), {})

    for k in range(4):
        flat.code.append((f'n{k}', combine(q[k], w[k], u1[k], u2[k], u3[k])))
        flat.code.append((f'n{k + 4}', combine(w[k], k1[k], k2[k], k3[k], k4[k])))
    outs += [_name(f'n{k}') for k in range(8)]
    live = _lines(flat.code, outs)
    varying = {'t', *STATE}
    const, step = [], []
    for name, expr in live:
        if _names(expr) & varying:
            varying.add(name)
            step.append(_text(name, expr))
        else:
            const.append(_text(name, expr))
    only = _Flat(spec)
    meas = []
    if measure:
        for m, (value, rate) in enumerate(_measure(only, spec, q, w, axes)):
            only.code += [(f'mv{2 * m}', value), (f'mv{2 * m + 1}', rate)]
            meas += [_name(f'mv{2 * m}'), _name(f'mv{2 * m + 1}')]
    return _Code(tuple(const), tuple(step),
                 tuple(_text(n, e) for n, e in _lines(only.code, meas)), tracked)


def acceleration_source(spec):
    """
    Python source of ``accelerations(t, q0, .., r3, p, sin, cos)`` as the kernel computes it.

    The generated straight-line accelerations of ``spec`` (what each RK4 stage evaluates),
    with the general signature of :func:`crane_absorber.spatial.dynamics.
    accelerations_components` on floats or arrays: what the tests compare with the model.
    """
    flat = _Flat(spec)
    acc = _accelerations(flat, _name('t'), [_name(s) for s in STATE[:4]],
                         [_name(s) for s in STATE[4:]])
    flat.code += [(f'acc{k}', a) for k, a in enumerate(acc)]
    outs = [_name(f'acc{k}') for k in range(4)]
    lines = [_text(n, e, trig='') for n, e in _lines(flat.code, outs)]
    fields = sorted(n[2:] for n in _used(lines) if n.startswith('p_'))
    body = [f'p_{f} = p.{f}' for f in fields] + lines + ['return acc0, acc1, acc2, acc3']
    return (f'def accelerations(t, {", ".join(STATE)}, p, sin, cos):\n'
            + ''.join(f'    {line}\n' for line in body))


def _targets(lines):
    return [line.split(' = ', 1)[0] for line in lines]


def _used(lines):
    names = set()
    for line in lines:
        names |= _names(ast.parse(line.split(' = ', 1)[1], mode='eval').body)
    return names


def _indent(lines, depth):
    pad = '    ' * depth
    return ''.join(f'{pad}{line}\n' for line in lines)


def steady_source(spec, axes=False):
    """Return the generated numba source of the spatial steady kernel for ``spec``."""
    code = generated(spec, True, axes)
    fields = spec.variables
    step, rotations = kernels._phase_rotations(list(code.step))
    const = list(code.const)
    names = _targets(const)
    turns = []
    for m, slope in enumerate(rotations):
        for d, delta in enumerate(('hh', 'h')):
            turns.append(f'rot{m}_c_{delta} = vcos(({slope}) * {delta})')
            turns.append(f'rot{m}_s_{delta} = vsin(({slope}) * {delta})')
    names += _targets(turns)
    nt = code.trackers
    used = _used(step) | _used(code.measure)
    # One work array per tile, (rows, TILE): the state, the trackers' values, the crane
    # constants and the fields the loops read. Its shape is known when the kernel is compiled,
    # so the rows are a constant distance apart and the compiler vectorises the step loop
    # without the run-time alias checks between arrays that would stop it.
    rows = list(STATE) + [f'mv{k}' for k in range(2 * nt)]
    rows += [n for n in names if n in used]
    rows += [f'p_{f}' for f in fields if f'p_{f}' in used]
    row = {n: r for r, n in enumerate(rows)}
    needed = _used(const + turns) | used
    load = [f'p_{f} = fields[{k}, i]' for k, f in enumerate(fields) if f'p_{f}' in needed]
    store = [f'wk[{row[n]}, j] = {n}' for n in rows[8 + 2 * nt:]]
    fetch_step = [f'{n} = wk[{row[n]}, j]' for n in rows[8 + 2 * nt:] if n in _used(step)]
    fetch_meas = [f'{n} = wk[{row[n]}, j]' for n in rows[8 + 2 * nt:]
                  if n in _used(code.measure)]
    states = [f'{s} = wk[{c}, j]' for c, s in enumerate(STATE)]
    mv_store = [f'wk[{8 + k}, j] = mv{k}' for k in range(2 * nt)]
    save = [f'wk[{c}, j] = n{c}' for c in range(8)]
    tile = kernels.TILE
    return (kernels._HEADER.replace('from math import cos, fabs, isfinite, sin, sqrt',
                                    'from math import fabs, isfinite, sqrt')
            + kernels._FMA + kernels._trig_source() + f"""

@njit(cache=True, nogil=True, error_model='numpy', fastmath=FMA)
def tile(lo, hi, x0, fields, start, first, steps, h, check_every, max_rate, out_peak,
         out_state, bad):
    # Cranes lo..hi-1: RK4 from t = 0 in `steps` steps of h; the trackers' peaks from the
    # sample after step `first` on (sample k: the state at t = k h).
    n = hi - lo
    if n <= 0:
        return
    hh = 0.5 * h
    wk = np.empty(({len(rows)}, {tile}))
    for j in range(n):
        i = lo + j
        for c in range(8):
            wk[c, j] = x0[i, c]
{_indent(load + const + turns + store, 2)}    prev = np.zeros(({2 * nt}, n))
    peak = np.zeros(({nt}, n))
    act_prev = np.zeros(n, dtype=np.bool_)
    alive = np.ones(n, dtype=np.bool_)
    for k in range(steps + 1):
        t = k * h
        if k < steps:
            for j in range(n):
{_indent(fetch_step + states + step + mv_store + save, 4)}        else:
            for j in range(n):
{_indent(fetch_meas + states + list(code.measure) + mv_store, 4)}        if k > first:
            for j in range(n):
                active = t >= start[lo + j] - 1e-9 * max(1.0, fabs(t))
                for m in range({nt}):
                    v = wk[8 + 2 * m, j]
                    r = wk[9 + 2 * m, j]
                    if active:
                        peak[m, j] = max(peak[m, j], fabs(v))
                    if k > first + 1 and act_prev[j] and prev[2 * m + 1, j] * r <= 0.0:
                        peak[m, j] = max(peak[m, j],
                                         crest(prev[2 * m, j], prev[2 * m + 1, j], v, r, h))
                    prev[2 * m, j] = v
                    prev[2 * m + 1, j] = r
                act_prev[j] = active
        done = k + 1
        if k < steps and (done % check_every == 0 or done == steps):
            for j in range(n):
                if alive[j]:
                    ok = (fabs(wk[4, j]) <= max_rate and fabs(wk[5, j]) <= max_rate
                          and fabs(wk[6, j]) <= max_rate and fabs(wk[7, j]) <= max_rate)
                    for c in range(8):
                        ok = ok and isfinite(wk[c, j])
                    if not ok:
                        alive[j] = False
                        bad[lo + j] = done
                        for c in range(8):
                            out_state[lo + j, c] = wk[c, j]
    for j in range(n):
        for m in range({nt}):
            out_peak[lo + j, m] = peak[m, j]
        if alive[j]:
            for c in range(8):
                out_state[lo + j, c] = wk[c, j]


@njit(cache=True, nogil=True)
def steady(lo, hi, x0, fields, start, first, steps, h, check_every, max_rate, out_peak,
           out_state, bad):
    # Tiles of {tile} cranes, each through all its steps: the tile's state stays in cache.
    for b in range(lo, hi, {tile}):
        tile(b, min(b + {tile}, hi), x0, fields, start, first, steps, h, check_every,
             max_rate, out_peak, out_state, bad)
""")


@functools.lru_cache(maxsize=64)
def steady_kernel(spec, axes=False):
    """Return the compiled spatial steady kernel for ``spec`` (compiled or loaded once)."""
    return kernels.load(steady_source(spec, axes), 'spatial_lanes').steady


def steady_batch(spec, x0, fields, start, first, steps, h, check_every, max_rate,
                 threads=None, axes=False):
    """
    Run the spatial steady kernel of ``spec`` over every crane, on ``threads`` threads.

    Parameters
    ----------
    spec : Spec
        :func:`spec_of` the batch.
    x0 : ndarray, shape (n, 8)
        Initial states.
    fields : ndarray, shape (len(spec.variables), n)
        The variable fields of every crane.
    start : ndarray, shape (n,)
        Start of each crane's measurement, s.
    first, steps : int
        Tracking from the sample after step ``first``; ``steps`` steps from t = 0.
    h : float
        Step, s.
    check_every : int
        Steps between divergence checks (and at the end).
    max_rate : float
        Runaway rate, rad/s.
    threads : int, optional
        Default :func:`crane_absorber.kernels.default_threads`.
    axes : bool
        Also track the payload's per-axis measures (two more trackers, last).

    Returns
    -------
    peak : ndarray, shape (n, trackers)
        The trackers' largest |value| (swing keys of cables and links, unit angles; with
        ``axes`` the payload's |angle| along x and |y component| of its direction).
    state : ndarray, shape (n, 8)
        Final state (the state at the failed check for a diverged crane).
    bad : ndarray of int, shape (n,)
        Step of the check at which a crane diverged, -1 when it did not.

    """
    import numpy as np

    kernel = steady_kernel(spec, axes)
    n = x0.shape[0]
    peak = np.zeros((n, generated(spec, True, axes).trackers))
    state = np.zeros((n, 8))
    bad = np.full(n, -1, dtype=np.int64)
    args = (np.ascontiguousarray(x0, dtype=float), np.ascontiguousarray(fields, dtype=float),
            np.ascontiguousarray(start, dtype=float), int(first), int(steps), float(h),
            int(check_every), float(max_rate), peak, state, bad)
    kernel(0, 0, *args)      # compile (or load) once, before any thread starts
    kernels.run_tiles(kernel, n, args, threads)
    return peak, state, bad


# --------------------------------------------------------------------------------------------
# The same RK4 lines as C (the benchmarks' reference)


_C_OPS = {ast.Add: '+', ast.Sub: '-', ast.Mult: '*', ast.Div: '/', ast.Lt: '<', ast.Gt: '>',
          ast.LtE: '<=', ast.GtE: '>=', ast.Eq: '==', ast.NotEq: '!='}


def _c_expr(node):
    """C text of an expression of the generated lines (numbers, names, + - * /, sin, cos)."""
    if isinstance(node, ast.Constant):
        return f'{float(node.value)!r}'
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return f'(-{_c_expr(node.operand)})'
    if isinstance(node, ast.BinOp) and type(node.op) in _C_OPS:
        return f'({_c_expr(node.left)} {_C_OPS[type(node.op)]} {_c_expr(node.right)})'
    if isinstance(node, ast.Compare) and len(node.ops) == 1:
        return (f'((double)({_c_expr(node.left)} {_C_OPS[type(node.ops[0])]} '
                f'{_c_expr(node.comparators[0])}))')
    if isinstance(node, ast.IfExp):
        return f'({_c_expr(node.test)} ? {_c_expr(node.body)} : {_c_expr(node.orelse)})'
    if isinstance(node, ast.Call) and len(node.args) == 1:
        name = {'vsin': 'sin', 'vcos': 'cos', 'sin': 'sin', 'cos': 'cos', 'abs': 'fabs',
                'fabs': 'fabs', 'sqrt': 'sqrt'}[node.func.id]
        return f'{name}({_c_expr(node.args[0])})'
    raise TypeError(f'no C for {ast.unparse(node)}')


def c_lines(lines):
    """Return the generated Python lines as C declarations (``double name = expr;``)."""
    out = []
    for line in lines:
        name, expr = line.split(' = ', 1)
        out.append(f'double {name} = {_c_expr(ast.parse(expr, mode="eval").body)};')
    return out


def c_rk4_source(spec):
    """
    Return C source of ``rk4_batch(n, steps, h, threads, P, x)`` for ``spec``.

    The RK4 lines of :func:`generated` (without the measurement): libm's sin and cos at
    every stage, the crane constants computed once per block, ``#pragma omp simd`` over the
    cranes of a block of :data:`crane_absorber.kernels.TILE`, ``#pragma omp parallel for``
    over the blocks. ``P``: the variable fields, one row of n each; ``x``: 8 rows of n,
    updated in place.
    """
    code = generated(spec, measure=False)
    fields = spec.variables
    names = _targets(code.const)
    used = _used(code.step)
    keep = [n for n in names if n in used]
    tile = kernels.TILE
    load = [f'double p_{f} = P[{k} * (long)n + i];' for k, f in enumerate(fields)]
    used_c = _used(code.const)
    load_c = [line for line, f in zip(load, fields) if f'p_{f}' in used_c]
    load_s = [line for line, f in zip(load, fields) if f'p_{f}' in used]
    pad = ' ' * 16
    return f"""/* Generated by crane_absorber.spatial.vector from the spatial model. */
#include <math.h>
#include <stdlib.h>
#include <omp.h>
#define BLOCK {tile}

void rk4_batch(int n, int steps, double h, int threads, const double *restrict P,
               double *restrict x)
{{
    omp_set_num_threads(threads);
    #pragma omp parallel for schedule(dynamic, 1)
    for (int b = 0; b < n; b += BLOCK) {{
        int e = b + BLOCK < n ? b + BLOCK : n;
        double hh = 0.5 * h;
        double *cst = malloc(sizeof(double) * {max(1, len(keep))} * BLOCK);
        for (int i = b; i < e; ++i) {{
            int j = i - b;
{textwrap.indent(chr(10).join(load_c + c_lines(code.const)), ' ' * 12)}
{textwrap.indent(chr(10).join(f'cst[{k} * BLOCK + j] = {n};' for k, n in enumerate(keep)),
                 ' ' * 12)}
        }}
        for (int k = 0; k < steps; ++k) {{
            double t = k * h;
            #pragma omp simd
            for (int i = b; i < e; ++i) {{
                int j = i - b;
{textwrap.indent(chr(10).join(load_s), pad)}
{textwrap.indent(chr(10).join(f'double {n} = cst[{k} * BLOCK + j];'
                              for k, n in enumerate(keep)), pad)}
{textwrap.indent(chr(10).join(f'double {s} = x[{c} * (long)n + i];'
                              for c, s in enumerate(STATE)), pad)}
{textwrap.indent(chr(10).join(c_lines(code.step)), pad)}
{textwrap.indent(chr(10).join(f'x[{c} * (long)n + i] = n{c};' for c in range(8)), pad)}
            }}
        }}
        free(cst);
    }}
}}
"""
