"""
The build of a map's points from its grid: many at once where the builder can, else one by one.

Part of :mod:`crane_absorber.studies.maps` (which re-exports every name here), with the
rules of ``fixed`` that follow a point (:func:`gamma_rule`, :func:`with_fixed`).
"""

from crane_absorber import cases, dynamics
from crane_absorber.errors import check_choice, ParameterError
from crane_absorber.studies.map_grid import _count, _describe, REJECTED
import numpy as np


def _batch(grid, start, stop):
    """
    Return ``(params, baseline, ok)`` of the points from the builder's ``batch``, or None.

    A builder may have ``batch(inputs, size)`` (:func:`crane_absorber.cases.
    batch_from_groups`: the paper's cases) and a rule of ``fixed`` ``batch(point, size)``
    (:func:`gamma_rule`): the same numbers for many points at once, with the mask of the
    points they surely accept; the others are built one by one (for their error text).
    """
    batch = getattr(grid.builder, 'batch', None)
    if batch is None:
        return None
    size = stop - start
    xs, ys = grid.axis_values(start, stop)
    point = {grid.x_name: xs, grid.y_name: ys}
    inputs, ok = {}, np.ones(size, dtype=bool)
    for name, value in grid.fixed.items():
        if callable(value):
            rule = getattr(value, 'batch', None)
            got = None if rule is None else rule(dict(point), size)
            if got is None:
                return None
            value, accepted = got
            ok &= accepted
        inputs[name] = value
    inputs.update(point)
    built = batch(inputs, size)
    if built is None:
        return None
    params, baseline, accepted = built
    return params, baseline, ok & accepted


def build_points(grid, start, stop, params=True):
    """
    Build the points ``start .. stop - 1`` of a map (what a chunk computes).

    Each point as ``builder(**inputs)`` and ``dynamics.make_params(crane.reduce(), force)``
    (and of ``crane.baseline()``), many at once through the builder's ``batch`` where it
    has one (:func:`_batch`, the same numbers), else one by one.

    Returns
    -------
    valid : ndarray of bool
        The points the builder accepted.
    reasons : dict
        Rejection text -> count, in the order of the points.
    frequency : ndarray
        Forcing frequency of the valid points, rad/s.
    params, baseline : dynamics.Params or None
        1-D over the valid points (None without ``params``; baseline None without
        ``grid.baseline``).

    """
    size = stop - start
    valid = np.zeros(size, dtype=bool)
    reasons, singles = {}, []
    built = _batch(grid, start, stop)
    if built is not None:
        valid[:] = built[2]
    for k in (range(size) if built is None else np.flatnonzero(~valid).tolist()):
        try:
            crane, force = grid.build(start + k)
        except REJECTED as exc:
            _count(reasons, str(exc))
            continue
        valid[k] = True
        if params:
            base = (dynamics.make_params(crane.baseline().reduce(), force) if grid.baseline
                    else None)
            singles.append((k, dynamics.make_params(crane.reduce(), force), base))
        else:
            singles.append((k, float(force.frequency), None))
    if built is None:
        if not params:
            return valid, reasons, np.array([f for _, f, _ in singles], dtype=float), None, None
        out = dynamics.stack_params([p for _, p, _ in singles]) if singles else None
        base = (dynamics.stack_params([b for _, _, b in singles]) if singles and grid.baseline
                else None)
        return valid, reasons, (out.force_frequency if out else np.empty(0)), out, base
    at = np.array([k for k, _, _ in singles], dtype=int)
    if params and not np.any(valid):
        return valid, reasons, np.empty(0), None, None
    if not params:
        frequency = np.array(built[0].force_frequency, dtype=float)
        frequency[at] = [f for _, f, _ in singles]
        return valid, reasons, frequency[valid], None, None
    out = _scatter(built[0], at, [p for _, p, _ in singles])[valid]
    base = (_scatter(built[1], at, [b for _, _, b in singles])[valid] if grid.baseline
            else None)
    return valid, reasons, out.force_frequency, out, base


