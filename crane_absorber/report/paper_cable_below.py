"""
The paper's Figs 3-8: the absorber on the cable (Case I) and below the payload (Case II).

One function per figure, each returning a :class:`~crane_absorber.report.settings.Section`
with its figure, its rows of the numbers table (the paper's statement, ours, a verdict) and
the parameters stated and assumed. Fig 7 has numbers only. The cranes come from the paper's
groups (:func:`crane_absorber.cases.from_groups`); the maps and sweeps from
:mod:`crane_absorber.report.runs`.
"""

import math

from crane_absorber import cases, model, tuning
from crane_absorber.report import runs
from crane_absorber.report.settings import case_name, close, DEG, fmt, Row, Section, verdict
from crane_absorber.studies import design
from crane_absorber.studies import maps
import numpy as np

CABLE = 'cable'
"""Case I: the absorber mass clamped on the cable above the payload."""

BELOW = 'below'
"""Case II: the pendulum absorber hung below the payload."""

CASE1_LAM = 0.005
"""The force of Case I, lam (F2 = lam M2 L Omega^2): not stated by the paper (erratum 10)."""

CASE1_DAMPING = 0.05
"""Damping rate d = c1 / (M2 L^2 Omega) of the payload alone that the Case I damper gives."""

CASE2_F1 = 0.002
"""The side force of Case II as a fraction of the suspended weight (lam is not stated)."""

CASE2_D1 = 0.05
"""The payload damping of Case II (not stated)."""


def case1_d1(point):
    """
    Return Case I's d1 of the suspension damper that gives the payload alone d = 0.05.

    The paper's Case I damps theta1 (the cable above the absorber) by an unstated c. Here c1
    is the damper that gives the payload alone (mass M2 on the whole cable L) a rate
    d = c1 / (M2 L^2 Omega) = :data:`CASE1_DAMPING`: d1 = d mu ((1 + eta) / eta)^2 in the
    groups of :func:`model.case1_from_groups`, so every curve shares one baseline. A map
    input (``point`` holds mu and eta).
    """
    return CASE1_DAMPING * point['mu'] * ((1.0 + point['eta']) / point['eta']) ** 2


case1_d1.needs = ('mu', 'eta')
case1_d1.description = 'd1 = 0.05 mu ((1 + eta)/eta)^2 (one suspension damper)'


def case1(mu, eta, lam, n=1.0):
    """Return ``(crane, force)`` of Case I with the suspension damper of :func:`case1_d1`."""
    d1 = case1_d1({'mu': mu, 'eta': eta})
    return cases.from_groups(CABLE, mu=mu, eta=eta, lam=lam, n=n, d1=d1)


def case2(mu, eta, d2, n=1.0):
    """Return ``(crane, force)`` of Case II at the force and payload damping assumed here."""
    return cases.from_groups(BELOW, mu=mu, eta=eta, f1=CASE2_F1, n=n, d1=CASE2_D1, d2=d2)


# --------------------------------------------------------------------------------------------
# Figure 3: Case I, linear, Eq 14


def eq14(eta, mu, n):
    """Return the paper's Eq 14: the undamped Case I payload amplitude |B1 Omega^2 / lam|."""
    e, m = eta, mu
    return np.abs((1 + e) * (1 + e - e * (1 - m) * n ** 2)
                  / (n ** 4 * e * (1 - m) + (1 + e) ** 2 * (1 - n ** 2)))


