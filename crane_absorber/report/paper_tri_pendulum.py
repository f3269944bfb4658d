"""
The paper's Figs 10-13: the tri-pendulum in the payload cage (Case III).

One function per figure, each returning a :class:`~crane_absorber.report.settings.Section`
(figure, rows with verdicts, parameters): the Den Hartog rule and eta_lim (Fig 10), numerical
against Den Hartog tuning (Fig 11), the payload amplitude over frequency and absorber damping
(Fig 12), and the frequency responses over d2 and over the descent (Fig 13, with a descent
in the time domain beyond it). The design point is the paper's Section 5
(:data:`crane_absorber.tuning.PAPER_SECTION5`).
"""

import math

from crane_absorber import cases, tuning
from crane_absorber.report import runs
from crane_absorber.report.settings import case_name, close, DEG, fmt, Row, Section, verdict
from crane_absorber.studies import descent
import numpy as np

TRI_PENDULUM = 'tri_pendulum'
"""Case III: the tri-pendulum on its bearing in the payload cage."""

SECTION5 = tuning.PAPER_SECTION5
"""The paper's Section 5 design point (mu, d1, f1)."""

OMEGA1_AXIS = r'$n = \omega / \Omega_1$'
"""The frequency axis of the Case III sweeps."""

NARROW = (0.75, 1.25, (0.85, 1.15))
"""Range and dense part of the Case III sweeps (its tuning band is narrow)."""


def case3(gamma, eta, d2, n=1.0, mu=SECTION5['mu'], d1=SECTION5['d1'], f1=SECTION5['f1'],
          mode='absolute'):
    """Return ``(crane, force)`` of Case III, by default at the Section 5 design point."""
    return cases.from_groups(TRI_PENDULUM, mu=mu, gamma=gamma, eta=eta, f1=f1, n=n, d1=d1,
                             d2=d2, damping_mode=mode)


def numerical_gamma(eta, d2=1e-6):
    """Return the numerically optimal gamma at omega = Omega1 (d2 held), Section 5 point."""
    crane, _ = case3(1.39, eta, d2)
    return tuning.numerical_optimum(crane, crane.groups()['omega'], hold='d2').groups['gamma']


def eq24(mu, gamma, eta, d1, d2, n):
    """Return the paper's Eq 24 (erratum 7 fixed): payload and absorber amplitudes per f1."""
    b = eta * (gamma - 1) / (gamma ** 2 + 2)
    w = n
    det = ((1 - w ** 2 + 1j * w * d1) * (-w ** 2 + b + 1j * w * d2)
           - w ** 4 * mu * (gamma - 1) ** 2 / (gamma ** 2 + 2))
    return np.abs((-w ** 2 + b + 1j * w * d2) / det), np.abs(w ** 2 * b / det)


def narrow_grid(settings):
    """Return the frequency ratios of the Case III sweeps."""
    low, high, dense = NARROW
    return runs.sweep_grid(settings, low, high, dense)


# --------------------------------------------------------------------------------------------
# Figure 10: Eq 27 and eta_lim