def _scatter(batch, at, singles):
    """Return the fields of ``batch`` with the points ``at`` replaced by ``singles``."""
    fields = np.array(batch, dtype=float)           # (fields, points), a copy
    if singles:
        fields[:, at] = np.array(dynamics.stack_params(singles), dtype=float)
    return _Fields(fields)


class _Fields:
    """The fields of a batch as rows; ``[mask]`` gives a :class:`dynamics.Params`."""

    def __init__(self, fields):
        self.fields = fields

    def __getitem__(self, mask):
        return dynamics.Params(*np.ascontiguousarray(self.fields[:, mask]))


def gamma_rule(rule):
    """
    Return a ``fixed`` value for gamma that follows a Den Hartog rule at each point.

    Case III only.

    Parameters
    ----------
    rule : {'paper', 'corrected'}
        :func:`crane_absorber.tuning.gamma_roots`; the smaller (compact) root is used, and a
        point without a real root is rejected (NaN in the map).

    Returns
    -------
    callable
        ``rule(point) -> gamma``; the point's mu and eta come from the point or, when the map
        does not vary them, from ``fixed`` (pass them with :func:`with_fixed`).

    """
    from crane_absorber import tuning   # scipy: only when a rule is asked for

    check_choice('rule', rule, tuning.RULES)

    def gamma(point):
        roots = tuning.gamma_roots(rule, point['mu'], point['eta'])
        if not roots:
            limit = (tuning.eta_limit(point['mu']) if rule == 'paper'
                     else tuning.corrected_eta_limit(point['mu']))
            raise ParameterError('eta', point['eta'], f'>= eta_lim = {limit:.4g} for '
                                 f'the {rule} rule at mu = {point["mu"]}')
        return roots[0]

    def batch(point, size):
        return _gamma_batch(rule, point, size)
    gamma.description = f'{rule} Den Hartog rule'
    gamma.needs = ('mu', 'eta')
    gamma.batch = batch
    return gamma


def _gamma_batch(rule, point, size):
    """
    Return ``(gamma, ok)`` of :func:`gamma_rule` at ``size`` points at once, or None.

    The numbers of :func:`crane_absorber.tuning.gamma_roots` (its smaller root), bit for bit;
    ``ok``: the points that have one (the others are built one by one, for their error).
    """
    if 'mu' not in point or 'eta' not in point:
        return None
    mu, eta = cases._points(point['mu'], size), cases._points(point['eta'], size)
    if mu is None or eta is None:
        return None
    with np.errstate(all='ignore'):
        if rule == 'paper':
            k = eta * cases._squared(1.0 + mu)
            a2, a1, a0 = 1.0, -k, k + 2.0
        else:
            a2, a1, a0 = 1.0 - mu, 2.0 * mu - eta, 2.0 - mu + eta
        disc = a1 * a1 - 4.0 * a2 * a0
        q = -0.5 * (a1 + np.copysign(np.sqrt(disc), a1))
        first, second = q / a2, a0 / q
        gamma = np.where(second < first, second, first)   # sorted((first, second))[0]
    ok = (np.isfinite(mu) & np.isfinite(eta) & (mu > 0.0) & (mu < 1.0 / 3.0) & (eta > 0.0)
          & (disc >= 0.0) & np.isfinite(first) & np.isfinite(second))
    return gamma, ok


def with_fixed(fixed):
    """
    Return ``fixed`` with the callables that need held inputs (``needs``) given them too.

    A rule such as :func:`gamma_rule` reads mu and eta from the point; when the map holds one
    of them, this wraps the rule so that the held value is passed along.
    """
    fixed = dict(fixed)
    held = {k: v for k, v in fixed.items() if not callable(v)}
    out = {}
    for name, value in fixed.items():
        if callable(value) and getattr(value, 'needs', None):
            def wrapped(point, rule=value):
                return rule(dict(held, **point))
            wrapped.description = _describe(value)
            if getattr(value, 'batch', None) is not None:
                def batch(point, size, rule=value):
                    return rule.batch(dict(held, **point), size)
                wrapped.batch = batch
            out[name] = wrapped
        else:
            out[name] = value
    return out
