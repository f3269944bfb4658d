"""
The H-infinity optimum: the least payload peak over a band, in geometry and damping jointly.

Two searches, both on the exact band peak of the linear FRF
(:class:`~crane_absorber.tuning.spectrum.Spectrum`):

* the **global** search: Nelder-Mead with bounds on (geometry, log c2), started from the
  corrected Den Hartog tuning and restarted once from its result;
* the **local** (warm-started) search, for retuning as the cable pays out: Newton steps on
  the minimax conditions from the optimum at a neighbouring length
  (:func:`local_search`, each step from :func:`crane_absorber.tuning.minimax.minimax_step`);
  the global search takes over when it fails.
"""

import math

from crane_absorber import linear
from crane_absorber import model
from crane_absorber.errors import check_positive, ParameterError, TuningError
from crane_absorber.tuning.geometry import (
    coupling, DAMPING_SPAN, damping_unit, from_search, GAMMA_BRANCH_END, geometry_bounds,
    reference_frequency, to_search, tuned_field)
from crane_absorber.tuning.minimax import local_failure, minimax_step, positive_definite
from crane_absorber.tuning.results import make_tuning, Tuning
from crane_absorber.tuning.rules import den_hartog_d2, den_hartog_start, quadratic_roots
from crane_absorber.tuning.spectrum import (
    design_band, design_force, payload_output, payload_peak, Spectrum, tuning_input)

import numpy as np
import scipy.optimize

LOCAL_STEP = 1e-4
"""Finite-difference step of the local search, in its coordinates."""

LOCAL_RADIUS = 0.25
"""Longest step of one local iteration, in the same coordinates (the first trust radius)."""

LOCAL_ITERATIONS = 15
"""Most iterations of the local search (from a neighbour 3 or 4 are typical)."""

LOCAL_HALVINGS = 6
"""Most halvings of a local step in its line search."""

LOCAL_TOL = 1e-7
"""The local search has converged after an accepted step this short."""

LOCAL_NOISE = 1e-13
"""Increase of the log peak that counts as none (rounding)."""

LOCAL_MARGIN = 2.0
"""Candidate peaks this far (in log |H|^2) below the highest stay out of a local step."""


class PeakSearch:
    """
    The payload's band peak of log |H|^2 as a function of a point of the local search.

    A point is (q, s): q = h1 / h2 (Case III) or log L2 (Case II), s = log c2. Counts the
    linear models it builds (:attr:`spectra`).
    """

    def __init__(self, crane, band):
        self.crane = crane
        self.name, _ = tuned_field(crane)
        self.key = payload_output(crane)
        self.w0 = reference_frequency(crane)
        self.x_low, self.x_high = ((b / self.w0) ** 2 for b in band)
        self.side = crane.absorber.side_arm_length if self.name == 'arm_length' else None
        self.spectra = 0

    def point(self, value, damping):
        """Return the point of a geometry value (m) and a damping c2 (N m s/rad)."""
        q = value / self.side if self.side else math.log(value)
        return np.array([q, math.log(damping)])

    def value(self, point):
        """Return the geometry value of a point, m."""
        return point[0] * self.side if self.side else math.exp(point[0])

    def crane_at(self, point):
        """Return the crane with the absorber of ``point``."""
        return self.crane.with_absorber(**{self.name: self.value(point),
                                           'damping': math.exp(point[1])})

    def bounds(self, unit):
        """Return the (low, high) corners of the points the global search may reach, too."""
        g_low, g_high = geometry_bounds(self.crane)
        if self.side:
            g_low, g_high = g_low / self.side, g_high / self.side
        else:
            g_low, g_high = math.log(g_low), math.log(g_high)
        c_low, c_high = (math.log(f * unit) for f in DAMPING_SPAN)
        return np.array([g_low, c_low]), np.array([g_high, c_high])

    def spectrum(self, point):
        """Return the :class:`Spectrum` of the crane at ``point`` (one more linear model)."""
        self.spectra += 1
        try:
            return Spectrum(linear.linearize_crane(self.crane_at(point)), self.w0)
        except (model.ModelError, ValueError, ArithmeticError) as exc:
            raise local_failure(str(exc)) from None

    def candidates(self, spec):
        """Return where the band's maximum can be: (x, interior) of the ends and the maxima."""
        ends = [(self.x_low, False)]
        if self.x_high > self.x_low:
            ends.append((self.x_high, False))
        return ends + [(x, True) for x in spec.maxima(self.key, self.x_low, self.x_high)]

    def level(self, spec, x, interior):
        """Return log |H|^2 of a candidate (an interior maximum is followed to its new place)."""
        if interior:
            x = spec.refine(self.key, x, self.x_low, self.x_high)
            if x is None:
                raise local_failure('a payload peak vanished within a finite-difference step')
        value = spec.value_at(self.key, x)
        if not (value > 0.0 and math.isfinite(value)):
            raise local_failure(f'payload |H|^2 = {value!r}')
        return math.log(value)

    def levels(self, spec):
        """Return (candidates, their log |H|^2 levels) of a spectrum."""
        found = self.candidates(spec)
        return found, np.array([self.level(spec, x, interior) for x, interior in found])

    def local_model(self, point, found, levels):
        """
        Return the gradients and Hessians of every candidate's log |H|^2 at ``point``.

        By differences over a stencil of five more linear models.
        """
        h = LOCAL_STEP
        stencil = ((h, 0.0), (-h, 0.0), (0.0, h), (0.0, -h), (h, h))
        rows = []
        for move in stencil:
            spec = self.spectrum(point + move)
            rows.append([self.level(spec, x, interior) for x, interior in found])
        f = np.array(rows)
        grads = np.stack([(f[0] - f[1]) / (2 * h), (f[2] - f[3]) / (2 * h)], axis=1)
        hessians = np.empty((len(levels), 2, 2))
        hessians[:, 0, 0] = (f[0] - 2 * levels + f[1]) / (h * h)
        hessians[:, 1, 1] = (f[2] - 2 * levels + f[3]) / (h * h)
        hessians[:, 0, 1] = hessians[:, 1, 0] = (f[4] - f[0] - f[2] + levels) / (h * h)
        return grads, hessians