def fig10(settings, figures):
    """Return Fig 10: gamma of Eq 27 and of the corrected rule, and where they are real."""
    sec = Section('fig10')
    eta = np.linspace(4.0, 30.0, 4 * settings.gamma_points)
    curves = []
    colors = {0.01: 'tab:blue', 0.05: 'tab:orange', 0.1: 'tab:green'}
    for mu, color in colors.items():
        for rule, style in (('paper', '-'), ('corrected', '--')):
            low = [tuning.gamma_roots(rule, mu, e)[0] if tuning.gamma_roots(rule, mu, e)
                   else math.nan for e in eta]
            curves.append({'x': eta, 'y': low, 'color': color, 'style': style,
                           'label': f'mu = {mu} ({"Eq 27" if rule == "paper" else "corrected"})'})
    mus = np.linspace(0.001, 0.3, 200)
    limit_paper = [tuning.eta_limit(m) for m in mus]
    limit_right = [tuning.corrected_eta_limit(m) for m in mus]
    panels = [{'title': 'gamma = h1/h2 of the Den Hartog rule (compact root)', 'curves': curves,
               'xlabel': 'eta = l1 / h2', 'ylabel': 'gamma', 'ylim': (1.0, 2.8)},
              {'title': 'smallest eta with a real gamma', 'xlabel': 'mu', 'ylabel': 'eta_lim',
               'curves': [{'x': mus, 'y': limit_paper, 'label': 'Eq 27: 2(1+sqrt 3)/(1+mu)^2',
                           'color': 'k'},
                          {'x': mus, 'y': limit_right, 'label': 'corrected: 2(1+sqrt(3(1-mu)))',
                           'color': 'tab:red', 'style': '--'}],
               'fill': [(mus, limit_paper, np.full(mus.size, 6.0), 'tab:blue',
                         'Eq 27 has real roots')]}]
    path = runs.plots().line_figure(panels, figures / 'paper_fig10.png',
                                    title="Fig 10 analogue: the paper's rule and the "
                                    'corrected one')
    sec.figures.append(path)
    g_paper = tuning.gamma_roots('paper', 0.05, 10.0)[0]
    spread = [tuning.gamma_roots('paper', m, 10.0)[0] for m in (0.01, 0.1)]
    lim0 = 2.0 * (1.0 + math.sqrt(3.0))
    sec.rows += [
        Row('Fig 10 left', 'gamma at eta = 10 (mu = 0.05)', '"around 1.3"', fmt(g_paper, 5),
            verdict(close(g_paper, 1.3, 0.05)), 'Eq 27 (the paper rounds 1.3456)'),
        Row('Fig 10 left', 'gamma "almost independent of the mass ratio" (eta = 10)',
            'qualitative', f'mu = 0.01: {spread[0]:.4f}, mu = 0.1: {spread[1]:.4f}',
            verdict(abs(spread[1] - spread[0]) < 0.1 * spread[0]),
            'criterion: less than 10 % change for a tenfold mu'),
        Row('Fig 10 right / text', 'eta_lim = 2 (1 + sqrt 3)/(1 + mu)^2 at mu -> 0',
            '"approximately eta > 5.5"', fmt(tuning.eta_limit(1e-9), 4),
            verdict(close(tuning.eta_limit(1e-9), 5.5, 0.01)),
            f'2 (1 + sqrt 3) = {lim0:.4f}'),
        Row('Fig 10 right', 'eta_lim at mu = 0.05: Eq 27 against the corrected rule',
            f'{tuning.eta_limit(0.05):.4f} (Eq 27 formula)',
            f'corrected: {tuning.corrected_eta_limit(0.05):.4f}', 'new',
            'the corrected rule b = 1 - eps has real roots for eta >= 2(1 + sqrt(3(1 - mu)))'),
    ]
    sec.data.update(gamma_eq27=g_paper, eta_lim_paper=tuning.eta_limit(0.05),
                    eta_lim_corrected=tuning.corrected_eta_limit(0.05))
    sec.text['params'] = ('stated: Eq 27, eta_lim; assumed: the three mu values 0.01, 0.05, '
                          '0.1 and the eta range.')
    return sec


# --------------------------------------------------------------------------------------------
# Figure 11: numerical against Den Hartog tuning


