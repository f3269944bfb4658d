"""
Right-hand sides specialised to one crane configuration, generated from the one model.

The source of truth stays :func:`crane_absorber.dynamics.accelerations`. This module reads
its source (and that of the straight-line helpers it calls, :func:`~crane_absorber.dynamics.
hoist_state`, :func:`~crane_absorber.dynamics.body2_state` and
:func:`~crane_absorber.dynamics.side_force`), inlines the helpers, and
rewrites the straight-line code for a :class:`Spec`: the fields of
:class:`~crane_absorber.dynamics.Params` known to be a constant (zero inputs, the 0/1 flags)
become that constant, every other field becomes a variable ``p_<field>``. Then:

- constants are folded and the identities ``x * 0 = 0``, ``x * 1 = x``, ``x + 0 = x``,
  ``x + (y - x) = y`` (the lock blend), ``sin(0) = 0``, ``cos(0) = 1`` applied, so a term
  whose input is absent is not evaluated at all (no hoisting, no lock, no extra force, no
  suspension motion in a steady-state map, no moving absorber masses);
- every ``sin``/``cos`` of the same argument is computed once (the side force's ``cos`` of the
  cable angle reuses the model's ``cos(th1)``);
- dead assignments are removed.

The result is Python source (:func:`acceleration_source`) that serves three back ends: the
same signature as :func:`~crane_absorber.dynamics.accelerations` on floats or numpy arrays
(:func:`specialise`, the batch integrator's and the tests' path), a fully inlined RK4 step
on floats (:func:`rk4_step_source`, the live stepper without numba), and the compiled
kernels of :mod:`crane_absorber.kernels`. No case is written twice by hand: a new term in
:func:`~crane_absorber.dynamics.accelerations` appears in every specialised path.

A specialised right-hand side equals the general one to rounding (``x * 0`` may be ``-0``
where the specialised one has ``0``; the lock blend differs by one rounding): the tests
check each against the general path to 1e-12 on random states.
"""

import ast
import functools
import inspect
import math
import textwrap
from typing import NamedTuple

from crane_absorber import dynamics
from crane_absorber.errors import DivergenceError

FLAGS = ('relative', 'payload_on_body2', 'follower', 'locked')
"""Fields that hold 0.0 / 1.0 switches: baked in with either value."""

FIELDS = dynamics.Params._fields

_INLINED = {'hoist_state': dynamics.hoist_state, 'body2_state': dynamics.body2_state,
            'side_force': dynamics.side_force}
_TRIG = ('sin', 'cos')


class Spec(NamedTuple):
    """
    What a specialised right-hand side knows in advance.

    Attributes
    ----------
    constants : tuple of (str, float)
        Fields fixed at a value, sorted by name: zeros of any field, and the flags.

    """

    constants: tuple

    @property
    def variables(self):
        """Return the fields that stay variables, in :class:`dynamics.Params` order."""
        known = {name for name, _ in self.constants}
        return tuple(f for f in FIELDS if f not in known)


GENERAL = Spec(())
"""The spec that knows nothing: every field a variable (the general path)."""

STILL = Spec(tuple(sorted((f, 0.0) for f in dynamics.MOTION_FIELDS)))
"""The general path with the absorber masses still (the moving-mass terms pruned)."""


def spec_of(params):
    """
    Return the :class:`Spec` of a parameter set: its zero fields and its flags.

    A field counts as known when it is one float (a uniform array field must first be
    made a float, e.g. by :func:`crane_absorber.integrate.compact_params`) that is 0.0, or a
    flag at 0.0 or 1.0.
    """
    constants = []
    for name, value in zip(FIELDS, params):
        if isinstance(value, (int, float)):
            value = float(value)
            if value == 0.0 or (name in FLAGS and value == 1.0):
                constants.append((name, value))
    return Spec(tuple(sorted(constants)))


# --------------------------------------------------------------------------------------------
# Reading the one definition


def _function_ast(func):
    tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    node = tree.body[0]
    body = [s for s in node.body
            if not (isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant))]
    return [a.arg for a in node.args.args], body