def _newton_step(point, levels, grads, hessians, weights, passes, low, high):
    """
    Return (step, multipliers) of one local iteration from the candidates' local models.

    The Lagrangian Hessian is weighted by ``weights``; with ``passes`` = 2 the step is
    solved again with the multipliers the first pass finds.
    """
    for _ in range(passes):
        weight = np.tensordot(weights, hessians, axes=1)
        weight = 0.5 * (weight + weight.T)
        found_step = minimax_step(levels, grads, weight, low - point, high - point, weights)
        if found_step is None:
            found_step = minimax_step(levels, grads, positive_definite(weight),
                                      low - point, high - point, weights)
        if found_step is None:
            raise local_failure('no solution of the local minimax step')
        step, weights = found_step
    return step, weights


def local_search(search, start, low, high):
    """
    Return (point, log |H|^2 peak) of the band peak minimised from ``start``.

    ``start`` is a point of ``search`` (:class:`PeakSearch`). Newton steps of the minimax
    conditions (equal peaks with a stationary weighted sum, a bound, or a smooth single
    peak), each from a quadratic model of every candidate peak, with a backtracking line
    search on the peak and a trust radius.

    Raises
    ------
    TuningError
        A peak vanishing, no descent, no convergence in :data:`LOCAL_ITERATIONS`
        (:func:`~crane_absorber.tuning.minimax.local_failure`).

    """
    point = np.clip(np.asarray(start, dtype=float), low, high)
    spec = search.spectrum(point)
    found, levels = search.levels(spec)
    radius = LOCAL_RADIUS
    last_kinds, weights = None, None
    for _ in range(LOCAL_ITERATIONS):
        top = float(np.max(levels))
        keep = np.flatnonzero(levels >= top - LOCAL_MARGIN)
        grads, hessians = search.local_model(point, [found[i] for i in keep], levels[keep])
        # Lagrangian Hessian: with the multipliers of the last step while the candidates are
        # the same kinds, else first with equal weights on the near-active candidates, then
        # with the multipliers that step finds.
        kinds = [found[i][1] for i in keep]
        if kinds == last_kinds:
            passes = 1
        else:
            near = levels[keep] >= top - 0.1
            weights, passes = near / np.sum(near), 2
        last_kinds = kinds
        step, weights = _newton_step(point, levels[keep], grads, hessians, weights, passes,
                                     low, high)
        length = float(np.max(np.abs(step)))
        cut = length > radius
        if cut:
            step *= radius / length
            length = radius
        if length < LOCAL_TOL:
            return point, top
        for attempt in range(LOCAL_HALVINGS):
            trial = np.clip(point + step, low, high)
            trial_found, trial_levels = search.levels(search.spectrum(trial))
            if np.max(trial_levels) <= top + LOCAL_NOISE:
                break
            step *= 0.5
            length *= 0.5
        else:
            raise local_failure('no descent along the local minimax step')
        # Trust radius: doubled after a cut step that held, else the step that held.
        radius = min(2.0 * radius, 16.0) if cut and attempt == 0 else max(length, LOCAL_RADIUS)
        point, found, levels = trial, trial_found, trial_levels
        if length < LOCAL_TOL:
            return point, float(np.max(levels))
    raise local_failure(f'no convergence in {LOCAL_ITERATIONS} local iterations')