def gamma_scan(eta, gammas):
    """
    Return Fig 11a: the linear payload amplitude at omega = Omega1 over ``gammas``.

    Returns
    -------
    curves : list of dict
        One curve per d2, in degrees.
    optima : dict
        The numerically optimal gamma of each d2.
    worst : float
        The largest relative difference from the paper's Eq 24.

    """
    d1, mu, f1 = SECTION5['d1'], SECTION5['mu'], SECTION5['f1']
    curves, optima, worst = [], {}, 0.0
    for d2, color in ((1e-4, 'tab:blue'), (0.01, 'tab:orange'), (0.04, 'tab:green'),
                      (0.08, 'tab:red')):
        amp = np.array([runs.linear_payload_amplitude(*case3(g, eta, d2)) for g in gammas])
        a24 = eq24(mu, gammas, eta, d1, d2, 1.0)[0] * f1
        worst = max(worst, float(np.max(np.abs(amp / a24 - 1))))
        optima[d2] = numerical_gamma(eta, d2)
        curves.append({'x': gammas, 'y': amp * DEG, 'color': color, 'label': f'd2 = {d2:g}'})
    return curves, optima, worst


def tuning_gains(eta, g_paper, g_num, d2):
    """
    Return how much more the numerical tuning lowers the payload than Eq 27's (Fig 11b).

    Returns
    -------
    gain_at, gain_peak : float
        Decrease below the payload alone, numerical over Eq 27, at omega = Omega1 and at the
        band peak.
    peak_ratio : float
        The band peak of Eq 27's tuning over the numerical one's.

    """
    perf = {}
    for label, g in (('paper', g_paper), ('numerical', g_num)):
        crane, force = case3(g, eta, d2)
        p = tuning.performance(crane)
        perf[label] = (p.payload_peak, runs.linear_payload_amplitude(crane, force),
                       p.baseline_peak)
    base_peak = perf['paper'][2]
    base_at = SECTION5['f1'] / SECTION5['d1']          # payload alone at omega = Omega1
    gain_at = (base_at - perf['numerical'][1]) / (base_at - perf['paper'][1])
    gain_peak = (base_peak - perf['numerical'][0]) / (base_peak - perf['paper'][0])
    return gain_at, gain_peak, perf['paper'][0] / perf['numerical'][0]


