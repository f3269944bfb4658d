"""
gamma(eta) of every tuning rule for several mu (Case III), with the stroke of each tuning.

The paper's Fig 10 with the corrected rule, the numerical optimum at omega = Omega and the
H-infinity optimum beside Eq 27, and the eta_lim of each rule: the library of
``tune --curves``.
"""

from dataclasses import dataclass
import math

from crane_absorber import execution, linear, model
from crane_absorber.errors import check_choice, CraneAbsorberError
from crane_absorber.tuning.hinf import hinf_optimum
from crane_absorber.tuning.numerical import numerical_optimum
from crane_absorber.tuning.rules import (
    corrected_den_hartog, corrected_eta_limit, corrected_gamma, eta_limit, gamma_roots, PAPER_D2,
    paper_den_hartog, PAPER_SECTION5)
from crane_absorber.tuning.spectrum import DEFAULT_BAND

import numpy as np

CURVE_RULES = ('paper', 'corrected', 'numerical', 'optimal')
"""The rules of :func:`gamma_curves`, in table order."""


@dataclass(frozen=True)
class GammaCurves:
    """
    gamma(eta) of the tuning rules and optima for several mu (Case III), with strokes.

    Arrays of shape (len(mu), len(eta)); NaN where a rule has no real root (eta below its
    eta_lim) or an optimum was not computed.

    Attributes
    ----------
    mu, eta : ndarray
    gamma : dict
        Rule -> gamma: 'paper' (Eq 27, smaller root), 'corrected' (b = 1 - eps, smaller
        root), 'numerical' (least payload amplitude at omega = Omega, d2 held), 'optimal'
        (H-infinity over the band, d2 free).
    gamma_upper : dict
        'paper' and 'corrected': the larger root.
    d2 : dict
        Rule -> absorber damping group c2 / (J Omega) of that tuning.
    payload_peak, absorber_peak, relative_peak, reduction : dict
        Rule -> linear response over the band at the design force (rad; reduction =
        payload alone / payload).
    eta_limit : dict
        'paper' and 'corrected' -> eta_lim per mu.
    d1, d2_held, f1 : float
        Payload damping, the d2 of the rules that keep it, design force (fraction of the
        suspended weight).
    band : (float, float)
        Units of Omega.

    """

    mu: np.ndarray
    eta: np.ndarray
    gamma: dict
    gamma_upper: dict
    d2: dict
    payload_peak: dict
    absorber_peak: dict
    relative_peak: dict
    reduction: dict
    eta_limit: dict
    d1: float
    d2_held: float
    f1: float
    band: tuple

    def beyond_small_angle(self):
        """
        Return {rule: bool array}: where the linear absorber peak is beyond small angles.

        The peak swing is a linear result: above :data:`crane_absorber.linear.
        SMALL_ANGLE_LIMIT` the model that computed it no longer holds.
        """
        return {rule: linear.beyond_small_angle(np.nan_to_num(peak))
                for rule, peak in self.absorber_peak.items()}

    def small_angle_notes(self):
        """Return one line per mu whose linear absorber peak goes beyond the small angles."""
        limit = math.degrees(linear.SMALL_ANGLE_LIMIT)
        out = []
        beyond = self.beyond_small_angle()
        for i, mu in enumerate(self.mu):
            over = {rule: mask[i] for rule, mask in beyond.items() if np.any(mask[i])}
            if not over:
                continue
            top = max(float(np.nanmax(self.absorber_peak[r][i])) for r in over)
            cells = '; '.join(f'{rule} at eta = {self.eta[mask].min():.4g}..'
                              f'{self.eta[mask].max():.4g}' for rule, mask in over.items())
            out.append(f'mu = {mu:g}: linear absorber peak up to {math.degrees(top):.0f} deg, '
                       f'over {limit:g} deg ({linear.BEYOND_SMALL_ANGLE}): {cells}')
        return out

    def columns(self):
        """Return the CSV columns, one row per (mu, eta)."""
        mm, ee = np.meshgrid(self.mu, self.eta, indexing='ij')
        cols = {'mu': mm.ravel(), 'eta': ee.ravel(),
                'eta_lim_paper': np.repeat(self.eta_limit['paper'], self.eta.size),
                'eta_lim_corrected': np.repeat(self.eta_limit['corrected'], self.eta.size)}
        for rule in self.gamma:
            cols[f'gamma_{rule}'] = self.gamma[rule].ravel()
            if rule in self.gamma_upper:
                cols[f'gamma_{rule}_upper'] = self.gamma_upper[rule].ravel()
            cols[f'd2_{rule}'] = self.d2[rule].ravel()
            cols[f'payload_peak_{rule}_rad'] = self.payload_peak[rule].ravel()
            cols[f'absorber_peak_{rule}_rad'] = self.absorber_peak[rule].ravel()
            cols[f'bearing_peak_{rule}_rad'] = self.relative_peak[rule].ravel()
            cols[f'reduction_{rule}'] = self.reduction[rule].ravel()
        return cols