def fig03(settings, figures):
    """Return Fig 3: linear Case I maps over (eta, mu), checked against Eqs 14 and 15."""
    sec = Section('fig03')
    points = settings.map_points * 2
    eta = np.linspace(0.1, 5.0, points)
    mu = np.linspace(0.05, 0.95, points)
    e, m = np.meshgrid(eta, mu)
    panels, worst, worse = [], 0.0, {}
    for n in (0.5, 0.9, 1.1, 1.5):
        res = maps.steady_map(cases.groups_builder(CABLE), ('eta', eta), ('mu', mu),
                              {'n': n, 'lam': 1.0}, method='linear', baseline=True)
        paper = eq14(e, m, n)
        finite = np.isfinite(paper) & np.isfinite(res.linear_payload) & (paper < 1e6)
        worst = max(worst, float(np.max(np.abs(res.linear_payload[finite] / paper[finite]
                                               - 1))))
        base = float(np.nanmedian(res.baseline))
        worse[n] = float(np.mean(res.linear_payload > base * (1 + 1e-9)))
        panels.append({'title': f'n = {n}: |B1 Omega^2 / lam| (Eq 14)', 'x': eta, 'y': mu,
                       'z': res.linear_payload, 'log': True, 'zmin': 0.05, 'zmax': 50.0,
                       'xlabel': 'eta = L1 / L2', 'ylabel': 'mu = M2 / (M1 + M2)',
                       'zlabel': 'payload amplitude / lam',
                       'contours': [(res.linear_payload, [base], 'w')]})
    path = figures / 'paper_fig03.png'
    runs.plots().map_figure(panels, path, title=f'Fig 3 analogue: {case_name(CABLE)}, linear '
                            '(white: the payload alone)')
    sec.figures.append(path)
    # Eq 15 at n = 1.
    crane, force = cases.from_groups(CABLE, mu=0.5, eta=1.0, lam=1.0, n=1.0)
    ours15 = float(runs.linear_payload_amplitude(crane, force))
    eq15 = (1 + 1.0 * 0.5) * (1 + 1.0) / (1.0 * (1 - 0.5))
    sec.rows += [
        Row('Fig 3 / Eq 14', 'undamped Case I payload amplitude |B1 Omega^2/lam| over the '
            '(eta, mu) grid', 'Eq 14', f'max relative difference {worst:.1e} against our '
            'linearised Lagrangian model', verdict(worst < 1e-6),
            'Eq 14 is right (its denominator is (Omega^2 eta - ... ), ours from the Jacobians)'),
        Row('Eq 15', 'payload amplitude at n = 1, mu = 0.5, eta = 1',
            f'(1 + eta mu)(1 + eta) / (eta (1 - mu)) = {fmt(eq15)}', fmt(ours15),
            verdict(close(ours15, eq15, 1e-6)), 'the undamped linear model at resonance'),
        Row('Fig 3 text', 'below resonance no (eta, mu) is worse than the payload alone; '
            'above it some are', 'qualitative',
            'grid fraction worse than the payload alone: '
            + ', '.join(f'n = {n}: {100 * f:.0f} %' for n, f in worse.items()),
            verdict(worse[0.5] == 0 and worse[0.9] == 0
                    and (worse[1.1] > 0 or worse[1.5] > 0)),
            'undamped linear maps over our (eta, mu) ranges'),
    ]
    sec.data.update(eq14_max_relative_difference=worst, eq15=ours15, worse_fraction=worse)
    sec.text['params'] = ('stated: Omega^2 = 1 (we use L = 20 m; the ratio is what is '
                          'plotted), undamped; assumed: the four n values (0.5, 0.9, 1.1, '
                          '1.5) and the axes ranges, which the paper does not give.')
    return sec


# --------------------------------------------------------------------------------------------
# Figure 4: Case I, nonlinear frequency response