def fig11(settings, figures):
    """Return Fig 11: the payload amplitude over gamma, and sweeps of both tunings."""
    sec = Section('fig11')
    eta, mu = 10.0, SECTION5['mu']
    gammas = np.linspace(1.25, 1.55, settings.gamma_points)
    g_paper = tuning.paper_den_hartog(mu, eta).crane.absorber.gamma
    g_num = numerical_gamma(eta)
    g_corr = tuning.corrected_den_hartog(mu, eta).crane.absorber.gamma
    hinf = tuning.hinf_optimum(tuning.corrected_den_hartog(mu, eta).crane)
    curves, optima, worst24 = gamma_scan(eta, gammas)
    vlines = [(g_paper, f'Eq 27: {g_paper:.4f}', 'k'), (g_num, f'numerical: {g_num:.4f}',
                                                        'tab:blue')]
    d2 = tuning.PAPER_D2
    res = runs.sweep(runs.with_baseline([case3(g_paper, eta, d2), case3(g_num, eta, d2)]),
                     narrow_grid(settings), settings,
                     ['Den Hartog (Eq 27)', 'numerical', 'alone'])
    right = (runs.frc_curves(res, 0, f'Eq 27, gamma = {g_paper:.4f}', 'tab:red', '--')
             + runs.frc_curves(res, 1, f'numerical, gamma = {g_num:.4f}', 'tab:blue')
             + runs.payload_alone_curves(res, 2, ':'))
    panels = [{'title': 'payload amplitude at omega = Omega1 (mu = 0.05, eta = 10)',
               'curves': curves, 'vlines': vlines, 'xlabel': 'gamma = h1 / h2',
               'ylabel': 'payload amplitude, deg', 'logy': True},
              runs.sweep_panel(f'frequency response, d2 = {d2:g}', right, OMEGA1_AXIS)]
    path = runs.plots().line_figure(panels, figures / 'paper_fig11.png',
                                    title=f'Fig 11 analogue: {case_name(TRI_PENDULUM)} tuning '
                                    '(right: nonlinear sweeps, dotted linear)')
    sec.figures.append(path)
    gain_at, gain_peak, peak_ratio = tuning_gains(eta, g_paper, g_num, d2)
    eps = tuning.case3_coupling(mu, g_corr, eta)[2]
    sec.rows += [
        Row('Fig 11 / Eqs 24-26', 'linear payload amplitude at omega = Omega1 over gamma',
            'Eqs 24-26', f'max relative difference {worst24:.1e} (Eq 24 with erratum 7)',
            verdict(worst24 < 1e-6), 'Eq 24 with the phase convention fixed (erratum 7)'),
        Row('Fig 11 / Eq 27', 'Den Hartog gamma (mu = 0.05, eta = 10)', '1.3456',
            fmt(g_paper, 6), verdict(close(g_paper, 1.3456, 1e-4)),
            'Eq 27, i.e. the rule with the raw mu (wrong, see below)'),
        Row('Fig 11a', 'numerically optimal gamma at omega = Omega1', '1.3944',
            f'{g_num:.6f} (d2 -> 0; 5 - sqrt 13 = {5 - math.sqrt(13):.6f}); d2 = 0.01, 0.04, '
            f'0.08: ' + ', '.join(f'{optima[d]:.4f}' for d in (0.01, 0.04, 0.08)),
            verdict(close(g_num, 1.3944, 1e-4)),
            'it is b = 1: the absorber antiresonance put on the forcing frequency'),
        Row('Fig 11 (ours)', 'corrected Den Hartog gamma, b = 1 - eps', '-',
            f'{g_corr:.4f}, d2 = {tuning.den_hartog_d2(eps):.4f}, eps = {eps:.5f}', 'new',
            'the rule applied with the effective mass ratio eps = mu (gamma-1)^2/(gamma^2+2)'),
        Row('Fig 11 (ours)', 'H-infinity optimum (band 0.5-1.5 Omega1, gamma and d2 jointly)',
            '-', f'gamma = {hinf.crane.absorber.gamma:.4f}, d2 = {hinf.groups["d2"]:.4f}, '
            f'peak {hinf.performance.payload_peak * DEG:.3f} deg', 'new'),
        Row('Fig 11b', 'numerical tuning "more than twice more effective"', '> 2',
            f'decrease of the payload amplitude, numerical / Eq 27: x{gain_at:.2f} at '
            f'omega = Omega1, x{gain_peak:.2f} at the band peak (d2 = {d2:g})',
            verdict(gain_at > 2 and gain_peak > 2),
            'reading "reduction" as the decrease below the payload alone; as a ratio of '
            f'peaks it is only x{peak_ratio:.2f}'),
    ]
    sec.data.update(gamma_paper=g_paper, gamma_numerical=g_num, gamma_corrected=g_corr,
                    gamma_hinf=hinf.crane.absorber.gamma, d2_hinf=hinf.groups['d2'],
                    numerical_by_d2=optima)
    sec.text['params'] = (f'stated: mu = 0.05, eta = 10 (Fig 10), omega = Omega1, d1 = 0.05, '
                          f'f1 = 0.002 (Figs 12-13); assumed: d2 (not stated for Fig 11: we '
                          f'show 1e-4 to 0.08 left and {d2:g} right), time in units of '
                          '1/Omega1.')
    return sec


# --------------------------------------------------------------------------------------------
# Figure 12: the payload amplitude over omega and d2