def _straight_line(func, prefix=''):
    """Return (argument names, [(target name, expr)], return exprs) of a helper or the model."""
    args, body = _function_ast(func)
    rename = {}
    assigns = []

    def local(name):
        return rename.get(name, name)

    class Rename(ast.NodeTransformer):
        def visit_Name(self, node):
            return ast.copy_location(ast.Name(local(node.id), ast.Load()), node)

    for stmt in body:
        if isinstance(stmt, ast.Return):
            value = Rename().visit(stmt.value)
            outs = value.elts if isinstance(value, ast.Tuple) else [value]
            return args, assigns, outs
        if not (isinstance(stmt, ast.Assign) and len(stmt.targets) == 1):
            raise TypeError(f'{func.__name__}: only assignments and one return can be '
                            f'specialised, not {ast.dump(stmt)[:60]}')
        target, value = stmt.targets[0], Rename().visit(stmt.value)
        names = target.elts if isinstance(target, ast.Tuple) else [target]
        if isinstance(value, ast.Call) and getattr(value.func, 'id', None) in _INLINED:
            helper = _INLINED[value.func.id]
            h_args, h_assigns, h_outs = _straight_line(helper, f'_{value.func.id}_')
            bind = dict(zip(h_args, value.args))
            for h_name, h_expr in h_assigns:
                assigns.append((h_name, _substitute(h_expr, bind)))
            values = [_substitute(e, bind) for e in h_outs]
        elif isinstance(value, ast.Tuple):
            values = value.elts
        else:
            values = [value]
        if len(values) != len(names):
            raise TypeError(f'{func.__name__}: unpacking {len(values)} into {len(names)}')
        for name_node, expr in zip(names, values):
            new = prefix + name_node.id
            assigns.append((new, expr))
            rename[name_node.id] = new
    raise TypeError(f'{func.__name__}: no return statement')


def _substitute(expr, bind):
    """Replace the names in ``bind`` by copies of their expressions."""
    class Sub(ast.NodeTransformer):
        def visit_Name(self, node):
            if node.id in bind:
                return _copy(bind[node.id])
            return node
    return Sub().visit(_copy(expr))


def _copy(node):
    return ast.parse(ast.unparse(node), mode='eval').body


# --------------------------------------------------------------------------------------------
# Rewriting for a spec


def _const(node):
    return isinstance(node, ast.Constant) and isinstance(node.value, (int, float))


def _is(node, value):
    return _const(node) and float(node.value) == value


def _num(value):
    return ast.Constant(float(value))


def _same(a, b):
    return ast.dump(a) == ast.dump(b)


class _Simplify(ast.NodeTransformer):
    """Fold constants and drop the terms of absent inputs, bottom-up."""

    def __init__(self, env, known):
        self.env = env          # name -> expr (a constant or a name) to substitute
        self.known = known      # field -> value

    def visit_Name(self, node):
        if node.id in self.env:
            return _copy(self.env[node.id])
        return node

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name) and node.value.id == 'p':
            if node.attr in self.known:
                return _num(self.known[node.attr])
            return ast.Name('p_' + node.attr, ast.Load())
        return self.generic_visit(node)

    def visit_UnaryOp(self, node):
        node = self.generic_visit(node)
        if isinstance(node.op, ast.USub):
            if _const(node.operand):
                return _num(-float(node.operand.value) + 0.0)
            if isinstance(node.operand, ast.UnaryOp) and isinstance(node.operand.op, ast.USub):
                return node.operand.operand
        return node

    def visit_Call(self, node):
        node = self.generic_visit(node)
        name = getattr(node.func, 'id', None)
        if name in _TRIG and len(node.args) == 1 and _const(node.args[0]):
            return _num(getattr(math, name)(float(node.args[0].value)))
        return node

    def visit_BinOp(self, node):
        node = self.generic_visit(node)
        a, b, op = node.left, node.right, node.op
        if _const(a) and _const(b):
            x, y = float(a.value), float(b.value)
            if isinstance(op, ast.Add):
                return _num(x + y)
            if isinstance(op, ast.Sub):
                return _num(x - y)
            if isinstance(op, ast.Mult):
                return _num(x * y)
            if isinstance(op, ast.Div) and y != 0.0:
                return _num(x / y)
        if isinstance(op, ast.Mult):
            if _is(a, 0.0) or _is(b, 0.0):
                return _num(0.0)
            if _is(a, 1.0):
                return b
            if _is(b, 1.0):
                return a
        elif isinstance(op, ast.Div):
            if _is(a, 0.0):
                return _num(0.0)
            if _is(b, 1.0):
                return a
        elif isinstance(op, ast.Add):
            if _is(a, 0.0):
                return b
            if _is(b, 0.0):
                return a
            # The lock blend x + (y - x) with the flag at 1: y.
            if isinstance(b, ast.BinOp) and isinstance(b.op, ast.Sub) and _same(b.right, a):
                return b.left
        elif isinstance(op, ast.Sub):
            if _is(b, 0.0):
                return a
            if _is(a, 0.0):
                return ast.UnaryOp(ast.USub(), b)
        return node