def curve_point(mu, eta, rules, d1, d2, f1, band, damping_mode):
    """
    Return ({rule: Tuning}, {rule: larger root}) of the rules at one (mu, eta).

    A rule without a real root is left out of both; the numerical and H-infinity optima
    start from the corrected geometry (:func:`~crane_absorber.tuning.rules.corrected_gamma`)
    with ``d2``.
    """
    results, upper = {}, {}
    for rule in ('paper', 'corrected'):
        if rule not in rules:
            continue
        roots = gamma_roots(rule, mu, eta)
        if roots:
            upper[rule] = roots[-1]
            maker = paper_den_hartog if rule == 'paper' else corrected_den_hartog
            extra = {'d2': d2} if rule == 'paper' else {}
            results[rule] = maker(mu, eta, d1=d1, f1=f1, n_band=band,
                                  damping_mode=damping_mode, **extra)
    if 'numerical' in rules or 'optimal' in rules:
        crane, force = model.case3_from_groups(mu, corrected_gamma(mu, eta), eta, f1=f1,
                                               d1=d1, d2=d2, damping_mode=damping_mode)
        omega = crane.groups()['omega']
        band_rad = (band[0] * omega, band[1] * omega)
        if 'numerical' in rules:
            results['numerical'] = numerical_optimum(crane, omega, band=band_rad,
                                                     force=force.amplitude, hold='d2')
        if 'optimal' in rules:
            results['optimal'] = hinf_optimum(crane, band_rad, force=force.amplitude)
    return results, upper


CLUSTER_CHUNK = 4
"""(mu, eta) points per chunk of :func:`gamma_curves` on a cluster."""


def curve_rows(pairs, settings):
    """
    Return the numbers of :func:`curve_point` at each (mu, eta): one chunk of the curves.

    A pure function of its inputs (what travels to a worker); ``settings`` is (rules, d1,
    d2, f1, band, damping_mode). Each row is (roots of the closed-form rules, {rule: (gamma,
    d2, payload peak, absorber peak, relative peak, reduction)}). An error of the package
    at a point is raised with ``exc.point``, its index in ``pairs``.
    """
    rules, d1, d2, f1, band, damping_mode = settings
    out = []
    for k, (mu, eta) in enumerate(pairs):
        try:
            results, roots = curve_point(mu, eta, rules, d1, d2, f1, band, damping_mode)
        except CraneAbsorberError as exc:
            exc.point = k
            raise
        values = {rule: (r.groups['gamma'], r.groups['d2'], r.performance.payload_peak,
                         r.performance.absorber_peak, r.performance.relative_peak,
                         r.performance.reduction) for rule, r in results.items()}
        out.append((dict(roots), values))
    return out


def gamma_curves(mus=(0.01, 0.05, 0.1), etas=None, *, d1=PAPER_SECTION5['d1'],
                 d2=PAPER_D2, f1=PAPER_SECTION5['f1'], band=DEFAULT_BAND,
                 rules=CURVE_RULES, damping_mode='absolute', progress=None, executor=None,
                 chunk=None):
    """
    Return gamma(eta) of each rule for several mu, with the stroke of each tuning (Case III).

    Parameters
    ----------
    mus : sequence of float
        Mass ratios M / (m + 3M).
    etas : array_like, optional
        l1 / h2; default 30 values from 4 to 30.
    d1, d2, f1 : float
        Payload damping, the absorber damping of the paper's rule and the numerical optimum
        (units of Omega), design force (fraction of the suspended weight).
    band : (float, float)
        Band of the peaks, units of Omega.
    rules : sequence of str
        Of :data:`CURVE_RULES`; 'optimal' (a global H-infinity search) costs about 0.1-0.3 s per
        point.
    damping_mode : {'absolute', 'relative'}
        The absorber damping on its absolute angle (the paper's) or in the bearing.
    progress : callable, optional
        ``progress(done, total)`` in points.
    executor : optional
        Where chunks of (mu, eta) points run (:mod:`crane_absorber.execution`);
        default here. Each point is independent: the curves are the same wherever they run.
    chunk : int, optional
        Points per chunk (default: all in one chunk here, :data:`CLUSTER_CHUNK` on a
        cluster).

    Returns
    -------
    GammaCurves

    """
    mus = np.atleast_1d(np.asarray(mus, dtype=float))
    etas = np.linspace(4.0, 30.0, 30) if etas is None else np.atleast_1d(
        np.asarray(etas, dtype=float))
    for rule in rules:
        check_choice('rule', rule, CURVE_RULES)
    shape = (mus.size, etas.size)

    def blank(names):
        return {rule: np.full(shape, np.nan) for rule in names}

    gamma, d2s, pay, absb, rel, red = (blank(rules) for _ in range(6))
    upper = blank(rule for rule in ('paper', 'corrected') if rule in rules)
    limits = {'paper': np.array([eta_limit(m) for m in mus]),
              'corrected': np.array([corrected_eta_limit(m) for m in mus])}

    index = [(i, j) for i in range(mus.size) for j in range(etas.size)]
    pairs = [(float(mus[i]), float(etas[j])) for i, j in index]
    if chunk is None:
        chunk = len(pairs) if execution.is_local(executor) else CLUSTER_CHUNK
    parts = execution.split(len(pairs), chunk)
    settings = (tuple(rules), d1, d2, f1, tuple(band), damping_mode)

    def store(k, rows):
        for (i, j), (roots, values) in zip(index[parts[k]], rows):
            for rule, root in roots.items():
                upper[rule][i, j] = root
            for rule, row in values.items():
                for table, value in zip((gamma, d2s, pay, absb, rel, red), row):
                    table[rule][i, j] = value

    def where(k, chunk_, point):
        mu, eta = pairs[chunk_.start + (point or 0)]
        return f'mu = {mu:g}, eta = {eta:g}'

    execution.run(curve_rows, [execution.Chunk((pairs[part], settings), part.stop - part.start,
                                               part.start) for part in parts],
                  executor=executor, label='tune_curves', on_result=store, progress=progress,
                  where=where)
    return GammaCurves(mu=mus, eta=etas, gamma=gamma, gamma_upper=upper, d2=d2s,
                       payload_peak=pay, absorber_peak=absb, relative_peak=rel, reduction=red,
                       eta_limit=limits, d1=float(d1), d2_held=float(d2), f1=float(f1),
                       band=tuple(band))