def fig12(settings, figures):
    """Return Fig 12: payload amplitude maps over (n, d2), linear and nonlinear (contours)."""
    sec = Section('fig12')
    pn, pd = settings.surface_points
    n = np.linspace(0.8, 1.2, pn)
    d2 = np.geomspace(0.005, 0.2, pd)
    linear_panels, nonlinear_panels, critical, diffs, strokes = [], [], {}, {}, {}
    for eta in (10.0, 15.0, 20.0):
        gamma = numerical_gamma(eta)
        fixed = {'mu': SECTION5['mu'], 'gamma': gamma, 'eta': eta, 'd1': SECTION5['d1'],
                 'f1': SECTION5['f1']}
        res = runs.steady_map(TRI_PENDULUM, ('n', n), ('d2', d2), fixed, settings)
        common = {'x': n, 'y': d2, 'logy': True, 'xlabel': OMEGA1_AXIS,
                  'ylabel': r'$d_2$', 'zlabel': r'$A_1$, deg', 'share': 'A1'}
        linear_panels.append(dict(common, title=f'linear: eta = {eta:g}, gamma = {gamma:.4f}',
                                  z=res.linear_payload * DEG, linear=True))
        crane, _ = case3(gamma, eta, 0.04)
        critical[eta] = tuning.critical_damping(crane).groups['d2']
        if res.payload is None:
            diffs[eta], strokes[eta] = math.nan, (math.nan, 0, 0)
            continue
        nonlinear_panels.append(dict(common, title=f'nonlinear: eta = {eta:g}',
                                     z=res.payload * DEG))
        ok = res.settled & np.isfinite(res.payload)
        diffs[eta] = float(np.max(np.abs(res.payload[ok] - res.linear_payload[ok]))
                           / np.max(res.linear_payload[ok]))
        over = res.absorber[ok] > math.pi
        kept = res.absorber[ok][~over]
        strokes[eta] = (float(np.max(kept)) * DEG if kept.size else math.nan,
                        int(np.sum(over)), int(over.size))
    path = runs.plots().map_figure(linear_panels + nonlinear_panels,
                                   figures / 'paper_fig12.png', ncols=3, width=4.6,
                                   height=3.6, title='Fig 12 analogue: payload amplitude A1 '
                                   '(deg, one colour scale), f1 = 0.002, mu = 0.05, d1 = 0.05')
    sec.figures.append(path)
    values = [critical[e] for e in (10.0, 15.0, 20.0)]
    sec.rows += [
        Row('Fig 12', 'the critical d2 (two peaks -> one) falls as eta grows', 'qualitative',
            ', '.join(f'eta = {e:g}: {c:.4f}' for e, c in critical.items()),
            verdict(values[0] > values[1] > values[2]),
            'critical: where the two linear payload peaks merge (tuning.critical_damping)'),
        Row('Fig 12', 'nonlinear against linear payload amplitude (f1 = 0.002)', '-',
            'largest |nonlinear - linear| over the map, in units of its linear maximum: '
            + ', '.join(f'eta = {e:g}: {100 * d:.0f} %' for e, d in diffs.items())
            + '; largest absorber swing: ' + ', '.join(
                f'{v[0]:.0f} deg' + (f' (over the top at {v[1]} of {v[2]} points)' if v[1]
                                     else '') for v in strokes.values()), 'new',
            'at light absorber damping the absorber swings tens of degrees at this force: '
            'the tuned absorber is nonlinear (softening) where the linear map has its '
            'notch'),
    ]
    sec.data.update(critical_d2=critical, nonlinear_difference=diffs)
    sec.text['params'] = ('stated: optimal gamma, F1 = 0.002, mu = 0.05, d1 = 0.05, eta = 10, '
                          '15, 20; assumed: "optimal gamma" is the numerical tuning of Fig 11 '
                          '(b = 1) at each eta, the n and d2 ranges.')
    return sec


# --------------------------------------------------------------------------------------------
# Figure 13: frequency responses over d2 and over the descent


FIG13_D2 = (0.01, 0.02, 0.04, 0.08, 0.16)
"""The absorber dampings of Fig 13a."""

FIG13_ETA = (10.0, 12.5, 15.0, 17.5, 20.0)
"""The cable lengths (eta = l1 / h2) of Fig 13b."""