class _Trig(ast.NodeTransformer):
    """Hoist each sin/cos into its own assignment and reuse it for the same argument."""

    def __init__(self, seen, out):
        self.seen = seen        # dump of the call -> name
        self.out = out

    def visit_Call(self, node):
        node = self.generic_visit(node)
        name = getattr(node.func, 'id', None)
        if name in _TRIG:
            key = ast.dump(node)
            if key not in self.seen:
                var = f'_{name}{len(self.seen)}'
                self.seen[key] = var
                self.out.append((var, node))
            return ast.Name(self.seen[key], ast.Load())
        return node


def _rewrite(spec):
    """Return ([(name, expr)], [return exprs]) of the model specialised to ``spec``."""
    _, assigns, outs = _straight_line(dynamics.accelerations)
    known = dict(spec.constants)
    env, code, seen = {}, [], {}
    for name, expr in assigns:
        expr = _Simplify(env, known).visit(_copy(expr))
        if _const(expr) or isinstance(expr, ast.Name):
            env[name] = expr
            continue
        pre = []
        expr = _Trig(seen, pre).visit(expr)
        code.extend(pre)
        if isinstance(expr, ast.Name):
            env[name] = expr
            continue
        code.append((name, expr))
    results = []
    for expr in outs:
        expr = _Simplify(env, known).visit(_copy(expr))
        pre = []
        expr = _Trig(seen, pre).visit(expr)
        code.extend(pre)
        results.append(expr)
    # Dead-code elimination, backwards from the results.
    live = {n.id for e in results for n in ast.walk(e) if isinstance(n, ast.Name)}
    kept = []
    for name, expr in reversed(code):
        if name in live:
            kept.append((name, expr))
            live |= {n.id for n in ast.walk(expr) if isinstance(n, ast.Name)}
    return kept[::-1], results


@functools.lru_cache(maxsize=None)
def acceleration_lines(spec):
    """
    Return ``(lines, (a1 expr, a2 expr), used fields)`` of the model specialised to ``spec``.

    ``lines`` are Python assignments (strings) on the names ``t, th1, th2, w1, w2``, the
    functions ``sin``, ``cos`` and the variables ``p_<field>``; the two expressions are the
    angular accelerations of the cable and of body 2.
    """
    code, results = _rewrite(spec)
    lines = tuple(f'{name} = {ast.unparse(expr)}' for name, expr in code)
    used = set()
    for node in [e for _, e in code] + results:
        used |= {n.id[2:] for n in ast.walk(node) if isinstance(n, ast.Name)
                 and n.id.startswith('p_')}
    return lines, tuple(ast.unparse(e) for e in results), tuple(f for f in FIELDS if f in used)


def acceleration_source(spec, name='accelerations'):
    """Python source of ``name(t, th1, th2, w1, w2, p, sin, cos)`` specialised to ``spec``."""
    lines, (a1, a2), used = acceleration_lines(spec)
    body = [f'p_{f} = p.{f}' for f in used] + list(lines) + [f'return {a1}, {a2}']
    return (f'def {name}(t, th1, th2, w1, w2, p, sin, cos):\n'
            + ''.join(f'    {line}\n' for line in body))


@functools.lru_cache(maxsize=None)
def specialise(spec):
    """
    Return the accelerations specialised to ``spec``, with the general signature.

    ``f(t, th1, th2, w1, w2, p, sin, cos)`` as :func:`dynamics.accelerations`: floats with
    ``math`` or arrays with numpy; the fields of ``p`` that ``spec`` fixes are not read.
    """
    namespace = {}
    exec(compile(acceleration_source(spec), f'<rhs {spec_label(spec)}>', 'exec'), namespace)
    return namespace['accelerations']


def spec_label(spec):
    """Return a short text naming the constants of ``spec`` (for messages and file names)."""
    return ','.join(f'{k}={v:g}' for k, v in spec.constants) or 'general'


def count_trig(spec):
    """Return the number of sin/cos evaluations of one right-hand side under ``spec``."""
    lines, results, _ = acceleration_lines(spec)
    text = '\n'.join(lines + results)
    return sum(text.count(f'{f}(') for f in _TRIG)


def _stage_lines(spec, tag, t, th1, th2, w1, w2):
    """Lines of one inlined stage: names suffixed with ``tag``; returns (lines, a1, a2)."""
    lines, (a1, a2), _ = acceleration_lines(spec)
    names = {line.split(' = ', 1)[0] for line in lines}
    bind = {'t': t, 'th1': th1, 'th2': th2, 'w1': w1, 'w2': w2}

    def fix(text):
        tree = ast.parse(text, mode='eval').body

        class Sub(ast.NodeTransformer):
            def visit_Name(self, node):
                if node.id in names:
                    return ast.Name(node.id + tag, ast.Load())
                if node.id in bind:
                    return ast.parse(bind[node.id], mode='eval').body
                return node
        return ast.unparse(Sub().visit(tree))

    out = []
    for line in lines:
        name, expr = line.split(' = ', 1)
        out.append(f'{name}{tag} = {fix(expr)}')
    return out, fix(a1), fix(a2)


