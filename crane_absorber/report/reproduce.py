"""
Regenerate the paper-reproduction and beyond-the-paper reports, figures and numbers.

One command rebuilds everything from the code (no number is typed in by hand)::

    .venv/bin/python -m crane_absorber.reproduce --out docs            # full, a few minutes
    .venv/bin/python -m crane_absorber.reproduce --out /tmp/r --quick  # tiny grids, seconds

It writes

- ``<out>/paper_reproduction.md``: the analogues of the paper's Figs 3, 4, 5, 6, 8, 10, 11, 12
  and 13 (what the paper shows, ours, the parameters stated and assumed, a verdict) and the
  table of every number the paper states next to ours, each with a verdict;
- ``<out>/beyond_the_paper.md``: relative against absolute absorber damping, the response to
  a wind-gust and a sea-state spectrum (Monte Carlo on the batch integrator against the
  linear spectral prediction) and a design chart, frozen against retuned;
- ``<out>/figures/*.png`` and ``<out>/reproduction_numbers.json`` (the table and the key
  results as data).

Each section is timed; the total is printed and written into the reports. The computation is
in the core modules (:mod:`~crane_absorber.studies.maps`, :mod:`~crane_absorber.studies.continuation`,
:mod:`~crane_absorber.studies.descent`, :mod:`~crane_absorber.tuning`,
:mod:`~crane_absorber.studies.broadband`, :mod:`~crane_absorber.studies.design`); this module chooses the
parameters, collects the numbers and writes the text; :mod:`~crane_absorber.plotting.report`
draws.
"""

import argparse
from dataclasses import dataclass, field
import json
import math
from pathlib import Path
import sys
import time

import numpy as np

from crane_absorber import integrate, linear, model, tuning
from crane_absorber.studies import broadband
from crane_absorber.studies import continuation
from crane_absorber.studies import descent
from crane_absorber.studies import design
from crane_absorber.studies import maps

COMMAND = '.venv/bin/python -m crane_absorber.reproduce --out docs'
"""The documented command that regenerates the reports."""

VERDICTS = ('reproduced', 'differs', 'new', 'used as stated', 'not reproduced')
"""Verdicts of the numbers table."""

SECTIONS = ('parameters', 'fig03', 'fig04', 'fig05', 'fig06', 'fig07', 'fig08', 'fig10',
            'fig11', 'fig12', 'fig13', 'conventions', 'broadband', 'design')
"""Sections of the reports, in order."""

DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Settings:
    """Resolution of the report: the full one and the quick one (for tests)."""

    quick: bool = False
    map_points: int = 31
    sweep_points: int = 61
    sweep_settle: int = 20
    map_settle: int = 30
    surface_points: tuple = (41, 26)
    gamma_points: int = 201
    mc_duration: float = 1200.0
    mc_count: int = 48
    mc_scales: tuple = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
    design_lengths: int = 21
    design_masses: tuple = (250.0, 500.0, 1000.0, 2000.0)
    design_sizes: tuple = (1.5, 2.5, 4.0)
    descent: bool = True
    sweep_extra: int = continuation.DEFAULT_MAX_EXTRA
    map_method: str = 'both'


QUICK = Settings(quick=True, map_points=5, sweep_points=6, sweep_settle=3, map_settle=4,
                 surface_points=(6, 4), gamma_points=21, mc_duration=45.0, mc_count=3,
                 mc_scales=(1.0,), design_lengths=3, design_masses=(500.0,),
                 design_sizes=(2.5,), descent=False, sweep_extra=0, map_method='linear')
"""Tiny grids: every file is produced, in seconds; the numbers are coarse."""


@dataclass
class Row:
    """One line of the numbers table."""

    where: str
    quantity: str
    paper: str
    ours: str
    verdict: str
    why: str = ''

    def __post_init__(self):
        model.check_choice('verdict', self.verdict, VERDICTS)
        if self.verdict in ('reproduced', 'differs') and not self.why:
            # A computed verdict can come out either way: it must carry its reading.
            raise ValueError(f'row {self.where!r} / {self.quantity!r} has no "why"')


@dataclass
class Section:
    """What one section produced."""

    name: str
    figures: list = field(default_factory=list)
    rows: list = field(default_factory=list)
    data: dict = field(default_factory=dict)
    text: dict = field(default_factory=dict)
    seconds: float = 0.0


def _fmt(value, digits=4):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return 'n/a'
    return f'{value:.{digits}g}'


def _close(ours, paper, rel):
    return abs(ours - paper) <= rel * abs(paper)


def _verdict(ok):
    return 'reproduced' if ok else 'differs'


# --------------------------------------------------------------------------------------------
# Shared helpers


STABLE_STEP = 1.5
"""Largest omega_max h of the RK4 step on the fastest mode (stability ends at 2.83; at 1.5 that
mode, barely excited by forcing near Omega, keeps 94 % of its amplitude per step)."""


def _steps_per_period(cranes, n_low, minimum=40):
    """
    RK4 steps per forcing period that keep omega_max h <= STABLE_STEP at the lowest
    forcing."""
    top = 0.0
    for crane in cranes:
        freqs = linear.linearize_crane(crane).modes()[0]
        top = max(top, float(np.max(freqs)) / crane.groups()['omega'])
    return max(minimum, int(math.ceil(2.0 * math.pi * top / (n_low * STABLE_STEP))))