def fig13_sweeps(settings, g0, eta0):
    """
    Return the sweeps of Fig 13 and their panels.

    (a): eta0 with the dampings :data:`FIG13_D2` and the payload alone; (b): d2 = 0.04 over
    :data:`FIG13_ETA`, gamma retuned at each eta, then frozen at g0, then the payload alone.
    """
    n = narrow_grid(settings)
    family = runs.with_baseline([case3(g0, eta0, d) for d in FIG13_D2])
    base = family[-1]
    res_a = runs.sweep(family, n, settings, [f'd2 = {d:g}' for d in FIG13_D2] + ['alone'])
    left = runs.curve_family(res_a, 0, [f'd2 = {d:g}' for d in FIG13_D2])
    left += runs.payload_alone_curves(res_a, 5, ':')
    retuned = [case3(numerical_gamma(e), e, 0.04) for e in FIG13_ETA]
    frozen = [case3(g0, e, 0.04) for e in FIG13_ETA]
    res_b = runs.sweep(retuned + frozen + [base], n, settings,
                       [f'eta {e:g} retuned' for e in FIG13_ETA]
                       + [f'eta {e:g} frozen' for e in FIG13_ETA] + ['alone'])
    right = []
    for i, e in enumerate(FIG13_ETA):
        right += runs.frc_curves(res_b, i, f'eta = {e:g}', runs.COLORS[i])
        right += runs.frc_curves(res_b, 5 + i, None, runs.COLORS[i], '--', linear_too=False)
    right += runs.payload_alone_curves(res_b, 10, ':')
    panels = [runs.sweep_panel(f'eta = 10, gamma = {g0:.4f}', left, OMEGA1_AXIS),
              runs.sweep_panel('d2 = 0.04, gamma retuned (solid) / frozen at eta = 10 (dashed)',
                               right, OMEGA1_AXIS)]
    return res_a, res_b, panels


def fig13_descent(sec, crane, force, figures):
    """
    Add the time-domain descent beyond Fig 13b to ``sec``: figure, data and row.

    A 20 -> 40 m descent under resonant forcing, frozen against retuned with the live node's
    rules (:func:`crane_absorber.studies.descent.descent`).
    """
    run = descent.descent(crane, force, 20.0, 40.0, mode='den_hartog')
    curves = [{'x': run.t, 'y': run.payload_envelope[i] * DEG, 'label': name,
               'color': c} for i, (name, c) in enumerate(zip(descent.VARIANTS,
                                                             ('k', 'tab:red', 'tab:blue')))]
    length = [{'x': run.t, 'y': run.cable_length, 'label': 'cable length', 'color': 'k'}]
    panels = [{'title': 'payload swing envelope, resonant side force f1 = 0.002',
               'curves': curves, 'xlabel': 't, s', 'ylabel': 'deg'},
              {'title': 'hoist: 20 m -> 40 m (eta 10 -> 20, h2 = 2 m)', 'curves': length,
               'xlabel': 't, s', 'ylabel': 'm'}]
    path = runs.plots().line_figure(panels, figures / 'paper_fig13c_descent.png',
                                    title='Beyond Fig 13b: a descent in the time domain '
                                    '(frozen vs retuned, live-node rules)')
    sec.figures.append(path)
    final = {name: float(run.payload_envelope[i][-1]) * DEG
             for i, name in enumerate(descent.VARIANTS)}
    sec.data['descent_final_envelope_deg'] = final
    sec.rows.append(Row('Fig 13b (ours, time domain)', 'payload envelope at the end of a '
                        '20 -> 40 m descent, resonant forcing', '-', ', '.join(
                            f'{k}: {v:.2f} deg' for k, v in final.items()), 'new',
                        'descent.descent with the live node rules (corrected Den Hartog, '
                        'masses moving at up to 0.05 m/s and 0.5 m/s^2, their reaction in the '
                        'equations of motion: docs/model.md, Moving absorber masses)'))


