"""
The paper's sections: the parameters it states, and what each of its figures shows.

:func:`parameters` gives the rows of every parameter the paper states; :data:`FIGURE_TEXT`
says, per figure, what the paper shows and what we show; :data:`BUILDERS` maps each of the
paper's sections to its function (Figs 3-8 in
:mod:`~crane_absorber.report.paper_cable_below`, Figs 10-13 in
:mod:`~crane_absorber.report.paper_tri_pendulum`).
"""

import math

from crane_absorber import model
from crane_absorber.report import paper_cable_below as cable_below
from crane_absorber.report import paper_tri_pendulum as tri_pendulum
from crane_absorber.report.settings import Row, Section


def parameters(settings, figures):
    """Return the rows for every parameter value the paper states, and how we use it."""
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


BUILDERS = {'parameters': parameters, 'fig03': cable_below.fig03, 'fig04': cable_below.fig04,
            'fig05': cable_below.fig05, 'fig06': cable_below.fig06,
            'fig07': cable_below.fig07, 'fig08': cable_below.fig08,
            'fig10': tri_pendulum.fig10, 'fig11': tri_pendulum.fig11,
            'fig12': tri_pendulum.fig12, 'fig13': tri_pendulum.fig13}
"""The paper's sections and their functions ``(settings, figures) -> Section``."""

FIGURES = ('fig03', 'fig04', 'fig05', 'fig06', 'fig07', 'fig08', 'fig10', 'fig11', 'fig12',
           'fig13')
"""The paper's figure sections, in the order of the report."""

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
              'dash-dotted: the down branch where it differs, dotted: the linear response).'),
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
              'contour maps in one colour scale, with labelled contours: linear (top row, '
              "the paper's smooth surfaces) and nonlinear (bottom row, batch integrator) "
              'steady amplitudes over (n, d2).'),
    'fig13': ('Fig 13 — frequency responses over d2 and over the descent',
              '(a) eta = 10 and varying d2, nearly flat at d2 = 0.08; (b) d2 = 0.04 and '
              'eta from 10 to 20.',
              'nonlinear sweeps; in (b) gamma retuned at each eta (solid) and frozen at its '
              'eta = 10 value (dashed); and a time-domain descent (descent.descent).'),
}
"""Per figure: the heading, what the paper shows, what we show."""