def fig04(settings, figures):
    """Return Fig 4: Case I nonlinear sweeps, a light absorber (left) and a heavy one."""
    sec = Section('fig04')
    n = runs.sweep_grid(settings)
    specs = [(0.95, 1.0), (0.95, 3.0), (0.95, 10.0), (0.5, 1.0)]
    labels = [f'mu = {mu}, eta = {eta:g}' for mu, eta in specs] + ['payload alone']
    res = runs.sweep_each(runs.with_baseline([case1(mu, eta, CASE1_LAM) for mu, eta in specs]),
                          n, settings, labels)
    alone = runs.payload_alone_curves(res, 4, '--')
    panels = [runs.sweep_panel('mu = 0.95 (absorber 5 % of the mass)',
                               runs.curve_family(res, 0, labels[:3]) + alone),
              runs.sweep_panel('mu = 0.5, eta = 1 (absorber as heavy as the payload)',
                               runs.frc_curves(res, 3, labels[3], runs.COLORS[3]) + alone)]
    path = runs.plots().line_figure(panels, figures / 'paper_fig04.png',
                                    title=f'Fig 4 analogue: {case_name(CABLE)}, nonlinear up '
                                    'sweeps (dotted: linear)')
    sec.figures.append(path)
    peak_base = float(np.nanmax(res.up_payload[4]))
    peaks = [float(np.nanmax(res.up_payload[i])) for i in range(4)]
    shifts = [float(res.n[i][np.nanargmax(res.up_payload[i])]) for i in range(5)]
    reductions = [peak_base / p for p in peaks]
    heavy_ok = max(reductions[:3]) < 1.3
    sec.rows += [
        Row('Fig 4 left', 'mu = 0.95: resonance shift and amplitude reduction', '"minor '
            'shift", "very insignificant decrease"',
            '; '.join(f'eta = {eta:g}: peak at n = {s:.3f}, reduction x{r:.2f}' for
                      (mu, eta), s, r in zip(specs[:3], shifts[:3], reductions[:3])),
            verdict(heavy_ok), 'shape only: lam is not stated (erratum 10)'),
        Row('Fig 4 right', 'mu = 0.5, eta = 1: resonance shift and reduction',
            '"significant frequency shift and an amplitude reduction"',
            f'peak at n = {shifts[3]:.3f} (payload alone {shifts[4]:.3f}), reduction '
            f'x{reductions[3]:.2f}',
            verdict(reductions[3] > 1.1 and abs(shifts[3] - shifts[4]) > 0.05),
            'the shift is there; the reduction depends on the unstated damping and force '
            '(errata 2, 10): with one suspension damper shared with the payload alone, a heavy '
            'absorber on the cable raises the resonant payload swing' if reductions[3] <= 1.1
            else 'shape only: lam is not stated (erratum 10)'),
    ]
    sec.data.update(reductions=reductions, peak_n=shifts, unsteady=res.unsteady(),
                    jumps=len(res.jumps))
    sec.text['params'] = (f'stated: L = 20 m, mu = 0.95 with several eta (left), mu = 0.5 '
                          f'with eta = 1 (right), damping on the upper cable only; assumed: '
                          f'lam = {CASE1_LAM} (F2 = lam M2 L Omega^2, not stated: erratum 10), '
                          'the eta values 1, 3, 10, and the damper: the suspension damper that '
                          'gives the payload alone d = 0.05 (the same for every curve).')
    return sec


# --------------------------------------------------------------------------------------------
# Figures 5 and 8: the maps of Cases I and II


def maps_figure(sec, number, kind, eta_range, mu_range, fixed, mus, settings, figures):
    """
    Draw Fig 5 or 8 into ``sec``: the maps over (eta, mu) at n = 1 and over (eta, n) at mus.

    Both figures have the same layout and the frequency range n = 0.5-1.6; what differs (the
    kind, the eta and mu ranges, the held groups, the two mu) is passed in.

    Returns
    -------
    eta, mu, n : numpy.ndarray
        The axes.
    results : list of MapResult
        The map at n = 1, then one per mu of ``mus``.

    """
    p = settings.map_points
    eta = np.linspace(*eta_range, p)
    mu = np.linspace(*mu_range, p)
    n = np.linspace(0.5, 1.6, p)
    results = runs.amplitude_maps(kind, eta, mu, n, fixed, mus, settings)
    path = runs.amplitude_maps_figure(results, ('n = 1',) + tuple(f'mu = {m:g}' for m in mus),
                                      figures / f'paper_fig{number:02d}.png',
                                      f'Fig {number} analogue: {case_name(kind)}, nonlinear '
                                      'steady amplitudes')
    sec.figures.append(path)
    return eta, mu, n, results