@functools.lru_cache(maxsize=None)
def rk4_lines(spec):
    """
    Lines of one RK4 step, the four stages inlined, specialised to ``spec``.

    Reads ``t, h, th1, th2, w1, w2`` and the ``p_<field>`` variables; assigns the new state
    to ``th1, th2, w1, w2``. The arithmetic is that of
    :func:`crane_absorber.integrate.rk4_components` (same order of operations).
    """
    out = ['hh = 0.5 * h']
    lines, k1a, k1b = _stage_lines(spec, '_1', 't', 'th1', 'th2', 'w1', 'w2')
    out += lines + [f'k1a = {k1a}', f'k1b = {k1b}',
                    'u1b = w1 + hh * k1a', 'u2b = w2 + hh * k1b']
    lines, k2a, k2b = _stage_lines(spec, '_2', '(t + hh)', '(th1 + hh * w1)', '(th2 + hh * w2)',
                                   'u1b', 'u2b')
    out += lines + [f'k2a = {k2a}', f'k2b = {k2b}',
                    'u1c = w1 + hh * k2a', 'u2c = w2 + hh * k2b']
    lines, k3a, k3b = _stage_lines(spec, '_3', '(t + hh)', '(th1 + hh * u1b)',
                                   '(th2 + hh * u2b)', 'u1c', 'u2c')
    out += lines + [f'k3a = {k3a}', f'k3b = {k3b}',
                    'u1d = w1 + h * k3a', 'u2d = w2 + h * k3b']
    lines, k4a, k4b = _stage_lines(spec, '_4', '(t + h)', '(th1 + h * u1c)', '(th2 + h * u2c)',
                                   'u1d', 'u2d')
    out += lines + [f'k4a = {k4a}', f'k4b = {k4b}', 'sixth = h / 6.0',
                    'th1, th2, w1, w2 = (th1 + sixth * (w1 + 2.0 * (u1b + u1c) + u1d), '
                    'th2 + sixth * (w2 + 2.0 * (u2b + u2c) + u2d), '
                    'w1 + sixth * (k1a + 2.0 * (k2a + k3a) + k4a), '
                    'w2 + sixth * (k1b + 2.0 * (k2b + k3b) + k4b))']
    return tuple(out)


def rk4_step_source(spec, name='rk4_step'):
    """
    Python source of ``name(t, th1, th2, w1, w2, h, p)`` -> new state, on floats.

    A float operation that fails inside the step (``math.sin`` of an infinite angle, an
    overflowing power, a division by zero) raises the
    :class:`~crane_absorber.errors.DivergenceError` of the state the step started from (the
    ``try`` costs nothing while no exception is raised).
    """
    _, _, used = acceleration_lines(spec)
    body = ([f'p_{f} = p.{f}' for f in used] + list(rk4_lines(spec))
            + ['return th1, th2, w1, w2'])
    return (f'def {name}(t, th1, th2, w1, w2, h, p):\n    try:\n'
            + ''.join(f'        {line}\n' for line in body)
            + '    except (ArithmeticError, ValueError) as exc:\n'
            + '        raise _diverged(t, (th1, th2, w1, w2), exc) from None\n')


def float_failure(t, state, exc):
    """
    Return the :class:`~crane_absorber.errors.DivergenceError` of a failed float step.

    ``exc``: what a float operation of a step from ``state`` at ``t`` raised (``ValueError:
    math domain error`` for the sine of an infinite angle, ``OverflowError``,
    ``ZeroDivisionError``): the state ran away within the step.
    """
    return DivergenceError(t, state, f'the state ran away within one step '
                                     f'({type(exc).__name__}: {exc})')


@functools.lru_cache(maxsize=None)
def rk4_step(spec):
    """
    Return one inlined RK4 step on floats specialised to ``spec`` (``math`` sin/cos).

    ``f(t, th1, th2, w1, w2, h, p) -> (th1, th2, th1', th2')`` at ``t + h``: what
    :func:`crane_absorber.integrate.rk4_components` computes, without a function call per
    stage nor the terms of absent inputs.
    """
    namespace = {'sin': math.sin, 'cos': math.cos, '_diverged': float_failure}
    exec(compile(rk4_step_source(spec), f'<rk4 {spec_label(spec)}>', 'exec'), namespace)
    return namespace['rk4_step']
