"""
The step of the local H-infinity search: a small minimax quadratic programme.

Given candidate peaks (log |H|^2 levels) with their gradients and a Lagrangian Hessian in
the two search coordinates (geometry, log c2), :func:`minimax_step` finds the step that
minimises the highest linearised peak plus a quadratic penalty, inside box bounds, by
enumerating the active sets (at most three candidates and two coordinates: a handful of
2x2 to 5x5 solves).
"""

from crane_absorber.errors import TuningError

import numpy as np


def local_failure(reason):
    """
    Return the error that stops the local H-infinity search: the global search takes over.

    A :class:`~crane_absorber.errors.TuningError` (``search = 'local'``); it never leaves
    :func:`~crane_absorber.tuning.hinf.hinf_search`, which catches it and runs the global
    search.
    """
    return TuningError('search', 'local', reason)


def positive_definite(matrix):
    """Return a symmetric matrix with its eigenvalues made positive (absolute values, floored)."""
    values, vectors = np.linalg.eigh(0.5 * (matrix + matrix.T))
    values = np.abs(values)
    values = np.maximum(values, 1e-8 * max(1.0, float(np.max(values))))
    return (vectors * values) @ vectors.T


def minimax_step(levels, grads, weight, low, high, weights):
    """
    Return (step, multipliers) of the local minimax problem, or None without a minimum.

    Minimises t + step W step / 2 subject to levels + grads step <= t, low <= step <= high
    (by enumeration of the active sets; W need only be positive along them). A variable at
    its bound stays there while the gradient weighted by ``weights`` pushes outwards.

    Raises
    ------
    TuningError
        The step keeps leaving the bounds (:func:`local_failure`).

    """
    n = len(levels)
    push = weights @ grads
    fixed = {k: 0.0 for k in range(2)
             if (low[k] >= -1e-12 and push[k] > 0.0) or (high[k] <= 1e-12 and push[k] < 0.0)}
    for _ in range(3):
        free = [k for k in range(2) if k not in fixed]
        best = None
        for size in range(1, min(n, len(free) + 1) + 1):
            for active in subsets(n, size):
                found = kkt_point(levels, grads, weight, free, fixed, active)
                if found is None:
                    continue
                step, t, lam, convex = found
                if (not convex or np.any(lam < -1e-10)
                        or np.any(levels + grads @ step > t + 1e-10)):
                    continue
                cost = t + 0.5 * step @ weight @ step
                if best is None or cost < best[0]:
                    multipliers = np.zeros(n)
                    multipliers[list(active)] = lam
                    best = (cost, step, multipliers)
        if best is None:
            return None
        _, step, multipliers = best
        over = {k: (low[k] if step[k] < low[k] else high[k]) for k in free
                if not low[k] <= step[k] <= high[k]}
        if not over:
            return step, multipliers
        fixed.update(over)
    raise local_failure('the local minimax step leaves the search bounds')


def subsets(n, size):
    """Yield the ascending index tuples of ``size`` of range(n), in lexicographic order."""
    if size == 0:
        yield ()
        return
    for first in range(n):
        for rest in subsets(n - first - 1, size - 1):
            yield (first,) + tuple(first + 1 + r for r in rest)


def kkt_point(levels, grads, weight, free, fixed, active):
    """
    Solve the minimax problem's optimality conditions for one active set.

    Returns (step, t, multipliers, convex along the active set), or None if singular.
    """
    step = np.zeros(2)
    for k, v in fixed.items():
        step[k] = v
    nf, na = len(free), len(active)
    size = nf + 1 + na
    a = np.zeros((size, size))
    rhs = np.zeros(size)
    w_ff = weight[np.ix_(free, free)]
    a[:nf, :nf] = w_ff
    rhs[:nf] = -weight[free] @ step
    g = grads[list(active)]
    a[:nf, nf + 1:] = g[:, free].T
    a[nf, nf + 1:] = 1.0
    rhs[nf] = 1.0
    a[nf + 1:, :nf] = g[:, free]
    a[nf + 1:, nf] = -1.0
    rhs[nf + 1:] = -levels[list(active)] - g @ step
    try:
        out = np.linalg.solve(a, rhs)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(out)):
        return None
    step[free] = out[:nf]
    return step, out[nf], out[nf + 1:], convex_along(w_ff, g[1:, free] - g[0, free])


def convex_along(weight, normals):
    """Return True if ``weight`` (1x1 or 2x2) is positive on the null space of ``normals``."""
    n = len(weight)
    rank = (np.linalg.matrix_rank(normals, 1e-12 * max(1.0, float(np.max(np.abs(normals)))))
            if normals.size else 0)
    if rank >= n:
        return True
    if n == 1:
        return bool(weight[0, 0] > 0.0)
    if rank == 0:
        return bool(weight[0, 0] > 0.0 and np.linalg.det(weight) > 0.0)
    normal = normals[int(np.argmax(np.abs(normals).sum(axis=1)))]
    tangent = np.array([-normal[1], normal[0]])
    return bool(tangent @ weight @ tangent > 0.0)