def _sweep_grid(settings, low=0.5, high=1.6, dense=(0.82, 1.18)):
    """Frequency ratios, dense around the resonance."""
    n = settings.sweep_points
    outer = max(2, n // 6)
    inner = max(2, n - 2 * outer)
    return np.unique(np.concatenate([np.linspace(low, dense[0], outer, endpoint=False),
                                     np.linspace(dense[0], dense[1], inner),
                                     np.linspace(dense[1], high, outer + 1)[1:]]))


def _sweep(pairs, n, settings, labels, spp=None):
    cranes = [c for c, _ in pairs]
    spp = spp or _steps_per_period(cranes, float(np.min(n)))
    # The scalar backend: each branch at its own frequency and step (the batch backend steps
    # every branch with the shortest step for the longest period of the batch, which for up
    # and down branches at opposite ends of the grid costs several times more).
    return continuation.sweep(pairs, n, labels=labels, periods_settle=settings.sweep_settle,
                              steps_per_period=spp, max_extra=settings.sweep_extra,
                              backend='scalar')


class _Joined:
    """
    Several one-curve :class:`~crane_absorber.studies.continuation.Continuation` results seen as
    one (each crane swept with its own step)."""

    def __init__(self, results):
        self.parts = results
        for name in ('n', 'up_payload', 'down_payload', 'linear_payload', 'band',
                     'up_absorber'):
            setattr(self, name, np.concatenate([getattr(r, name) for r in results]))
        self.jumps = tuple(j for r in results for j in r.jumps)

    def unsteady(self):
        return sum(r.unsteady() for r in self.parts)


def _sweep_each(pairs, n, settings, labels):
    """:func:`_sweep` crane by crane, each with the step its own fastest mode needs."""
    return _Joined([_sweep([pair], n, settings, [label]) for pair, label in zip(pairs, labels)])


def _frc_curves(result, index, label, color, style='-', linear_too=True):
    n = result.n[index]
    curves = [{'x': n, 'y': result.up_payload[index] * DEG, 'label': label, 'color': color,
               'style': style}]
    if np.any(result.band[index]):
        curves.append({'x': n, 'y': result.down_payload[index] * DEG, 'label': None,
                       'color': color, 'style': '-.', 'width': 0.9})
    if linear_too:
        curves.append({'x': n, 'y': result.linear_payload[index] * DEG, 'label': None,
                       'color': color, 'style': 'none', 'marker': '.', 'size': 2})
    return curves


def _case1(mu, eta, lam, n=1.0, damping=0.05):
    """
    Case I with the suspension damper of the payload alone at d = ``damping``.

    The paper's Case I damps theta1 (the cable above the absorber) by an unstated c. Here c1
    is the damper that gives the payload alone (mass M2 on the whole cable L) a rate
    d = c1 / (M2 L^2 Omega) = ``damping``: d1 = damping mu ((1 + eta) / eta)^2 in the groups
    of :func:`model.case1_from_groups`, so every curve shares one baseline.
    """
    d1 = damping * mu * ((1.0 + eta) / eta) ** 2
    return model.case1_from_groups(mu, eta, lam=lam, n=n, d1=d1)


def _case1_d1(point):
    return 0.05 * point['mu'] * ((1.0 + point['eta']) / point['eta']) ** 2


_case1_d1.needs = ('mu', 'eta')
_case1_d1.description = 'd1 = 0.05 mu ((1 + eta)/eta)^2 (one suspension damper)'


def _nonlinear_spp(builder, fixed, axes, n_high):
    """
    Steps per shortest forcing period of a map: omega_max h <= STABLE_STEP (grid corners
    and middles)."""
    (xn, xv), (yn, yv) = axes
    top = 0.0
    for xi in (xv[0], xv[len(xv) // 2], xv[-1]):
        for yi in (yv[0], yv[len(yv) // 2], yv[-1]):
            point = {xn: float(xi), yn: float(yi)}
            kwargs = {k: (v(dict(fixed, **point)) if callable(v) else v)
                      for k, v in fixed.items()}
            kwargs.update(point)
            try:
                crane, _ = builder(**kwargs)
            except model.ModelError:
                continue
            freqs = linear.linearize_crane(crane).modes()[0]
            top = max(top, float(np.max(freqs)) / crane.groups()['omega'])
    return max(40, int(math.ceil(2.0 * math.pi * top / (n_high * STABLE_STEP))))


def _map(case, x, y, fixed, settings, method=None):
    method = method or settings.map_method
    builder = maps.groups_builder(case)
    fixed = maps.with_fixed(fixed)
    n_high = float(np.max(y[1])) if y[0] == 'n' else float(
        np.max(x[1])) if x[0] == 'n' else float(fixed.get('n', 1.0))
    spp = _nonlinear_spp(builder, {k: v for k, v in fixed.items()}, (x, y), n_high)
    return maps.steady_map(builder, x, y, fixed, method=method,
                           periods_settle=settings.map_settle, steps_per_period=spp)


def _amp(result, which):
    """Nonlinear amplitudes of a map where computed, else the linear ones, rad."""
    value = getattr(result, which)
    return getattr(result, f'linear_{which}') if value is None else value


def _map_panel(result, which, title, log=True, nonlinear=True):
    z = getattr(result, which if nonlinear else f'linear_{which}')
    if z is None:
        z = getattr(result, f'linear_{which}')
    names = {'eta': 'eta', 'mu': 'mu', 'n': 'n = omega / Omega', 'd2': 'd2'}
    return {'title': title, 'x': result.x, 'y': result.y, 'z': z * DEG, 'log': log,
            'xlabel': names.get(result.x_name, result.x_name),
            'ylabel': names.get(result.y_name, result.y_name), 'zlabel': f'{which} amplitude, deg'}


# --------------------------------------------------------------------------------------------
# The parameters the paper states


def parameters(settings, figures):
    """Rows for every parameter value the paper states, and how the report uses it."""
    sec = Section('parameters')
    omega = math.sqrt(model.GRAVITY / 20.0)
    used = 'used as stated'
    sec.rows += [
        Row('Sec 3.2', 'cable length of the primary system', 'L = 20 m',
            f'L = 20 m, Omega = sqrt(g/L) = {omega:.4f} rad/s (period {2 * math.pi / omega:.2f} '
            's)', used),
        Row('Fig 3', 'normalisation', 'Omega^2 = 1', 'maps of the ratio amplitude / lam: the '
            'scale drops out', used),
        Row('Fig 4', 'mass ratios', 'mu = 0.95 (left); mu = 0.5, eta = 1 (right)',
            'the same (mu = M2/(M1+M2), the payload share)', used),
        Row('Fig 5', 'mass ratios and frequency', 'n = 1; mu = 0.75; mu = 0.95', 'the same',
            used),
        Row('Figs 6, 7', 'Case II absorber', 'mu = 0.05, d2 = 0.1, eta = 1', 'the same', used),
        Row('Fig 8', 'Case II mass ratios', 'n = 1; mu = 0.05; mu = 0.25', 'the same', used),
        Row('Figs 10-13', 'Case III design point', 'mu = 0.05, eta = 10', 'the same', used),
        Row('Figs 12, 13', 'force and payload damping', 'F1 = 0.002, d1 = 0.05',
            'f1 = 0.002 (fraction of the suspended weight), d1 = 0.05 (units of Omega1)', used),
        Row('Figs 12, 13', 'descent lengths and absorber damping',
            'eta = 10, 15, 20; d2 = 0.04 (Fig 13b)', 'the same', used),
        Row('Fig 7a', 'transients of the forward sweep', '"around eta = 0.9 and eta = 1.1"',
            'Fig 7 is not drawn here', 'not reproduced', 'not in the list of reproduced '
            'figures; the sweep artefacts of the paper are not a property of the crane'),
        Row('Figs 4-8', 'forcing amplitude lam', 'not stated', 'assumed per figure (see the '
            'parameters of each)', 'not reproduced', 'erratum 10: the curves are reproducible '
            'in shape, not in value'),
    ]
    return sec


# --------------------------------------------------------------------------------------------
# Figure 3: Case I, linear, Eq 14


def fig03(settings, figures):
    sec = Section('fig03')
    points = settings.map_points * 2
    eta = np.linspace(0.1, 5.0, points)
    mu = np.linspace(0.05, 0.95, points)
    e, m = np.meshgrid(eta, mu)
    panels, worst, worse = [], 0.0, {}
    for n in (0.5, 0.9, 1.1, 1.5):
        res = maps.steady_map('1', ('eta', eta), ('mu', mu), {'n': n, 'lam': 1.0},
                              method='linear', baseline=True)
        eq14 = np.abs((1 + e) * (1 + e - e * (1 - m) * n ** 2)
                      / (n ** 4 * e * (1 - m) + (1 + e) ** 2 * (1 - n ** 2)))
        finite = np.isfinite(eq14) & np.isfinite(res.linear_payload) & (eq14 < 1e6)
        worst = max(worst, float(np.max(np.abs(res.linear_payload[finite] / eq14[finite] - 1))))
        base = float(np.nanmedian(res.baseline))
        worse[n] = float(np.mean(res.linear_payload > base * (1 + 1e-9)))
        panels.append({'title': f'n = {n}: |B1 Omega^2 / lam| (Eq 14)', 'x': eta, 'y': mu,
                       'z': res.linear_payload, 'log': True, 'zmin': 0.05, 'zmax': 50.0,
                       'xlabel': 'eta = L1 / L2', 'ylabel': 'mu = M2 / (M1 + M2)',
                       'zlabel': 'payload amplitude / lam',
                       'contours': [(res.linear_payload, [base], 'w')]})
    path = figures / 'paper_fig03.png'
    from crane_absorber.plotting import report as report_plots
    report_plots.map_figure(panels, path, title='Fig 3 analogue: Case I, linear (white: the '
                            'payload alone)')
    sec.figures.append(path)
    # Eq 15 at n = 1.
    crane, force = model.case1_from_groups(0.5, 1.0, lam=1.0, n=1.0)
    ours15 = float(abs(linear.linearize_crane(crane).payload_frf(force.frequency)[0])
                   * force.amplitude)
    eq15 = (1 + 1.0 * 0.5) * (1 + 1.0) / (1.0 * (1 - 0.5))
    sec.rows += [
        Row('Fig 3 / Eq 14', 'undamped Case I payload amplitude |B1 Omega^2/lam| over the '
            '(eta, mu) grid', 'Eq 14', f'max relative difference {worst:.1e} against our '
            'linearised Lagrangian model', _verdict(worst < 1e-6),
            'Eq 14 is right (its denominator is (Omega^2 eta - ... ), ours from the Jacobians)'),
        Row('Eq 15', 'payload amplitude at n = 1, mu = 0.5, eta = 1',
            f'(1 + eta mu)(1 + eta) / (eta (1 - mu)) = {_fmt(eq15)}', _fmt(ours15),
            _verdict(_close(ours15, eq15, 1e-6)), 'the undamped linear model at resonance'),
        Row('Fig 3 text', 'below resonance no (eta, mu) is worse than the payload alone; '
            'above it some are', 'qualitative',
            'grid fraction worse than the payload alone: '
            + ', '.join(f'n = {n}: {100 * f:.0f} %' for n, f in worse.items()),
            _verdict(worse[0.5] == 0 and worse[0.9] == 0 and (worse[1.1] > 0 or
                                                                worse[1.5] > 0)),
            'undamped linear maps over our (eta, mu) ranges'),
    ]
    sec.data.update(eq14_max_relative_difference=worst, eq15=ours15, worse_fraction=worse)
    sec.text['params'] = ('stated: Omega^2 = 1 (we use L = 20 m; the ratio is what is '
                          'plotted), undamped; assumed: the four n values (0.5, 0.9, 1.1, '
                          '1.5) and the axes ranges, which the paper does not give.')
    return sec


# --------------------------------------------------------------------------------------------
# Figure 4: Case I, nonlinear frequency response


CASE1_LAM = 0.005


def fig04(settings, figures):
    sec = Section('fig04')
    n = _sweep_grid(settings)
    specs = [(0.95, 1.0), (0.95, 3.0), (0.95, 10.0), (0.5, 1.0)]
    pairs = [_case1(mu, eta, CASE1_LAM) for mu, eta in specs]
    base = (pairs[0][0].baseline(), pairs[0][1])
    labels = [f'mu = {mu}, eta = {eta:g}' for mu, eta in specs] + ['payload alone']
    res = _sweep_each(pairs + [base], n, settings, labels)
    colors = ['tab:blue', 'tab:orange', 'tab:green', 'tab:red']
    left = [c for i in range(3) for c in _frc_curves(res, i, labels[i], colors[i])]
    left += _frc_curves(res, 4, 'payload alone', 'k', '--')
    right = _frc_curves(res, 3, labels[3], colors[3]) + _frc_curves(res, 4, 'payload alone',
                                                                    'k', '--')
    panels = [{'title': 'mu = 0.95 (absorber 5 % of the mass)', 'curves': left,
               'xlabel': 'n = omega / Omega', 'ylabel': 'payload amplitude, deg'},
              {'title': 'mu = 0.5, eta = 1 (absorber as heavy as the payload)',
               'curves': right, 'xlabel': 'n = omega / Omega',
               'ylabel': 'payload amplitude, deg'}]
    from crane_absorber.plotting import report as report_plots
    path = report_plots.line_figure(panels, figures / 'paper_fig04.png',
                                    title='Fig 4 analogue: Case I, nonlinear up sweeps '
                                    '(dots: linear)')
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
            _verdict(heavy_ok), 'shape only: lam is not stated (erratum 10)'),
        Row('Fig 4 right', 'mu = 0.5, eta = 1: resonance shift and reduction',
            '"significant frequency shift and an amplitude reduction"',
            f'peak at n = {shifts[3]:.3f} (payload alone {shifts[4]:.3f}), reduction '
            f'x{reductions[3]:.2f}',
            _verdict(reductions[3] > 1.1 and abs(shifts[3] - shifts[4]) > 0.05),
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
# Figure 5: Case I maps


def fig05(settings, figures):
    sec = Section('fig05')
    p = settings.map_points
    eta = np.linspace(0.2, 5.0, p)
    mu = np.linspace(0.05, 0.95, p)
    n = np.linspace(0.5, 1.6, p)
    common = {'lam': CASE1_LAM, 'd1': _case1_d1}
    top = _map('1', ('eta', eta), ('mu', mu), dict(common, n=1.0), settings)
    mid = _map('1', ('eta', eta), ('n', n), dict(common, mu=0.75), settings)
    low = _map('1', ('eta', eta), ('n', n), dict(common, mu=0.95), settings)
    panels = []
    for res, tag in ((top, 'n = 1'), (mid, 'mu = 0.75'), (low, 'mu = 0.95')):
        panels.append(_map_panel(res, 'absorber', f'absorber, {tag}'))
        panels.append(_map_panel(res, 'payload', f'payload, {tag}'))
    from crane_absorber.plotting import report as report_plots
    path = report_plots.map_figure(panels, figures / 'paper_fig05.png', ncols=2,
                                   title='Fig 5 analogue: Case I, nonlinear steady amplitudes')
    sec.figures.append(path)
    row = int(np.argmin(np.abs(mu - 0.95)))
    eta_star = float(eta[int(np.nanargmax(_amp(top, 'absorber')[row]))])
    payload = _amp(top, 'payload')
    # "High" against the payload alone: at the smallest eta the absorber helps for no mu.
    low_eta_high = bool(np.all(payload[:, 0] >= 0.8 * top.baseline[:, 0]))
    edge = eta_star >= eta[-1] - 1e-12
    sec.rows += [
        Row('Fig 5a', 'eta of the largest absorber amplitude at high mu (0.95), n = 1',
            '"eta around 3.5"', _fmt(eta_star, 3) + (' (the edge of our grid: the absorber '
                                                      'swing grows with eta)' if edge else ''),
            _verdict(_close(eta_star, 3.5, 0.25)),
            'read from a colour map, with lam and the damping unstated (erratum 10)'),
        Row('Fig 5b', 'payload amplitude high at low eta for any mu (n = 1)', 'qualitative',
            f'payload at eta = {eta[0]:g} at least 0.8 x the payload alone for every mu: '
            + ('yes' if low_eta_high else 'no'), _verdict(low_eta_high),
            'shape only: the Case I damping and lam are not stated (errata 2, 10)'),
    ]
    sec.data.update(eta_of_absorber_peak=eta_star, settled=[int(np.sum(r.settled)) for r in
                                                            (top, mid, low)])
    sec.text['params'] = (f'stated: n = 1 (top), mu = 0.75 and 0.95 (middle, bottom); '
                          f'assumed: lam = {CASE1_LAM}, the suspension damper of Fig 4, the '
                          'axes ranges.')
    return sec


# --------------------------------------------------------------------------------------------
# Figure 6: Case II, nonlinear frequency response


CASE2_F1 = 0.002
CASE2_D1 = 0.05


def _case2(mu, eta, d2, n=1.0):
    return maps.groups_builder('2')(mu=mu, eta=eta, f1=CASE2_F1, n=n, d1=CASE2_D1, d2=d2)


def fig06(settings, figures):
    sec = Section('fig06')
    n = _sweep_grid(settings)
    etas = (0.5, 0.8, 1.0, 1.25, 2.0)
    d2s = (0.02, 0.05, 0.1, 0.2, 0.4)
    pairs = [_case2(0.05, e, 0.1) for e in etas] + [_case2(0.05, 1.0, d) for d in d2s]
    base = (pairs[0][0].baseline(), pairs[0][1])
    labels = ([f'eta = {e:g}' for e in etas] + [f'd2 = {d:g}' for d in d2s]
              + ['payload alone'])
    res = _sweep(pairs + [base], n, settings, labels)
    colors = ['tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple']
    b = len(pairs)
    left = [c for i in range(5) for c in _frc_curves(res, i, labels[i], colors[i])]
    right = [c for i in range(5) for c in _frc_curves(res, 5 + i, labels[5 + i], colors[i])]
    for curves in (left, right):
        curves += _frc_curves(res, b, 'payload alone', 'k', '--')
    panels = [{'title': 'mu = 0.05, d2 = 0.1', 'curves': left, 'xlabel': 'n = omega / Omega',
               'ylabel': 'payload amplitude, deg'},
              {'title': 'mu = 0.05, eta = 1', 'curves': right, 'xlabel': 'n = omega / Omega',
               'ylabel': 'payload amplitude, deg'}]
    from crane_absorber.plotting import report as report_plots
    path = report_plots.line_figure(panels, figures / 'paper_fig06.png',
                                    title='Fig 6 analogue: Case II, nonlinear up sweeps '
                                    '(dots: linear)')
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
            f'(x{max(red[:5]):.2f})', _verdict(red[2] > 1.5 and best_eta == 1.0),
            'shape only: lam not stated (erratum 10)'),
        Row('Fig 6 right', 'mu = 0.05, eta = 1: higher d2 lowers the payload peak',
            '"the higher damping ratio can improve the response"',
            'peaks ' + ', '.join(f'd2 = {d:g}: {p * DEG:.2f} deg' for d, p in zip(d2s,
                                                                                d2_peaks))
            + f'; lowest at d2 = {best_d2:g}', _verdict(d2_peaks[2] < d2_peaks[0]),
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
    sec = Section('fig07')
    omega = math.sqrt(model.GRAVITY / 20.0)
    found = []
    for w in (0.628, 0.691):
        crane, _ = _case2(0.05, 1.0, 0.1)
        tuned = tuning.numerical_optimum(crane, w)
        found.append((w, w / omega, tuned.groups['eta']))
    reductions = {}
    for mu in (0.01, 0.03, 0.05, 0.1):
        crane, _ = _case2(mu, 1.0, 0.1)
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
            _verdict(reductions[0.03] > 1.5 and reductions[0.01] < reductions[0.03]),
            '"reasonable" read as a peak reduction above x1.5; d1 is not stated'),
    ]
    sec.data.update(fig7_eta=found, fig7c_reduction=reductions)
    return sec


# --------------------------------------------------------------------------------------------
# Figure 8: Case II maps


def fig08(settings, figures):
    sec = Section('fig08')
    p = settings.map_points
    eta = np.linspace(0.3, 2.5, p)
    mu = np.linspace(0.01, 0.3, p)
    n = np.linspace(0.5, 1.6, p)
    common = {'f1': CASE2_F1, 'd1': CASE2_D1, 'd2': 0.1}
    top = _map('2', ('eta', eta), ('mu', mu), dict(common, n=1.0), settings)
    mid = _map('2', ('eta', eta), ('n', n), dict(common, mu=0.05), settings)
    low = _map('2', ('eta', eta), ('n', n), dict(common, mu=0.25), settings)
    panels = []
    for res, tag in ((top, 'n = 1'), (mid, 'mu = 0.05'), (low, 'mu = 0.25')):
        panels.append(_map_panel(res, 'absorber', f'absorber, {tag}'))
        panels.append(_map_panel(res, 'payload', f'payload, {tag}'))
    from crane_absorber.plotting import report as report_plots
    path = report_plots.map_figure(panels, figures / 'paper_fig08.png', ncols=2,
                                   title='Fig 8 analogue: Case II, nonlinear steady amplitudes')
    sec.figures.append(path)
    argmin_eta = eta[np.nanargmin(_amp(top, 'payload'), axis=1)]
    exact = []
    for m in (mu[0], mu[-1]):
        crane, force = _case2(float(m), 1.0, 0.1)
        exact.append(tuning.numerical_optimum(crane, force.frequency).groups['eta'])
    base = top.baseline
    strip = _amp(top, 'payload') < 0.5 * base
    de = eta[1] - eta[0]
    widths = strip.sum(axis=1) * de
    i, j = np.unravel_index(np.nanargmax(_amp(top, 'absorber')), top.shape)
    eta_peak, mu_peak = float(eta[j]), float(mu[i])
    # eta-n plane (mu = 0.05): at each n, the eta of least payload swing; linear: eta = n^2.
    best_eta = eta[np.nanargmin(_amp(mid, 'payload'), axis=1)]
    inside = (n ** 2 >= eta[0]) & (n ** 2 <= eta[-1])
    dev = float(np.max(np.abs(best_eta[inside] - n[inside] ** 2))) if inside.any() else \
        math.nan
    sec.rows += [
        Row('Fig 8a/b', 'eta of least payload swing at n = 1, over mu', '"around eta = 1" '
            '(a blue strip)', f'grid: {argmin_eta.min():.3f} ... {_finite_max(argmin_eta):.3f} '
            f'(spacing {de:.3f}); linear optimum: {exact[0]:.4f} at mu = {mu[0]:g}, '
            f'{exact[1]:.4f} at mu = {mu[-1]:g}',
            _verdict(np.all(np.abs(argmin_eta - 1) <= 0.2 + de)),
            'the undamped antiresonance is exactly eta = n^2 (Eq 17); damping moves it a little'),
        Row('Fig 8a/b', 'the strip narrows at low mu', 'qualitative',
            f'width of payload < half the payload alone: {widths[0]:.2f} at mu = {mu[0]:g}, '
            f'{widths[-1]:.2f} at mu = {mu[-1]:g}', _verdict(widths[0] < widths[-1]),
            'the strip read as the payload below half the payload alone'),
        Row('Fig 8a', 'largest absorber swing', '"at low values of mu and eta around 1.5"',
            f'eta = {eta_peak:.2f}, mu = {mu_peak:.3f}',
            _verdict(mu_peak <= mu[0] + 2 * (mu[1] - mu[0]) and _close(eta_peak, 1.5, 0.15)),
            'low mu: yes; eta: ours peaks near the tuned eta, with f1 and d1 assumed (lam and '
            'd1 unstated, erratum 10). With lam held instead of f1 the force would vanish '
            'with mu and so would this peak'),
        Row('Fig 8c/d', 'the strip of least payload swing in the eta-n plane (mu = 0.05)',
            '"looking like a straight line"',
            f'eta of least swing at each n = n^2 within {dev:.3f} (grid spacing {de:.3f})',
            _verdict(dev <= 2 * de + 0.02),
            'the linear antiresonance n^2 = eta: nearly straight over the plotted range'),
    ]
    sec.data.update(argmin_eta=argmin_eta.tolist(), strip_width=widths.tolist(),
                    absorber_peak=(eta_peak, mu_peak))
    sec.text['params'] = (f'stated: n = 1 (top), mu = 0.05 and 0.25, d2 = 0.1 (Fig 7); '
                          f'assumed: f1 = {CASE2_F1}, d1 = {CASE2_D1}, the axes ranges.')
    return sec


def _finite_max(values):
    """Largest finite value (NaN if none)."""
    values = np.asarray(values, dtype=float)
    return float(np.nanmax(values)) if np.any(np.isfinite(values)) else math.nan


# --------------------------------------------------------------------------------------------
# Figure 10: Eq 27 and eta_lim


def fig10(settings, figures):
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
    from crane_absorber.plotting import report as report_plots
    path = report_plots.line_figure(panels, figures / 'paper_fig10.png',
                                    title="Fig 10 analogue: the paper's rule and the corrected "
                                    'one')
    sec.figures.append(path)
    g_paper = tuning.gamma_roots('paper', 0.05, 10.0)[0]
    spread = [tuning.gamma_roots('paper', m, 10.0)[0] for m in (0.01, 0.1)]
    lim0 = 2.0 * (1.0 + math.sqrt(3.0))
    sec.rows += [
        Row('Fig 10 left', 'gamma at eta = 10 (mu = 0.05)', '"around 1.3"', _fmt(g_paper, 5),
            _verdict(_close(g_paper, 1.3, 0.05)), 'Eq 27 (the paper rounds 1.3456)'),
        Row('Fig 10 left', 'gamma "almost independent of the mass ratio" (eta = 10)',
            'qualitative', f'mu = 0.01: {spread[0]:.4f}, mu = 0.1: {spread[1]:.4f}',
            _verdict(abs(spread[1] - spread[0]) < 0.1 * spread[0]),
            'criterion: less than 10 % change for a tenfold mu'),
        Row('Fig 10 right / text', 'eta_lim = 2 (1 + sqrt 3)/(1 + mu)^2 at mu -> 0',
            '"approximately eta > 5.5"', _fmt(tuning.eta_limit(1e-9), 4),
            _verdict(_close(tuning.eta_limit(1e-9), 5.5, 0.01)),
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


SECTION5 = tuning.PAPER_SECTION5


def _case3(gamma, eta, d2, n=1.0, mu=SECTION5['mu'], d1=SECTION5['d1'], f1=SECTION5['f1'],
           mode='absolute'):
    return model.case3_from_groups(mu, gamma, eta, f1=f1, n=n, d1=d1, d2=d2,
                                   damping_mode=mode)


def _numerical_gamma(eta, d2=1e-6):
    crane, _ = _case3(1.39, eta, d2)
    return tuning.numerical_optimum(crane, crane.groups()['omega'], hold='d2').groups['gamma']


def _eq24(mu, gamma, eta, d1, d2, n):
    b = eta * (gamma - 1) / (gamma ** 2 + 2)
    w = n
    det = ((1 - w ** 2 + 1j * w * d1) * (-w ** 2 + b + 1j * w * d2)
           - w ** 4 * mu * (gamma - 1) ** 2 / (gamma ** 2 + 2))
    return np.abs((-w ** 2 + b + 1j * w * d2) / det), np.abs(w ** 2 * b / det)


def fig11(settings, figures):
    sec = Section('fig11')
    eta, d1, mu, f1 = 10.0, SECTION5['d1'], SECTION5['mu'], SECTION5['f1']
    gammas = np.linspace(1.25, 1.55, settings.gamma_points)
    g_paper = tuning.paper_den_hartog(mu, eta).crane.absorber.gamma
    g_num = _numerical_gamma(eta)
    g_corr = tuning.corrected_den_hartog(mu, eta).crane.absorber.gamma
    hinf = tuning.hinf_optimum(tuning.corrected_den_hartog(mu, eta).crane)
    curves, optima, worst24 = [], {}, 0.0
    for d2, color in ((1e-4, 'tab:blue'), (0.01, 'tab:orange'), (0.04, 'tab:green'),
                      (0.08, 'tab:red')):
        amp = []
        for g in gammas:
            crane, force = _case3(g, eta, d2)
            amp.append(abs(linear.linearize_crane(crane).payload_frf(force.frequency)[0])
                       * force.amplitude)
        amp = np.array(amp)
        a24 = _eq24(mu, gammas, eta, d1, d2, 1.0)[0] * f1
        worst24 = max(worst24, float(np.max(np.abs(amp / a24 - 1))))
        optima[d2] = _numerical_gamma(eta, d2)
        curves.append({'x': gammas, 'y': amp * DEG, 'color': color, 'label': f'd2 = {d2:g}'})
    vlines = [(g_paper, f'Eq 27: {g_paper:.4f}', 'k'), (g_num, f'numerical: {g_num:.4f}',
                                                        'tab:blue')]
    n = _sweep_grid(settings, 0.75, 1.25, (0.85, 1.15))
    d2 = tuning.PAPER_D2
    pairs = [_case3(g_paper, eta, d2), _case3(g_num, eta, d2)]
    base = (pairs[0][0].baseline(), pairs[0][1])
    res = _sweep(pairs + [base], n, settings, ['Den Hartog (Eq 27)', 'numerical', 'alone'])
    right = (_frc_curves(res, 0, f'Eq 27, gamma = {g_paper:.4f}', 'tab:red', '--')
             + _frc_curves(res, 1, f'numerical, gamma = {g_num:.4f}', 'tab:blue')
             + _frc_curves(res, 2, 'payload alone', 'k', ':'))
    panels = [{'title': 'payload amplitude at omega = Omega1 (mu = 0.05, eta = 10)',
               'curves': curves, 'vlines': vlines, 'xlabel': 'gamma = h1 / h2',
               'ylabel': 'payload amplitude, deg', 'logy': True},
              {'title': f'frequency response, d2 = {d2:g}', 'curves': right,
               'xlabel': 'n = omega / Omega1', 'ylabel': 'payload amplitude, deg'}]
    from crane_absorber.plotting import report as report_plots
    path = report_plots.line_figure(panels, figures / 'paper_fig11.png',
                                    title='Fig 11 analogue: Case III tuning (right: nonlinear '
                                    'sweeps, dots linear)')
    sec.figures.append(path)
    perf = {}
    for label, g in (('paper', g_paper), ('numerical', g_num)):
        crane, force = _case3(g, eta, d2)
        p = tuning.performance(crane)
        at = abs(linear.linearize_crane(crane).payload_frf(force.frequency)[0]) * force.amplitude
        perf[label] = (p.payload_peak, at, p.baseline_peak)
    base_peak = perf['paper'][2]
    base_at = f1 / d1                    # payload alone at omega = Omega1
    gain_at = (base_at - perf['numerical'][1]) / (base_at - perf['paper'][1])
    gain_peak = (base_peak - perf['numerical'][0]) / (base_peak - perf['paper'][0])
    eps = tuning.case3_coupling(mu, g_corr, eta)[2]
    sec.rows += [
        Row('Fig 11 / Eqs 24-26', 'linear payload amplitude at omega = Omega1 over gamma',
            'Eqs 24-26', f'max relative difference {worst24:.1e} (Eq 24 with erratum 7)',
            _verdict(worst24 < 1e-6), 'Eq 24 with the phase convention fixed (erratum 7)'),
        Row('Fig 11 / Eq 27', 'Den Hartog gamma (mu = 0.05, eta = 10)', '1.3456',
            _fmt(g_paper, 6), _verdict(_close(g_paper, 1.3456, 1e-4)),
            'Eq 27, i.e. the rule with the raw mu (wrong, see below)'),
        Row('Fig 11a', 'numerically optimal gamma at omega = Omega1', '1.3944',
            f'{g_num:.6f} (d2 -> 0; 5 - sqrt 13 = {5 - math.sqrt(13):.6f}); d2 = 0.01, 0.04, '
            f'0.08: ' + ', '.join(f'{optima[d]:.4f}' for d in (0.01, 0.04, 0.08)),
            _verdict(_close(g_num, 1.3944, 1e-4)),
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
            _verdict(gain_at > 2 and gain_peak > 2),
            'reading "reduction" as the decrease below the payload alone; as a ratio of '
            f'peaks it is only x{perf["paper"][0] / perf["numerical"][0]:.2f}'),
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
# Figure 12: surfaces over omega and d2


def fig12(settings, figures):
    sec = Section('fig12')
    pn, pd = settings.surface_points
    n = np.linspace(0.8, 1.2, pn)
    d2 = np.geomspace(0.005, 0.2, pd)
    linear_panels, nonlinear_panels, critical, diffs, strokes = [], [], {}, {}, {}
    for eta in (10.0, 15.0, 20.0):
        gamma = _numerical_gamma(eta)
        fixed = {'mu': SECTION5['mu'], 'gamma': gamma, 'eta': eta, 'd1': SECTION5['d1'],
                 'f1': SECTION5['f1']}
        res = _map('3', ('n', n), ('d2', d2), fixed, settings)
        common = {'x': n, 'y': np.log10(d2), 'xlabel': 'n = omega / Omega1',
                  'ylabel': 'log10 d2', 'zlabel': 'A1, deg'}
        linear_panels.append(dict(common, title=f'linear: eta = {eta:g}, gamma = {gamma:.4f}',
                                  z=res.linear_payload * DEG))
        crane, _ = _case3(gamma, eta, 0.04)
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
    from crane_absorber.plotting import report as report_plots
    path = report_plots.surface_figure(linear_panels + nonlinear_panels,
                                       figures / 'paper_fig12.png',
                                       title='Fig 12 analogue: payload amplitude A1 (deg), '
                                       'f1 = 0.002, mu = 0.05, d1 = 0.05')
    sec.figures.append(path)
    values = [critical[e] for e in (10.0, 15.0, 20.0)]
    sec.rows += [
        Row('Fig 12', 'the critical d2 (two peaks -> one) falls as eta grows', 'qualitative',
            ', '.join(f'eta = {e:g}: {c:.4f}' for e, c in critical.items()),
            _verdict(values[0] > values[1] > values[2]),
            'critical: where the two linear payload peaks merge (tuning.critical_damping)'),
        Row('Fig 12', 'nonlinear against linear payload amplitude (f1 = 0.002)', '-',
            'largest |nonlinear - linear| over the surface, in units of its linear maximum: '
            + ', '.join(f'eta = {e:g}: {100 * d:.0f} %' for e, d in diffs.items())
            + '; largest absorber swing: ' + ', '.join(
                f'{v[0]:.0f} deg' + (f' (over the top at {v[1]} of {v[2]} points)' if v[1]
                                     else '') for v in strokes.values()), 'new',
            'at light absorber damping the absorber swings tens of degrees at this force: '
            'the tuned absorber is nonlinear (softening) where the linear surface has its '
            'notch'),
    ]
    sec.data.update(critical_d2=critical, nonlinear_difference=diffs)
    sec.text['params'] = ('stated: optimal gamma, F1 = 0.002, mu = 0.05, d1 = 0.05, eta = 10, '
                          '15, 20; assumed: "optimal gamma" is the numerical tuning of Fig 11 '
                          '(b = 1) at each eta, the n and d2 ranges.')
    return sec


# --------------------------------------------------------------------------------------------
# Figure 13: frequency responses over d2 and over the descent


def fig13(settings, figures):
    sec = Section('fig13')
    eta0 = 10.0
    g0 = _numerical_gamma(eta0)
    n = _sweep_grid(settings, 0.75, 1.25, (0.85, 1.15))
    d2s = (0.01, 0.02, 0.04, 0.08, 0.16)
    pairs = [_case3(g0, eta0, d) for d in d2s]
    base = (pairs[0][0].baseline(), pairs[0][1])
    res_a = _sweep(pairs + [base], n, settings, [f'd2 = {d:g}' for d in d2s] + ['alone'])
    colors = ['tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple']
    left = [c for i in range(5) for c in _frc_curves(res_a, i, f'd2 = {d2s[i]:g}', colors[i])]
    left += _frc_curves(res_a, 5, 'payload alone', 'k', ':')
    etas = (10.0, 12.5, 15.0, 17.5, 20.0)
    retuned = [_case3(_numerical_gamma(e), e, 0.04) for e in etas]
    frozen = [_case3(g0, e, 0.04) for e in etas]
    res_b = _sweep(retuned + frozen + [base], n, settings,
                   [f'eta {e:g} retuned' for e in etas] + [f'eta {e:g} frozen' for e in etas]
                   + ['alone'])
    right = []
    for i, e in enumerate(etas):
        right += _frc_curves(res_b, i, f'eta = {e:g}', colors[i])
        right += _frc_curves(res_b, 5 + i, None, colors[i], '--', linear_too=False)
    right += _frc_curves(res_b, 10, 'payload alone', 'k', ':')
    panels = [{'title': f'eta = 10, gamma = {g0:.4f}', 'curves': left,
               'xlabel': 'n = omega / Omega1', 'ylabel': 'payload amplitude, deg'},
              {'title': 'd2 = 0.04, gamma retuned (solid) / frozen at eta = 10 (dashed)',
               'curves': right, 'xlabel': 'n = omega / Omega1',
               'ylabel': 'payload amplitude, deg'}]
    from crane_absorber.plotting import report as report_plots
    path = report_plots.line_figure(panels, figures / 'paper_fig13.png',
                                    title='Fig 13 analogue: nonlinear sweeps (dots: linear)')
    sec.figures.append(path)
    # Numbers.
    crit = tuning.critical_damping(_case3(g0, eta0, 0.04)[0]).groups['d2']
    i08 = d2s.index(0.08)
    peak08 = float(np.nanmax(res_a.up_payload[i08])) * DEG
    i04 = d2s.index(0.04)
    absorber04 = float(np.nanmax(res_a.up_absorber[i04])) * DEG
    linear04 = float(np.nanmax(res_a.linear_payload[i04])) * DEG
    sweep04 = float(np.nanmax(res_a.up_payload[i04])) * DEG
    base_peak = float(np.nanmax(res_a.up_payload[5])) * DEG
    base_linear = SECTION5['f1'] / SECTION5['d1'] * DEG
    d1_for_11 = SECTION5['f1'] / (11.0 / DEG)
    red_b = [base_peak / (float(np.nanmax(res_b.up_payload[i])) * DEG) for i in range(5)]
    red_f = [base_peak / (float(np.nanmax(res_b.up_payload[5 + i])) * DEG) for i in range(5)]
    sec.rows += [
        Row('Fig 13a', 'critical absorber damping (eta = 10, flattest response)', 'd2 = 0.08',
            f'{crit:.4f} (two peaks -> one, linear, at gamma = {g0:.4f})',
            _verdict(_close(crit, 0.08, 0.12)), 'the paper reads it from a plot'),
        Row('Fig 13a', 'largest payload amplitude with the absorber, d2 = 0.08',
            '"around 2 degrees"', f'{peak08:.2f} deg (nonlinear sweep)',
            _verdict(1.5 <= peak08 <= 2.5),
            '"around 2" read as 1.5-2.5 deg; nonlinear sweep at the stated force and damping'),
        Row('Fig 13a / erratum 9', 'the payload alone under the same force',
            '"more than 11 degrees"', f'{base_peak:.2f} deg nonlinear, f1/(Omega1 d1) = '
            f'{base_linear:.2f} deg linear', _verdict(base_peak > 11.0),
            f'erratum 9: with d1 = 0.05 the peak is f1/d1; 11 deg would need d1 = '
            f'{d1_for_11:.4f}'),
        Row('Fig 13b', 'd2 = 0.04, eta = 10-20: peak "multiple times lower" than the '
            'payload alone', '"multiple times lower"', 'reduction, gamma retuned: '
            + ', '.join(f'{r:.2f}' for r in red_b) + '; gamma frozen at eta = 10: '
            + ', '.join(f'{r:.2f}' for r in red_f), _verdict(min(red_b) >= 2.0),
            'erratum 9: with eps ~ 0.002 the best reduction is about x1.5; a frozen gamma '
            'detunes and gives almost none'),
    ]
    sec.rows.append(Row('Fig 13a (ours)', 'absorber swing and nonlinearity at d2 = 0.04',
                        '-', f'absorber peak {absorber04:.1f} deg; payload peak '
                        f'{sweep04:.2f} deg nonlinear against {linear04:.2f} deg linear',
                        'new', 'the absorber works at tens of degrees at f1 = 0.002: its '
                        'softening detunes it and moves the payload peaks'))
    sec.data.update(critical_d2=crit, peak_d2_008_deg=peak08, baseline_peak_deg=base_peak,
                    reduction_retuned=red_b, reduction_frozen=red_f)
    if settings.descent:
        crane, force = _case3(g0, eta0, 0.04)
        run = descent.descent(crane, force, 20.0, 40.0, mode='den_hartog')
        curves = [{'x': run.t, 'y': run.payload_envelope[i] * DEG, 'label': name,
                   'color': c} for i, (name, c) in enumerate(zip(descent.VARIANTS,
                                                                 ('k', 'tab:red', 'tab:blue')))]
        length = [{'x': run.t, 'y': run.cable_length, 'label': 'cable length', 'color': 'k'}]
        panels = [{'title': 'payload swing envelope, resonant side force f1 = 0.002',
                   'curves': curves, 'xlabel': 't, s', 'ylabel': 'deg'},
                  {'title': 'hoist: 20 m -> 40 m (eta 10 -> 20, h2 = 2 m)', 'curves': length,
                   'xlabel': 't, s', 'ylabel': 'm'}]
        path = report_plots.line_figure(panels, figures / 'paper_fig13c_descent.png',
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
                            'masses moving at 0.05 m/s)'))
    sec.text['params'] = ('stated: F1 = 0.002, mu = 0.05, d1 = 0.05; eta = 10 with varying d2 '
                          '(a), d2 = 0.04 with eta from 10 to 20 (b); assumed: gamma = the '
                          'numerical tuning at each eta (solid) or frozen at eta = 10 (dashed), '
                          'the d2 values.')
    return sec


# --------------------------------------------------------------------------------------------
# Beyond: relative against absolute damping


def conventions(settings, figures):
    sec = Section('conventions')
    cases = {'Case III (mu 0.05, eta 10)': tuning.corrected_den_hartog(0.05, 10.0).crane,
             'Case II (mu 0.05, eta 1)': _case2(0.05, 1.0, 0.1)[0]}
    panels, table = [], []
    d2 = np.geomspace(0.005, 1.0, 12 if settings.quick else 40)
    for name, crane in cases.items():
        comp = design.damping_conventions(crane, d2_values=d2)
        curves = []
        for mode, color in (('absolute', 'tab:blue'), ('relative', 'tab:red')):
            r = comp.results[mode]
            curves.append({'x': r.d2, 'y': r.payload_peak * DEG, 'color': color,
                           'label': f'{mode}: payload'})
            curves.append({'x': r.d2, 'y': r.stroke_peak * DEG / 10.0, 'color': color,
                           'style': '--', 'label': f'{mode}: stroke / 10'})
            opt, dh = r.optimal, r.den_hartog
            table.append({'case': name, 'mode': mode,
                          'dh_peak_deg': dh.performance.payload_peak * DEG,
                          'dh_d2': dh.groups['d2'],
                          'opt_geometry': opt.groups.get('gamma', opt.groups.get('eta')),
                          'opt_d2': opt.groups['d2'],
                          'opt_peak_deg': opt.performance.payload_peak * DEG,
                          'opt_stroke_deg': opt.performance.relative_peak * DEG,
                          'critical_d2': r.critical_d2,
                          'gust_rms_deg': r.rms_optimal.payload_rms * DEG,
                          'baseline_peak_deg': comp.baseline_peak * DEG,
                          'baseline_rms_deg': comp.baseline_rms * DEG})
        panels.append({'title': name, 'curves': curves, 'logx': True,
                       'xlabel': 'd2 = c2/(J Omega)', 'ylabel': 'band peak, deg (f1 = 0.002)',
                       'hlines': [(comp.baseline_peak * DEG, 'payload alone', 'k')]})
    from crane_absorber.plotting import report as report_plots
    path = report_plots.line_figure(panels, figures / 'beyond_damping_conventions.png',
                                    title='Absolute (paper) against relative (hub bearing) '
                                    'absorber damping, Den Hartog geometry')
    sec.figures.append(path)
    sec.data['table'] = table
    return sec


# --------------------------------------------------------------------------------------------
# Beyond: broadband excitation


def realistic_crane():
    """
    The live node's default crane (5000 kg payload, 20 m, tri-pendulum 3 x 300 kg, h2 = 2 m,
    relative damping), H-infinity tuned, with the payload alone damped at zeta = 0.025."""
    payload = model.Payload(5000.0, 20.0, design.payload_damping(5000.0, 20.0, 0.025))
    crane = model.Crane(payload, model.TriPendulum(300.0, 2.79, 2.0, 180.0, 'relative'))
    return tuning.hinf_optimum(crane).crane


def broadband_section(settings, figures):
    sec = Section('broadband')
    crane = realistic_crane()
    cranes = [crane.baseline(), crane]
    names = ['payload alone', 'tri-pendulum (H-inf)']
    gust = broadband.DavenportGust(15.0, 10.0)
    sea = broadband.JonswapSea(2.0, 8.0, motion_gain=0.1)
    results, psd_panels = {}, []
    from crane_absorber.plotting import report as report_plots
    for label, spectrum in (('gust', gust), ('sea', sea)):
        band = broadband.default_band(crane)
        begin = time.perf_counter()
        mc = broadband.monte_carlo(cranes, spectrum, duration=settings.mc_duration,
                                   count=settings.mc_count, seed=20210556,
                                   amplitudes='rayleigh', band=band, keep_history=1)
        mc_seconds = time.perf_counter() - begin
        lin = [broadband.spectral_response(c, spectrum, band) for c in cranes]
        rows = []
        for i, name in enumerate(names):
            for output in (('payload',) if i == 0 else broadband.OUTPUTS):
                pred = lin[i].rms(output)
                got = float(mc.rms(output)[i])
                err = float(mc.rms_error(output)[i])
                rows.append({'crane': name, 'output': output, 'linear_deg': pred * DEG,
                             'mc_deg': got * DEG, 'mc_error_deg': err * DEG,
                             'z': (got - pred) / err if err > 0 else math.nan})
        reduction_lin = lin[0].payload_rms / lin[1].payload_rms
        ratio = mc.payload_mean_square[0] / mc.payload_mean_square[1]
        reduction_mc = math.sqrt(float(np.mean(mc.payload_mean_square[0]))
                                 / float(np.mean(mc.payload_mean_square[1])))
        results[label] = {'spectrum': spectrum.describe(), 'band': band, 'rows': rows,
                          'reduction_linear': reduction_lin, 'reduction_mc': reduction_mc,
                          'reduction_spread': float(np.std(np.sqrt(ratio))),
                          'duration_s': mc.duration, 'count': mc.count, 'step_s': mc.step,
                          'seconds': mc_seconds}
        w = np.geomspace(band[0], band[1], 600)
        curves = []
        for c, name, color in zip(cranes, names, ('k', 'tab:blue')):
            lm = broadband.input_model(c, spectrum.input)
            h = broadband.receptances(lm, w)
            curves.append({'x': w, 'y': np.abs(h[0]) ** 2 * spectrum.density(w) * DEG ** 2,
                           'label': f'{name}: payload', 'color': color})
        lm = broadband.input_model(crane, spectrum.input)
        curves.append({'x': w, 'y': np.abs(broadband.receptances(lm, w)[2]) ** 2
                       * spectrum.density(w) * DEG ** 2, 'label': 'absorber stroke',
                       'color': 'tab:orange', 'style': '--'})
        title = ('Davenport gust, U10 = 15 m/s, Cd A = 10 m^2' if label == 'gust' else
                 'JONSWAP Hs = 2 m, Tp = 8 s, boom tip 0.1 m/m')
        top = max(float(np.nanmax(c['y'])) for c in curves)
        psd_panels.append({'title': title, 'curves': curves, 'logx': True, 'logy': True,
                           'xlabel': 'omega, rad/s', 'ylabel': 'response PSD, deg^2 s/rad',
                           'ylim': (top * 1e-7, top * 3.0)})
        t = mc.history_t
        keep = t <= min(t[-1], 600.0)
        psd_panels.append({'title': f'{label}: one realisation (Monte Carlo, nonlinear)',
                           'curves': [{'x': t[keep], 'y': mc.history[i, 0, 0][keep] * DEG,
                                       'label': n, 'color': col, 'width': 0.8}
                                      for i, (n, col) in enumerate(zip(names,
                                                                       ('k', 'tab:blue')))],
                           'xlabel': 't, s', 'ylabel': 'payload swing, deg'})
    path = report_plots.line_figure(psd_panels, figures / 'beyond_broadband.png',
                                    title='Broadband response: linear spectra and Monte Carlo')
    sec.figures.append(path)
    # Intensity sweep: where the linear prediction stops holding.
    scales = np.array(settings.mc_scales)
    ok_scales, ratio_p, ratio_s = [], [], []
    lin = broadband.spectral_response(crane, gust)
    mc = None
    for scale in scales:
        try:
            mc = broadband.monte_carlo(crane, gust, duration=settings.mc_duration / 2,
                                       count=max(2, settings.mc_count // 4), seed=7,
                                       scales=[scale], settle=0.0)
        except integrate.DivergenceError:
            break
        ok_scales.append(float(scale))
        ratio_p.append(float(mc.rms('payload')[0]) / (scale * lin.payload_rms))
        ratio_s.append(float(mc.rms('relative')[0]) / (scale * lin.relative_rms))
    panels = [{'title': 'Monte Carlo / linear RMS under a scaled gust (tri-pendulum)',
               'curves': [{'x': ok_scales, 'y': ratio_p, 'label': 'payload', 'marker': 'o',
                           'style': '-', 'color': 'tab:blue'},
                          {'x': ok_scales, 'y': ratio_s, 'label': 'absorber stroke',
                           'marker': 's', 'style': '-', 'color': 'tab:orange'}],
               'xlabel': 'gust intensity factor (force x factor)', 'ylabel': 'ratio',
               'logx': True, 'hlines': [(1.0, None, 'k')]}]
    path = report_plots.line_figure(panels, figures / 'beyond_broadband_intensity.png',
                                    ncols=1)
    sec.figures.append(path)
    sec.data.update(results=results, intensity={'scales': ok_scales, 'payload': ratio_p,
                                                'stroke': ratio_s,
                                                'linear_payload_deg': lin.payload_rms * DEG,
                                                'linear_stroke_deg': lin.relative_rms * DEG},
                    crane=_describe_crane(crane))
    return sec


def _describe_crane(crane):
    g = crane.groups()
    a = crane.absorber
    return {'payload_mass_kg': crane.payload.mass, 'cable_length_m': crane.payload.cable_length,
            'payload_damping_Nms': crane.payload.damping, 'arm_mass_kg': a.arm_mass,
            'h1_m': a.arm_length, 'h2_m': a.side_arm_length, 'c2_Nms': a.damping,
            'damping_mode': a.damping_mode, 'mu': g['mu'], 'gamma': g['gamma'],
            'eta': g['eta'], 'd2': g['d2']}


# --------------------------------------------------------------------------------------------
# Beyond: design chart


def design_section(settings, figures):
    sec = Section('design')
    lengths = np.geomspace(10.0, 60.0, settings.design_lengths)
    chart = design.design_chart(5000.0, lengths, settings.design_masses, settings.design_sizes)
    j = len(settings.design_sizes) // 2
    colors = ['tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple']
    curves_peak, curves_rms, curves_geom = [], [], []
    for i, mass in enumerate(chart.absorber_masses):
        p = chart.points[i][j]
        col = colors[i % len(colors)]
        for curve, style in ((p.retuned, '-'), (p.frozen, '--')):
            label = (f'{mass:g} kg retuned' if curve.strategy == 'retuned'
                     else f'{mass:g} kg frozen at {curve.design_length:.1f} m')
            curves_peak.append({'x': lengths, 'y': curve.peak_reduction, 'color': col,
                                'style': style, 'label': label})
            curves_rms.append({'x': lengths, 'y': curve.rms_reduction, 'color': col,
                               'style': style, 'label': label})
        curves_geom.append({'x': lengths, 'y': p.retuned.geometry, 'color': col,
                            'label': f'{mass:g} kg: h1 (h2 = {p.side_arm_length:.2f} m)'})
    size = chart.sizes[j]
    panels = [{'title': f'harmonic peak reduction, size h1 <= {size:g} m', 'curves': curves_peak,
               'xlabel': 'cable length, m', 'ylabel': 'payload alone / with absorber',
               'logx': True, 'minor_labels': True},
              {'title': 'gust RMS reduction (Davenport 15 m/s)', 'curves': curves_rms,
               'xlabel': 'cable length, m', 'ylabel': 'payload alone / with absorber',
               'logx': True, 'minor_labels': True},
              {'title': 'retuned arm length h1', 'curves': curves_geom,
               'xlabel': 'cable length, m', 'ylabel': 'h1, m', 'logx': True,
               'minor_labels': True}]
    worst_r = chart.worst('retuned', 'peak')
    worst_f = chart.worst('frozen', 'peak')
    from crane_absorber.plotting import report as report_plots
    path = report_plots.line_figure(panels, figures / 'beyond_design_chart.png', ncols=3,
                                    width=5.0, title='Design chart: 5 t payload, tri-pendulum, '
                                    'cable 10-60 m, payload damping ratio 2.5 %, relative '
                                    'damper')
    sec.figures.append(path)
    if worst_r.size > 1:
        panels = [{'title': f'{strategy}: worst peak reduction over 10-60 m',
                   'x': chart.sizes, 'y': chart.absorber_masses, 'z': w, 'log': False,
                   'xlabel': 'size h1 allowed, m', 'ylabel': 'absorber mass, kg',
                   'zlabel': 'reduction', 'levels': 12}
                  for strategy, w in (('retuned', worst_r), ('frozen', worst_f))]
        path = report_plots.map_figure(panels, figures / 'beyond_design_worst.png')
        sec.figures.append(path)
    sec.data.update(chart=chart.to_dict(), worst_retuned=worst_r.tolist(),
                    worst_frozen=worst_f.tolist(),
                    worst_retuned_rms=chart.worst('retuned', 'rms').tolist(),
                    worst_frozen_rms=chart.worst('frozen', 'rms').tolist())
    sec.data['chart_object'] = chart
    return sec


# --------------------------------------------------------------------------------------------
# Writing


BUILDERS = {'parameters': parameters, 'fig03': fig03, 'fig04': fig04, 'fig05': fig05,
            'fig06': fig06, 'fig07': fig07,
            'fig08': fig08, 'fig10': fig10, 'fig11': fig11, 'fig12': fig12, 'fig13': fig13,
            'conventions': conventions, 'broadband': broadband_section,
            'design': design_section}

FIGURE_TEXT = {
    'fig03': ('Fig 3 — Case I, linear maps (Eq 14)',
              'contour maps of the undamped payload amplitude |B1 Omega^2 / lam| (Eq 14) over '
              '(eta, mu) for several n: steep curves below resonance, a structure that '
              'changes past n = 1, where some (eta, mu) make the payload swing more than '
              'without the absorber.',
              'the same maps from our linearised Lagrangian model (maps.steady_map, linear), '
              'checked point by point against Eq 14; the white contour is the payload alone.'),
    'fig04': ('Fig 4 — Case I, nonlinear frequency response',
              'payload amplitude against the forcing frequency, nonlinear (Eq 16): for '
              'mu = 0.95 a minor resonance shift and almost no reduction whatever eta; for '
              'an absorber as heavy as the payload (eta = 1) a clear shift and reduction.',
              'up sweeps by quasi-static continuation of the full model (continuation.sweep; '
              'dotted: the down branch where it differs, dots: linear).'),
    'fig05': ('Fig 5 — Case I, nonlinear maps',
              'absorber and payload amplitudes over (eta, mu) at n = 1, and over (eta, n) for '
              'mu = 0.75 and 0.95.',
              'nonlinear steady amplitudes on the batch integrator (maps.steady_map).'),
    'fig06': ('Fig 6 — Case II, nonlinear frequency response',
              'payload amplitude without and with the absorber below it, mu = 0.05, d2 = 0.1, '
              'for several eta (left; eta = 1 best) and for several d2 at eta = 1 (right).',
              'up sweeps of the full model (continuation.sweep).'),
    'fig07': ('Fig 7 — numbers only',
              'Fig 7 (payload against eta and mu) is not in the list of reproduced figures; '
              'its numbers are in the table.', 'linear tunings at the stated frequencies.'),
    'fig08': ('Fig 8 — Case II, nonlinear maps',
              'absorber and payload amplitudes over (eta, mu) at n = 1 and over (eta, n) for '
              'mu = 0.05 and 0.25: a low-amplitude strip around eta = 1 that narrows at low '
              'mu, an absorber peak at low mu and eta about 1.5.',
              'nonlinear steady amplitudes on the batch integrator (maps.steady_map).'),
    'fig10': ('Fig 10 — the Den Hartog rule and eta_lim',
              'gamma(eta) from Eq 27 for three mu (left) and the (eta, mu) region where Eq 27 '
              'has real roots (right).',
              'Eq 27 (solid) and the corrected rule b = 1 - eps (dashed); both limits.'),
    'fig11': ('Fig 11 — numerical against Den Hartog tuning',
              'payload amplitude at omega = Omega1 against gamma (a), minimum at 1.3944 '
              'against Den Hartog 1.3456; frequency responses of both tunings (b).',
              'the linear amplitude at omega = Omega1 over gamma for several d2 (a, checked '
              'against Eqs 24-26); nonlinear sweeps of both tunings (b).'),
    'fig12': ('Fig 12 — payload amplitude over frequency and absorber damping',
              'surfaces A1(omega, d2) for eta = 10, 15, 20 at optimal gamma: two peaks at '
              'light damping, one at heavy, a flat response at the transition, which moves '
              'to smaller d2 as eta grows.',
              "linear (top row: the paper's smooth surfaces) and nonlinear (bottom row, "
              'batch integrator) steady amplitudes over (n, d2).'),
    'fig13': ('Fig 13 — frequency responses over d2 and over the descent',
              '(a) eta = 10 and varying d2, nearly flat at d2 = 0.08; (b) d2 = 0.04 and '
              'eta from 10 to 20.',
              'nonlinear sweeps; in (b) gamma retuned at each eta (solid) and frozen at its '
              'eta = 10 value (dashed); and a time-domain descent (descent.descent).'),
}


def _table(rows):
    lines = ['| where | quantity | paper | ours | verdict | why |', '|---|---|---|---|---|---|']
    for r in rows:
        cells = [r.where, r.quantity, r.paper, r.ours, f'**{r.verdict}**', r.why]
        lines.append('| ' + ' | '.join(str(c).replace('|', '\\|') for c in cells) + ' |')
    return '\n'.join(lines)


def _figure_verdict(sec):
    verdicts = [r.verdict for r in sec.rows if r.verdict in ('reproduced', 'differs')]
    if not verdicts:
        return 'new analysis'
    if all(v == 'reproduced' for v in verdicts):
        return 'reproduced'
    if all(v == 'differs' for v in verdicts):
        return 'differs (see the rows)'
    return 'partly reproduced (see the rows)'


def _timing_table(sections, total):
    lines = ['| section | seconds |', '|---|---|']
    lines += [f'| {s.name} | {s.seconds:.1f} |' for s in sections]
    lines.append(f'| **total** | **{total:.1f}** |')
    return '\n'.join(lines)


def write_paper_report(out, sections, total, settings):
    by = {s.name: s for s in sections}
    rows = [r for s in sections for r in s.rows]
    parts = [
        '# Reproduction of Yurchenko et al. (2021), "Nonlinear vibration mitigation of a '
        "crane's payload using pendulum absorber\"",
        '',
        '*Generated by `crane_absorber.reproduce`; do not edit by hand.*',
        '',
        f'Regenerate everything (figures, this file, `beyond_the_paper.md`, '
        f'`reproduction_numbers.json`) with one command:\n\n```bash\n{COMMAND}\n```\n',
        f'This run: {"QUICK (tiny grids, numbers coarse)" if settings.quick else "full"}, '
        f'{total:.0f} s in total on this machine (per section at the end).',
        '',
        'Every number below is computed by the package; the paper is used for its systems, '
        'parameters and claims. Where the paper omits a parameter we state the value we '
        'assumed. Verdicts: **reproduced** (within the stated tolerance or criterion), '
        '**differs** (with the reason: erratum, unstated parameter, ambiguous units), '
        '**new** (a number the paper does not give, from the corrected analysis), **used as '
        'stated** (a parameter the paper gives and we use), **not reproduced** (with why).',
        '',
        'Model: one planar two-body Lagrangian (physics notes), integrated by RK4; amplitudes '
        'are steady max |angle| of the payload (deg). Figures of Cases I and II use L = 20 m, '
        'Case III l1 = 20 m and m + 3M = 1000 kg; the groups are what matters.',
        '',
        '## Figures',
        '',
    ]
    for name in ('fig03', 'fig04', 'fig05', 'fig06', 'fig07', 'fig08', 'fig10', 'fig11',
                 'fig12', 'fig13'):
        if name not in by:
            continue
        sec = by[name]
        title, paper, ours = FIGURE_TEXT[name]
        parts += [f'### {title}', '', f'- **Paper:** {paper}', f'- **Ours:** {ours}']
        if sec.text.get('params'):
            parts.append(f'- **Parameters:** {sec.text["params"]}')
        parts += [f'- **Verdict:** {_figure_verdict(sec)}.', '']
        for path in sec.figures:
            parts.append(f'![{name}](figures/{Path(path).name})')
        parts += ['', _table(sec.rows), '']
    parts += ['## Every number the paper states, next to ours', '', _table(rows), '',
              '## Runtime', '', _timing_table(sections, total), '']
    path = Path(out) / 'paper_reproduction.md'
    path.write_text('\n'.join(parts))
    return path


def write_beyond_report(out, sections, total, settings):
    by = {s.name: s for s in sections}
    parts = ['# Beyond the paper', '', '*Generated by `crane_absorber.reproduce`; do not edit '
             'by hand.*', '', f'Regenerate with `{COMMAND}` ('
             f'{"QUICK run: coarse numbers" if settings.quick else "full run"}).', '']
    if 'conventions' in by:
        sec = by['conventions']
        parts += ['## Relative against absolute absorber damping', '',
                  'The paper damps the absorber on its *absolute* angle (R = c2 th2\'^2 / 2), '
                  'as if the damper were anchored to the ground. A real damper sits in the hub '
                  'bearing and acts on the angle between absorber and cage (R = c2 (th2\' - '
                  'th1\')^2 / 2). Both are in the model (`damping_mode`). For each we tune by '
                  'the corrected Den Hartog rule and by H-infinity (geometry and damping '
                  'jointly, band 0.5-1.5 Omega), find the critical damping, and sweep d2 at '
                  'the Den Hartog geometry (f1 = 0.002 of the weight, d1 = 0.05).', '',
                  '| case | damping | Den Hartog peak, deg (d2) | H-inf geometry | H-inf d2 | '
                  'H-inf peak, deg | H-inf stroke, deg | critical d2 | gust RMS at H-inf, '
                  'deg | payload alone: peak / gust RMS, deg |',
                  '|---|---|---|---|---|---|---|---|---|---|']
        for t in sec.data['table']:
            parts.append(f'| {t["case"]} | {t["mode"]} | {t["dh_peak_deg"]:.3f} '
                         f'({t["dh_d2"]:.4f}) | {t["opt_geometry"]:.4f} | {t["opt_d2"]:.4f} | '
                         f'{t["opt_peak_deg"]:.3f} | {t["opt_stroke_deg"]:.2f} | '
                         f'{_fmt(t["critical_d2"])} | {t["gust_rms_deg"]:.3f} | '
                         f'{t["baseline_peak_deg"]:.3f} / {t["baseline_rms_deg"]:.3f} |')
        tab = {(t['case'].split(' (')[0], t['mode']): t for t in sec.data['table']}
        c3 = (tab[('Case III', 'relative')]['opt_peak_deg']
              / tab[('Case III', 'absolute')]['opt_peak_deg'] - 1.0)
        c2 = (tab[('Case II', 'relative')]['dh_peak_deg']
              / tab[('Case II', 'absolute')]['dh_peak_deg'] - 1.0)
        c2o = (tab[('Case II', 'relative')]['opt_peak_deg']
               / tab[('Case II', 'absolute')]['opt_peak_deg'] - 1.0)
        parts += ['', f'For the tri-pendulum the two conventions agree within '
                  f'{100 * abs(c3):.1f} % at the H-infinity optimum: the absorber swings an '
                  'order of magnitude more than the cage, so th2\' - th1\' is nearly th2\'. '
                  'For the absorber below the payload (eps = mu = 0.05, comparable swings) '
                  f'they do not: Den Hartog\'s damping, exact for the absolute convention, '
                  f'gives a {100 * c2:+.0f} % peak with the relative damper, and the two '
                  f'H-infinity optima differ by {100 * c2o:+.0f} % with different geometries. '
                  'Design with the relative convention and the numerical optimum.', '']
        parts += [f'![conventions](figures/{Path(p).name})' for p in sec.figures] + ['']
    if 'broadband' in by:
        sec = by['broadband']
        crane = sec.data['crane']
        parts += ['## Broadband excitation: wind gusts and a sea state', '',
                  'Crane: the live node\'s default (payload {payload_mass_kg:g} kg on '
                  '{cable_length_m:g} m, payload damping ratio 2.5 %, tri-pendulum 3 x '
                  '{arm_mass_kg:g} kg, h2 = {h2_m:g} m, h1 = {h1_m:.3f} m, c2 = {c2_Nms:.1f} '
                  'N m s/rad, {damping_mode} damper: H-infinity tuned, gamma = {gamma:.4f}, '
                  'd2 = {d2:.4f}).'.format(**crane), '',
                  'Inputs (`crane_absorber.studies.broadband`): a Davenport gust spectrum (U10 = 15 '
                  'm/s, kappa = 0.005) acting as the fluctuating drag rho Cd A U10 u on a '
                  'payload of Cd A = 10 m^2; and a JONSWAP sea state (Hs = 2 m, Tp = 8 s, '
                  'gamma = 3.3) moving the boom tip horizontally by 0.1 m per metre of wave '
                  '(flat RAO: a simplification). The Monte Carlo draws Gaussian input '
                  'histories (random-phase harmonic superposition with Rayleigh amplitudes, '
                  'seeded numpy Generator), integrates baseline and absorber crane for all '
                  'realisations at once on the batch RK4 (`integrate.integrate_batch`), '
                  'starting from the linear stationary state, and averages over one period of '
                  'the input; the linear prediction is sigma^2 = integral |H|^2 S d omega '
                  '(`broadband.spectral_response`). z = (MC - linear) / standard error.', '']
        for label, res in sec.data['results'].items():
            parts += [f'### {"Wind gust" if label == "gust" else "Sea state"}', '',
                      f'Band {res["band"][0]:.3f}-{res["band"][1]:.3f} rad/s; '
                      f'{res["count"]} realisations of {res["duration_s"]:.0f} s, step '
                      f'{res["step_s"]:.3f} s ({res["seconds"]:.0f} s of computing).', '',
                      '| crane | output | linear RMS, deg | Monte Carlo RMS, deg | z |',
                      '|---|---|---|---|---|']
            for r in res['rows']:
                parts.append(f'| {r["crane"]} | {r["output"]} | {r["linear_deg"]:.4f} | '
                             f'{r["mc_deg"]:.4f} +- {r["mc_error_deg"]:.4f} | {r["z"]:+.2f} |')
            worst = max(res['rows'], key=lambda r: abs(r['z']))
            if abs(worst['z']) > 2.0:
                parts += ['', f'Largest disagreement: {worst["crane"]}, {worst["output"]} '
                          f'(z = {worst["z"]:+.1f}, Monte Carlo '
                          f'{100 * (worst["mc_deg"] / worst["linear_deg"] - 1):+.1f} %): at this '
                          'intensity the absorber swings far enough for the pendulum\'s '
                          'softening to show (see the intensity sweep below); the payload '
                          'agrees within its statistical error.']
            parts += ['', f'RMS payload swing reduction: x{res["reduction_linear"]:.3f} '
                      f'linear, x{res["reduction_mc"]:.3f} Monte Carlo (paired realisations, '
                      f'spread of the per-realisation ratio {res["reduction_spread"]:.3f}).',
                      '']
        inten = sec.data['intensity']
        parts += ['### Where the linear prediction stops holding', '',
                  'The same gust scaled by a factor (force x factor), Monte Carlo RMS over '
                  'the linear RMS times the factor (tri-pendulum; linear at factor 1: payload '
                  f'{inten["linear_payload_deg"]:.3f} deg, stroke '
                  f'{inten["linear_stroke_deg"]:.2f} deg):', '',
                  '| factor | payload MC/linear | stroke MC/linear |', '|---|---|---|']
        for s, a, b in zip(inten['scales'], inten['payload'], inten['stroke']):
            parts.append(f'| {s:g} | {a:.3f} | {b:.3f} |')
        flips = [(sc, b) for sc, b in zip(inten['scales'], inten['stroke']) if b > 1.5]
        parts += ['', 'The absorber stroke, an order of magnitude larger than the payload '
                  'swing, becomes nonlinear first (softening: below the linear prediction); '
                  'its clearance, not the payload, limits the linear design.'
                  + (f' At x{flips[0][0]:g} the absorber goes over the top in some '
                     f'realisations (stroke RMS x{flips[0][1]:.1f} the linear value).'
                     if flips else ''), '']
        parts += [f'![broadband](figures/{Path(p).name})' for p in sec.figures] + ['']
    if 'design' in by:
        sec = by['design']
        chart = sec.data['chart_object']
        parts += ['## Design chart: frozen against retuned', '',
                  'For a 5000 kg payload, cable lengths 10-60 m, payload damping ratio 2.5 % '
                  'at every length, a relative damper, and an allowed tri-pendulum mass (3M) '
                  'and size (largest arm h1): the side arms h2 are the largest for which the '
                  'corrected Den Hartog tuning fits within the size at the shortest cable; '
                  'retuned = the lower mass moved along its arm and c2 reset by the corrected '
                  'Den Hartog rule at each length (`tuning.retune`); frozen = the tuning of the '
                  'one length that maximises the worst reduction, never moved. Reductions: '
                  'harmonic band peak (0.1-5 Omega, payload alone / with absorber) and RMS '
                  'under the Davenport gust.', '',
                  '**Worst peak reduction over 10-60 m, retuned (frozen)**:', '',
                  '| absorber mass, kg | ' + ' | '.join(f'h1 <= {s:g} m' for s in chart.sizes)
                  + ' |', '|---|' + '---|' * len(chart.sizes)]
        wr, wf = sec.data['worst_retuned'], sec.data['worst_frozen']
        for i, m in enumerate(chart.absorber_masses):
            parts.append(f'| {m:g} | ' + ' | '.join(f'x{wr[i][j]:.2f} (x{wf[i][j]:.2f})'
                                                    for j in range(len(chart.sizes))) + ' |')
        wr, wf = sec.data['worst_retuned_rms'], sec.data['worst_frozen_rms']
        parts += ['', '**Worst gust-RMS reduction over 10-60 m, retuned (frozen)** (the '
                  'absorber mass alone, as dead weight, gives sqrt((m + 3M)/m) of it):', '',
                  '| absorber mass, kg | dead weight | ' + ' | '.join(
                      f'h1 <= {s:g} m' for s in chart.sizes) + ' |',
                  '|---|---|' + '---|' * len(chart.sizes)]
        for i, m in enumerate(chart.absorber_masses):
            parts.append(f'| {m:g} | x{math.sqrt((5000.0 + m) / 5000.0):.3f} | ' + ' | '.join(
                f'x{wr[i][j]:.2f} (x{wf[i][j]:.2f})' for j in range(len(chart.sizes)))
                + ' |')
        p = chart.points[-1][-1]
        parts += ['', f'Reading the chart: a retuned tri-pendulum of {p.absorber_mass:g} kg '
                  f'with arms up to {p.size:g} m (h2 = {p.side_arm_length:.2f} m) cuts the '
                  f'resonant payload swing x{p.retuned.peak_reduction[0]:.2f} at '
                  f'{lengths_text(p.retuned.cable_length[0])} and '
                  f'x{p.retuned.peak_reduction[-1]:.2f} at '
                  f'{lengths_text(p.retuned.cable_length[-1])}; frozen at '
                  f'{p.frozen.design_length:.1f} m it gives x{p.frozen.worst():.2f} at worst. '
                  'The effective mass ratio eps ~ 3 mu (h2 / l)^2 falls with the cable '
                  'length, so the absorber works best on short cables, and its tuning band '
                  '(about sqrt(eps)) is so narrow that a frozen absorber does almost nothing '
                  'away from its design length: retuning is not optional.', '']
        parts += [f'![design](figures/{Path(p).name})' for p in sec.figures] + ['']
    parts += ['## Runtime', '', _timing_table(sections, total), '']
    path = Path(out) / 'beyond_the_paper.md'
    path.write_text('\n'.join(parts))
    return path


def lengths_text(length):
    """A cable length for prose."""
    return f'{length:.0f} m'


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items() if k != 'chart_object'}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, (np.integer, int)) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    return value if isinstance(value, (str, type(None))) else str(value)


def build(out, settings=Settings(), sections=SECTIONS, stream=sys.stdout):
    """
    Compute every section, draw the figures and write the reports into ``out``.

    Returns
    -------
    dict
        'sections' (list of Section), 'total' (s), 'files' (paths written).

    """
    out = Path(out)
    figures = out / 'figures'
    figures.mkdir(parents=True, exist_ok=True)
    done = []
    begin = time.perf_counter()
    for name in sections:
        start = time.perf_counter()
        sec = BUILDERS[name](settings, figures)
        sec.seconds = time.perf_counter() - start
        done.append(sec)
        print(f'{name:12s} {sec.seconds:7.1f} s', file=stream, flush=True)
    total = time.perf_counter() - begin
    files = [write_paper_report(out, done, total, settings),
             write_beyond_report(out, done, total, settings)]
    numbers = {'settings': _jsonable(settings.__dict__), 'total_seconds': total,
               'rows': [r.__dict__ for r in done_rows(done)],
               'sections': {s.name: {'seconds': s.seconds, 'data': _jsonable(s.data),
                                     'figures': [Path(p).name for p in s.figures]}
                            for s in done}}
    path = out / 'reproduction_numbers.json'
    path.write_text(json.dumps(numbers, indent=1))
    files.append(path)
    files += [p for s in done for p in s.figures]
    print(f'{"total":12s} {total:7.1f} s', file=stream, flush=True)
    return {'sections': done, 'total': total, 'files': files}


def done_rows(sections):
    """All table rows of the sections, in order."""
    return [r for s in sections for r in s.rows]


def command(out, quick=False, sections=None, stream=sys.stdout):
    """Check the inputs, build the reports; 0 on success, 1 on bad input (ERROR: printed)."""
    chosen = list(SECTIONS) if not sections else list(sections)
    unknown = [s for s in chosen if s not in SECTIONS]
    if unknown:
        print(f'ERROR: unknown section(s) {", ".join(unknown)}: expected some of '
              f'{", ".join(SECTIONS)}', file=sys.stderr)
        return 1
    out = Path(out)
    if out.exists() and not out.is_dir():
        print(f'ERROR: --out {out} exists and is not a directory', file=sys.stderr)
        return 1
    build(out, QUICK if quick else Settings(), chosen, stream)
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='python -m crane_absorber.reproduce',
        description='Regenerate docs/paper_reproduction.md, docs/beyond_the_paper.md, their '
        'figures and numbers.')
    parser.add_argument('--out', default='docs', help='output directory (default: docs)')
    parser.add_argument('--quick', action='store_true',
                        help='tiny grids: every file in seconds, numbers coarse (for tests)')
    parser.add_argument('--sections', nargs='+', metavar='NAME',
                        help='only these sections (' + ', '.join(SECTIONS) + ')')
    args = parser.parse_args(argv)
    return command(args.out, args.quick, args.sections)


if __name__ == '__main__':
    sys.exit(main())