def carried_start(crane, tuned):
    """
    Return (geometry m, damping N m s/rad) at ``crane``'s length with the tuning of ``tuned``.

    ``tuned`` is the same kind at another cable length; its tuning is carried over in the
    groups that the optimum keeps best: the frequency ratio b / (1 - eps) of the corrected
    rule and d2 relative to Den Hartog's d2. An arm at the end of its branch stays there.
    """
    name, value = tuned_field(tuned)
    _, b, eps = coupling(tuned)
    ratio = b / (1.0 - eps)
    scale = tuned.absorber.damping / damping_unit(tuned) / den_hartog_d2(eps)
    groups = crane.groups()
    mu, eta = groups['mu'], groups['eta']
    if name == 'length':
        value = crane.payload.cable_length / (ratio * (1.0 - mu))
    else:
        h2 = crane.absorber.side_arm_length
        end = GAMMA_BRANCH_END
        if value < h2 * end * (1.0 - 1e-9):
            roots = quadratic_roots(ratio * (1.0 - mu), 2.0 * ratio * mu - eta,
                                    ratio * (2.0 - mu) + eta)
            value = h2 * (min(roots[0], end) if roots else end)
        else:
            value = h2 * end
    low, high = geometry_bounds(crane)
    moved = crane.with_absorber(**{name: min(max(value, low), high)})
    return (getattr(moved.absorber, name),
            scale * den_hartog_d2(coupling(moved)[2]) * damping_unit(moved))


def start_pair(crane, start):
    """
    Return (geometry value m, damping N m s/rad) of a ``start`` of the local search.

    ``start`` is a pair, a Crane of the same kind (carried over by :func:`carried_start`
    when its cable length differs) or a :class:`Tuning`.

    Raises
    ------
    ParameterError
        Another kind, or not a pair of positive numbers.

    """
    if isinstance(start, Tuning):
        start = start.crane
    if isinstance(start, model.Crane):
        if start.kind != crane.kind:
            raise ParameterError('start', start.kind, f'a {crane.kind!r} crane')
        if start.payload.cable_length != crane.payload.cable_length:
            start = carried_start(crane, start)
        else:
            name, _ = tuned_field(start)
            start = (getattr(start.absorber, name), start.absorber.damping)
    try:
        value, damping = (float(v) for v in start)
    except (TypeError, ValueError):
        raise ParameterError('start', start, '(geometry m, damping N m s/rad), a Crane '
                             'or a Tuning') from None
    return (check_positive('start geometry', value),
            check_positive('start damping', damping))


def hinf_optimum(crane, band=None, *, force=None, start=None):
    """
    Return the H-infinity optimum: the payload's least peak amplitude over a band.

    Minimised jointly in the geometry (Case III h1 with h2 kept, Case II L2) and the
    absorber damping c2. Works for both damping conventions and any d1 (numerical on the
    linear model); the peak of each trial is exact (roots of the FRF's derivative), not
    sampled.

    Without ``start`` (the global search): Nelder-Mead with bounds on (geometry, log c2),
    started from the corrected Den Hartog tuning and restarted once from its result; about
    300 payload FRFs, 0.1-0.3 s on an idle core, up to 1 s on a loaded one.

    With ``start`` (the local search, for retuning as the cable pays out: start from the
    optimum at a neighbouring length): Newton steps on the minimax conditions (two equal
    peaks whose weighted gradients cancel, or a peak against a bound), each from quadratic
    models of every candidate peak by finite differences, with a line search on the peak;
    about 20 payload FRFs and a few milliseconds from a neighbour 0.5 m away. It converges
    to the local optimum next to the start (the peak agrees with the global search to about
    1e-9); if it fails (a peak vanishing, no descent, no convergence) the global search runs.

    Parameters
    ----------
    crane : Crane or (Crane, SideForce)
        Case II ('below') or Case III ('tri_pendulum'); a pair as
        :func:`~crane_absorber.tuning.spectrum.tuning_input` takes it.
    band : (float, float), optional
        rad/s; default :data:`~crane_absorber.tuning.spectrum.DEFAULT_BAND` times Omega.
    force : float or SideForce, optional
        Design force, N, as :func:`~crane_absorber.tuning.spectrum.performance` takes it.
    start : (float, float), Crane or Tuning, optional
        Start of the local search: (geometry value m, damping c2 N m s/rad), or the absorber
        of a tuned crane (its geometry field and damping). Default: the global search.

    Returns
    -------
    Tuning
        ``objective`` is the minimised peak payload amplitude at the design force, rad (from
        the global search never above the corrected Den Hartog peak, its start); ``search``
        is 'global' or 'local', ``evaluations`` the payload FRFs built.

    Raises
    ------
    TuningError
        Not a tunable kind.
    ParameterError
        Invalid band, force or start.

    """
    crane, force = tuning_input(crane, force)
    band = design_band(crane, band)
    amplitude = design_force(crane, force)
    if start is not None:
        start = start_pair(crane, start)
    tuned, peak, search, evaluations = hinf_search(crane, band, start)
    return make_tuning('optimal', tuned, (), band, force, peak * amplitude, search,
                       evaluations)