# --------------------------------------------------------------------------------------------
# Figure 5: Case I maps


def fig05(settings, figures):
    """Return Fig 5: Case I nonlinear steady amplitudes over (eta, mu) and (eta, n)."""
    sec = Section('fig05')
    eta, mu, _, results = maps_figure(sec, 5, CABLE, (0.2, 5.0), (0.05, 0.95),
                                      {'lam': CASE1_LAM, 'd1': case1_d1}, (0.75, 0.95),
                                      settings, figures)
    top = results[0]
    row = int(np.argmin(np.abs(mu - 0.95)))
    eta_star = float(eta[int(np.nanargmax(runs.amplitude(top, 'absorber')[row]))])
    payload = runs.amplitude(top, 'payload')
    # "High" against the payload alone: at the smallest eta the absorber helps for no mu.
    low_eta_high = bool(np.all(payload[:, 0] >= 0.8 * top.baseline[:, 0]))
    edge = eta_star >= eta[-1] - 1e-12
    sec.rows += [
        Row('Fig 5a', 'eta of the largest absorber amplitude at high mu (0.95), n = 1',
            '"eta around 3.5"',
            fmt(eta_star, 3) + (' (the edge of our grid: the absorber swing grows with eta)'
                                if edge else ''),
            verdict(close(eta_star, 3.5, 0.25)),
            'read from a colour map, with lam and the damping unstated (erratum 10)'),
        Row('Fig 5b', 'payload amplitude high at low eta for any mu (n = 1)', 'qualitative',
            f'payload at eta = {eta[0]:g} at least 0.8 x the payload alone for every mu: '
            + ('yes' if low_eta_high else 'no'), verdict(low_eta_high),
            'shape only: the Case I damping and lam are not stated (errata 2, 10)'),
    ]
    sec.data.update(eta_of_absorber_peak=eta_star,
                    settled=[int(np.sum(r.settled)) for r in results])
    sec.text['params'] = (f'stated: n = 1 (top), mu = 0.75 and 0.95 (middle, bottom); '
                          f'assumed: lam = {CASE1_LAM}, the suspension damper of Fig 4, the '
                          'axes ranges.')
    return sec


# --------------------------------------------------------------------------------------------
# Figure 6: Case II, nonlinear frequency response