def fig13(settings, figures):
    """Return Fig 13: sweeps over d2 (a) and over the descent (b), and a descent in time."""
    sec = Section('fig13')
    eta0 = 10.0
    g0 = numerical_gamma(eta0)
    res_a, res_b, panels = fig13_sweeps(settings, g0, eta0)
    path = runs.plots().line_figure(panels, figures / 'paper_fig13.png',
                                    title='Fig 13 analogue: nonlinear sweeps (dotted: linear)')
    sec.figures.append(path)
    crit = tuning.critical_damping(case3(g0, eta0, 0.04)[0]).groups['d2']
    i08 = FIG13_D2.index(0.08)
    peak08 = float(np.nanmax(res_a.up_payload[i08])) * DEG
    i04 = FIG13_D2.index(0.04)
    absorber04 = float(np.nanmax(res_a.up_absorber[i04])) * DEG
    linear04 = float(np.nanmax(res_a.fine_payload[i04])) * DEG
    sweep04 = float(np.nanmax(res_a.up_payload[i04])) * DEG
    base_peak = float(np.nanmax(res_a.up_payload[5])) * DEG
    base_linear = SECTION5['f1'] / SECTION5['d1'] * DEG
    d1_for_11 = SECTION5['f1'] / (11.0 / DEG)
    red_b = [base_peak / (float(np.nanmax(res_b.up_payload[i])) * DEG) for i in range(5)]
    red_f = [base_peak / (float(np.nanmax(res_b.up_payload[5 + i])) * DEG) for i in range(5)]
    sec.rows += [
        Row('Fig 13a', 'critical absorber damping (eta = 10, flattest response)', 'd2 = 0.08',
            f'{crit:.4f} (two peaks -> one, linear, at gamma = {g0:.4f})',
            verdict(close(crit, 0.08, 0.12)), 'the paper reads it from a plot'),
        Row('Fig 13a', 'largest payload amplitude with the absorber, d2 = 0.08',
            '"around 2 degrees"', f'{peak08:.2f} deg (nonlinear sweep)',
            verdict(1.5 <= peak08 <= 2.5),
            '"around 2" read as 1.5-2.5 deg; nonlinear sweep at the stated force and damping'),
        Row('Fig 13a / erratum 9', 'the payload alone under the same force',
            '"more than 11 degrees"', f'{base_peak:.2f} deg nonlinear, f1/(Omega1 d1) = '
            f'{base_linear:.2f} deg linear', verdict(base_peak > 11.0),
            f'erratum 9: with d1 = 0.05 the peak is f1/d1; 11 deg would need d1 = '
            f'{d1_for_11:.4f}'),
        Row('Fig 13b', 'd2 = 0.04, eta = 10-20: peak "multiple times lower" than the '
            'payload alone', '"multiple times lower"', 'reduction, gamma retuned: '
            + ', '.join(f'{r:.2f}' for r in red_b) + '; gamma frozen at eta = 10: '
            + ', '.join(f'{r:.2f}' for r in red_f), verdict(min(red_b) >= 2.0),
            'erratum 9: with eps ~ 0.002 the best reduction is about x1.5; a frozen gamma '
            'detunes and gives almost none'),
        Row('Fig 13a (ours)', 'absorber swing and nonlinearity at d2 = 0.04', '-',
            f'absorber peak {absorber04:.1f} deg; payload peak {sweep04:.2f} deg nonlinear '
            f'against {linear04:.2f} deg linear', 'new', 'the absorber works at tens of '
            'degrees at f1 = 0.002: its softening detunes it and moves the payload peaks'),
    ]
    sec.data.update(critical_d2=crit, peak_d2_008_deg=peak08, baseline_peak_deg=base_peak,
                    reduction_retuned=red_b, reduction_frozen=red_f)
    if settings.descent:
        fig13_descent(sec, *case3(g0, eta0, 0.04), figures)
    sec.text['params'] = ('stated: F1 = 0.002, mu = 0.05, d1 = 0.05; eta = 10 with varying d2 '
                          '(a), d2 = 0.04 with eta from 10 to 20 (b); assumed: gamma = the '
                          'numerical tuning at each eta (solid) or frozen at eta = 10 (dashed), '
                          'the d2 values.')
    return sec