def hinf_search(crane, band, start):
    """
    Return (tuned crane, peak |H_payload| rad/N, 'global' or 'local', FRFs built).

    The search of :func:`hinf_optimum` over a checked band; ``start`` a checked pair
    (:func:`start_pair`) for the local search, or None for the global one. A local search
    that fails, or ends above the corrected Den Hartog peak (on the wrong branch, e.g. an
    arm held at the end of its branch after the rule has found a root again), hands over to
    the global search; the FRFs of both are counted.
    """
    if start is None:
        return global_search(crane, band)
    name, _ = tuned_field(crane)
    value0, damping0 = den_hartog_start(crane)
    unit = damping_unit(crane.with_absorber(**{name: value0}))
    search = PeakSearch(crane, band)
    try:
        point, level = local_search(search, search.point(*start), *search.bounds(unit))
        search.spectra += 1
        rule = crane.with_absorber(**{name: value0, 'damping': damping0})
        if level > 2.0 * math.log(payload_peak(rule, band)[0]) + 1e-9:
            raise local_failure('a local optimum above the Den Hartog peak')
    except TuningError:
        tuned, peak, _, evaluations = global_search(crane, band)
        return tuned, peak, 'global', evaluations + search.spectra
    return search.crane_at(point), math.exp(0.5 * level), 'local', search.spectra


def global_search(crane, band):
    """
    Return (tuned crane, peak |H_payload| rad/N, 'global', FRFs built) of the global search.

    Nelder-Mead on (geometry, log c2) within :func:`geometry_bounds` and
    :data:`DAMPING_SPAN`, from the corrected Den Hartog tuning, restarted once from its
    result; never above the start.
    """
    name, _ = tuned_field(crane)
    value0, damping0 = den_hartog_start(crane)
    unit = damping_unit(crane.with_absorber(**{name: value0}))
    g_low, g_high = (to_search(name, v) for v in geometry_bounds(crane))
    c_low, c_high = (math.log(s * unit) for s in DAMPING_SPAN)
    count = [0]

    def trial(v):
        return crane.with_absorber(**{name: from_search(name, v[0]), 'damping': math.exp(v[1])})

    def objective(v):
        count[0] += 1
        return math.log(payload_peak(trial(v), band)[0])

    v = np.array([to_search(name, value0), math.log(damping0)])
    v[0] = min(max(v[0], g_low), g_high)
    best_v, best_f = v, objective(v)
    for _ in range(2):
        step = np.array([0.01 * (abs(best_v[0]) if name == 'arm_length' else 1.0), 0.3])
        simplex = np.array([best_v, best_v + [step[0], 0.0], best_v + [0.0, step[1]]])
        simplex[:, 0] = np.clip(simplex[:, 0], g_low, g_high)
        found = scipy.optimize.minimize(
            objective, best_v, method='Nelder-Mead',
            bounds=[(g_low, g_high), (c_low, c_high)],
            options={'initial_simplex': simplex, 'xatol': 1e-6, 'fatol': 1e-9,
                     'maxiter': 400})
        if found.fun < best_f:
            best_v, best_f = found.x, found.fun
    return trial(best_v), math.exp(best_f), 'global', count[0]