def fig06(settings, figures):
    """Return Fig 6: Case II nonlinear sweeps over eta (left) and over d2 (right)."""
    sec = Section('fig06')
    n = runs.sweep_grid(settings)
    etas = (0.5, 0.8, 1.0, 1.25, 2.0)
    d2s = (0.02, 0.05, 0.1, 0.2, 0.4)
    pairs = [case2(0.05, e, 0.1) for e in etas] + [case2(0.05, 1.0, d) for d in d2s]
    labels = ([f'eta = {e:g}' for e in etas] + [f'd2 = {d:g}' for d in d2s]
              + ['payload alone'])
    res = runs.sweep(runs.with_baseline(pairs), n, settings, labels)
    b = len(pairs)
    alone = runs.payload_alone_curves(res, b, '--')
    panels = [runs.sweep_panel('mu = 0.05, d2 = 0.1', runs.curve_family(res, 0, labels[:5])
                               + alone),
              runs.sweep_panel('mu = 0.05, eta = 1', runs.curve_family(res, 5, labels[5:b])
                               + alone)]
    path = runs.plots().line_figure(panels, figures / 'paper_fig06.png',
                                    title=f'Fig 6 analogue: {case_name(BELOW)}, nonlinear up '
                                    'sweeps (dotted: linear)')
    sec.figures.append(path)
    peak_base = float(np.nanmax(res.up_payload[b]))
    red = [peak_base / float(np.nanmax(res.up_payload[i])) for i in range(b)]
    best_eta = etas[int(np.argmax(red[:5]))]
    d2_peaks = [float(np.nanmax(res.up_payload[5 + i])) for i in range(5)]
    best_d2 = d2s[int(np.argmin(d2_peaks))]
    sec.rows += [
        Row('Fig 6 left', 'mu = 0.05, d2 = 0.1: payload peak reduction at eta = 1',
            '"for eta = 1 the payload amplitude is reduced significantly"',
            f'x{red[2]:.2f} at eta = 1; best of the curves: eta = {best_eta:g} '
            f'(x{max(red[:5]):.2f})', verdict(red[2] > 1.5 and best_eta == 1.0),
            'shape only: lam not stated (erratum 10)'),
        Row('Fig 6 right', 'mu = 0.05, eta = 1: higher d2 lowers the payload peak',
            '"the higher damping ratio can improve the response"',
            'peaks ' + ', '.join(f'd2 = {d:g}: {p * DEG:.2f} deg'
                                 for d, p in zip(d2s, d2_peaks))
            + f'; lowest at d2 = {best_d2:g}', verdict(d2_peaks[2] < d2_peaks[0]),
            'true up to an optimum; beyond it the peak grows again' if best_d2 < d2s[-1]
            else 'over the swept d2 values'),
    ]
    sec.data.update(reduction=dict(zip(labels[:b], red)))
    sec.text['params'] = (f'stated: L = 20 m, mu = 0.05, d2 = 0.1 (left), eta = 1 (right); '
                          f'assumed: the side force f1 = {CASE2_F1} of the suspended weight '
                          f'(lam = f1 / mu = {CASE2_F1 / 0.05:g}: lam is not stated, erratum '
                          f'10), d1 = {CASE2_D1} (not stated), the eta and d2 values. Damping '
                          "on the absolute angles (the paper's convention, erratum 3 "
                          'corrected).')
    return sec


# --------------------------------------------------------------------------------------------
# Figure 7 numbers (Case II, no figure)


def fig07(settings, figures):
    """Return Fig 7's numbers (no figure): its two frequencies and the mass-ratio claim."""
    sec = Section('fig07')
    omega = math.sqrt(model.GRAVITY / 20.0)
    found = []
    for w in (0.628, 0.691):
        crane, _ = case2(0.05, 1.0, 0.1)
        tuned = tuning.numerical_optimum(crane, w)
        found.append((w, w / omega, tuned.groups['eta']))
    reductions = {}
    for mu in (0.01, 0.03, 0.05, 0.1):
        crane, _ = case2(mu, 1.0, 0.1)
        reductions[mu] = tuning.performance(crane, design.design_band(crane)).reduction
    sec.rows += [
        Row('Fig 7a/b', 'the frequencies "Omega = 0.628 and Omega = 0.691"', '0.628, 0.691',
            '; '.join(f'read as omega = {w} rad/s: n = {n:.3f}, best linear eta = {e:.3f}'
                      for w, n, e in found) + f' (Omega = sqrt(g / 20 m) = {omega:.4f} rad/s)',
            'differs', 'ambiguous units: Omega names the natural frequency elsewhere; the '
            'values only make sense as forcing frequencies omega in rad/s at L = 20 m'),
        Row('Fig 7c', 'reasonable reduction for mu > 0.03 (eta = 1, d2 = 0.1)',
            '"mu > 0.03"', 'linear peak reduction (0.1-5 Omega): ' + ', '.join(
                f'mu = {m:g}: x{r:.2f}' for m, r in reductions.items()),
            verdict(reductions[0.03] > 1.5 and reductions[0.01] < reductions[0.03]),
            '"reasonable" read as a peak reduction above x1.5; d1 is not stated'),
    ]
    sec.data.update(fig7_eta=found, fig7c_reduction=reductions)
    return sec


# --------------------------------------------------------------------------------------------
# Figure 8: Case II maps


def fig08(settings, figures):
    """Return Fig 8: Case II nonlinear steady amplitudes, the strip of least payload swing."""
    sec = Section('fig08')
    eta, mu, n, results = maps_figure(sec, 8, BELOW, (0.3, 2.5), (0.01, 0.3),
                                      {'f1': CASE2_F1, 'd1': CASE2_D1, 'd2': 0.1},
                                      (0.05, 0.25), settings, figures)
    top, mid = results[0], results[1]
    argmin_eta = eta[np.nanargmin(runs.amplitude(top, 'payload'), axis=1)]
    exact = []
    for m in (mu[0], mu[-1]):
        crane, force = case2(float(m), 1.0, 0.1)
        exact.append(tuning.numerical_optimum(crane, force.frequency).groups['eta'])
    strip = runs.amplitude(top, 'payload') < 0.5 * top.baseline
    de = eta[1] - eta[0]
    widths = strip.sum(axis=1) * de
    i, j = np.unravel_index(np.nanargmax(runs.amplitude(top, 'absorber')), top.shape)
    eta_peak, mu_peak = float(eta[j]), float(mu[i])
    # eta-n plane (mu = 0.05): at each n, the eta of least payload swing; linear: eta = n^2.
    best_eta = eta[np.nanargmin(runs.amplitude(mid, 'payload'), axis=1)]
    inside = (n ** 2 >= eta[0]) & (n ** 2 <= eta[-1])
    dev = float(np.max(np.abs(best_eta[inside] - n[inside] ** 2))) if inside.any() else \
        math.nan
    sec.rows += [
        Row('Fig 8a/b', 'eta of least payload swing at n = 1, over mu', '"around eta = 1" '
            '(a blue strip)', f'grid: {argmin_eta.min():.3f} ... '
            f'{runs.finite_max(argmin_eta):.3f} (spacing {de:.3f}); linear optimum: '
            f'{exact[0]:.4f} at mu = {mu[0]:g}, {exact[1]:.4f} at mu = {mu[-1]:g}',
            verdict(np.all(np.abs(argmin_eta - 1) <= 0.2 + de)),
            'the undamped antiresonance is exactly eta = n^2 (Eq 17); damping moves it a little'),
        Row('Fig 8a/b', 'the strip narrows at low mu', 'qualitative',
            f'width of payload < half the payload alone: {widths[0]:.2f} at mu = {mu[0]:g}, '
            f'{widths[-1]:.2f} at mu = {mu[-1]:g}', verdict(widths[0] < widths[-1]),
            'the strip read as the payload below half the payload alone'),
        Row('Fig 8a', 'largest absorber swing', '"at low values of mu and eta around 1.5"',
            f'eta = {eta_peak:.2f}, mu = {mu_peak:.3f}',
            verdict(mu_peak <= mu[0] + 2 * (mu[1] - mu[0]) and close(eta_peak, 1.5, 0.15)),
            'low mu: yes; eta: ours peaks near the tuned eta, with f1 and d1 assumed (lam and '
            'd1 unstated, erratum 10). With lam held instead of f1 the force would vanish '
            'with mu and so would this peak'),
        Row('Fig 8c/d', 'the strip of least payload swing in the eta-n plane (mu = 0.05)',
            '"looking like a straight line"',
            f'eta of least swing at each n = n^2 within {dev:.3f} (grid spacing {de:.3f})',
            verdict(dev <= 2 * de + 0.02),
            'the linear antiresonance n^2 = eta: nearly straight over the plotted range'),
    ]
    sec.data.update(argmin_eta=argmin_eta.tolist(), strip_width=widths.tolist(),
                    absorber_peak=(eta_peak, mu_peak))
    sec.text['params'] = (f'stated: n = 1 (top), mu = 0.05 and 0.25, d2 = 0.1 (Fig 7); '
                          f'assumed: f1 = {CASE2_F1}, d1 = {CASE2_D1}, the axes ranges.')
    return sec
