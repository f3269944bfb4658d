"""
Den Hartog's rules for a pendulum absorber: the paper's Eq 27 and the corrected rule.

Why the paper's rule is wrong
-----------------------------
For an absorber that hangs from the payload's hub (Case II below the payload, Case III the
tri-pendulum on the cage, any :class:`~crane_absorber.model.ArmAbsorber`) the linearised
equations, divided by m_t l^2 and J and with time in units of 1/Omega (Omega^2 = g / l), read::

    th1'' + a th2'' + th1 + d1 th1' = f(t)          a = S / (m_t l)
    th2'' + b th1'' + b th2 + d2 th2' = 0           b = S l / J

(the paper's Eq 22 with erratum 7; Case III: a = mu (gamma - 1)/eta, b = eta (gamma - 1)/
(gamma^2 + 2); Case II: a = mu/eta, b = eta). Substituting z = th2 / b and u = th1 + z::

    (1 - eps) th1'' + eps u'' + th1 + d1 th1' = f   eps = a b = S^2 / (m_t J)
    u'' + b (u - th1) + d2 (u' - th1') = 0

which is *exactly* a classical tuned mass damper: primary mass 1 - eps, stiffness 1, absorber
mass eps at absolute displacement u, spring b eps and dashpot d2 eps on the *relative*
coordinate z = u - th1. So the paper's absolute absorber damping d2 th2' is the TMD's relative
damper, and the effective mass ratio is mu_eff = eps / (1 - eps), not the paper's mu. For Case
III, eps = mu (gamma - 1)^2 / (gamma^2 + 2), about 0.002 for mu = 0.05, eta = 10; for Case II,
eps = mu.

Den Hartog's frequency rule omega_a / omega_n = 1 / (1 + mu_eff), with omega_a^2 = b and
omega_n^2 = 1 / (1 - eps), becomes **b = 1 - eps**; for Case III::

    (1 - mu) gamma^2 + (2 mu - eta) gamma + (2 - mu + eta) = 0

with real roots for eta >= 2 (1 + sqrt(3 (1 - mu))) (:func:`corrected_eta_limit`); for Case
II, L2 = l / (1 - mu). Den Hartog's damping (c/c_c)^2 = 3 mu_eff / (8 (1 + mu_eff)^3),
c_c = 2 m_absorber omega_n, becomes in the paper's d2 = c2 / (J Omega)::

    d2 = sqrt(3 eps (1 - eps) / 2)          c2 = d2 Omega J

exact in this mapping for the *absolute* damping convention. With the *relative* convention
(a damper in the hub bearing) the damper also couples th1' into both equations, the system is
no longer exactly a TMD and the formula is an approximation (the absorber swings about
1/d2 times more than the cage, so the difference is a few per cent); the numerical optimisers
(:mod:`crane_absorber.tuning.numerical`, :mod:`crane_absorber.tuning.hinf`) work on
:class:`~crane_absorber.linear.LinearModel` and are exact for both conventions.

The paper (Eq 27) applies the frequency rule with the raw mu and omega_n = Omega, i.e.
b = 1/(1 + mu)^2::

    gamma^2 - eta (1 + mu)^2 gamma + eta (1 + mu)^2 + 2 = 0,    eta >= eta_lim = 2 (1 + sqrt 3)
                                                                             / (1 + mu)^2

kept here (:func:`paper_den_hartog`) for reproduction only.

The paper's Fig 11 (mu = 0.05, eta = 10): Eq 27 gives gamma = 1.3456; the "numerical"
gamma = 1.3944 that minimises the payload amplitude at omega = Omega1 is b = 1 exactly
(gamma = 5 - sqrt 13 = 1.394449): the absorber's antiresonance put on the forcing frequency,
which is what :func:`~crane_absorber.tuning.numerical.numerical_optimum` returns for d2 -> 0
and any d1 (1.394449 up to d2 = 5e-4, 1.3946 at d2 = 0.01, 1.3958 at d2 = 0.04, 1.3995 at
d2 = 0.08, with d1 = 0.05 and d2 held). The corrected rule gives 1.3934: the numerical tuning
beats the paper's Den Hartog only because the latter used the wrong mass ratio.

Also here: the critical damping of a tuned geometry (:func:`critical_damping`, paper Figs 12
and 13a) and a Case III crane with some groups changed (:func:`replace_groups`).
"""

import math

from crane_absorber import model
from crane_absorber.errors import (
    check_choice, check_positive, check_range, ParameterError, TuningError)
from crane_absorber.tuning.geometry import (
    coupling, DAMPING_SPAN, damping_unit, GAMMA_BRANCH_END, geometry_bounds, mover, tuned_field)
from crane_absorber.tuning.results import make_tuning
from crane_absorber.tuning.spectrum import (
    DEFAULT_BAND, design_band, payload_peak, tuning_input)

PAPER_SECTION5 = {'mu': 0.05, 'eta': 10.0, 'd1': 0.05, 'f1': 0.002}
"""The paper's Case III design point of section 5 (Figs 11-13), rates in units of Omega1."""

PAPER_D2 = 0.04
"""Absorber damping d2 of the paper's Fig 13b; the paper's rule prescribes none."""

RULES = ('paper', 'corrected')
"""Den Hartog rules: the paper's Eq 27 (raw mu) and the corrected one (b = 1 - eps)."""


# --------------------------------------------------------------------------------------------
# The paper's groups


def eta_limit(mu):
    """
    Return the smallest eta for which the paper's Eq 27 has real roots.

    eta_lim = 2 (1 + sqrt 3) / (1 + mu)^2. This is the paper's limit, derived from its rule
    with the raw mu (kept for reproduction; see :func:`corrected_eta_limit`).
    """
    mu = check_range('mu', mu, 0.0, 1.0 / 3.0, True, True)
    return 2.0 * (1.0 + math.sqrt(3.0)) / (1.0 + mu) ** 2


def corrected_eta_limit(mu):
    """Return the smallest eta with real roots of the corrected rule, 2 (1 + sqrt(3 (1 - mu)))."""
    mu = check_range('mu', mu, 0.0, 1.0 / 3.0, True, True)
    return 2.0 * (1.0 + math.sqrt(3.0 * (1.0 - mu)))


def rule_eta_limit(rule, mu):
    """Return the eta_lim of ``rule`` (:func:`eta_limit` or :func:`corrected_eta_limit`)."""
    return eta_limit(mu) if rule == 'paper' else corrected_eta_limit(mu)


def quadratic_roots(a2, a1, a0):
    """Return the real roots of a2 x^2 + a1 x + a0, ascending (empty when there are none)."""
    disc = a1 * a1 - 4.0 * a2 * a0
    if disc < 0.0:
        return ()
    root = math.sqrt(disc)
    # Stable form: no cancellation for either root.
    q = -0.5 * (a1 + math.copysign(root, a1))
    return tuple(sorted((q / a2, a0 / q)))


def gamma_roots(rule, mu, eta):
    """
    Return both gamma = h1/h2 of a Den Hartog rule for Case III (empty when none is real).

    Parameters
    ----------
    rule : {'paper', 'corrected'}
        'paper': Eq 27, gamma^2 - eta (1+mu)^2 gamma + eta (1+mu)^2 + 2 = 0.
        'corrected': (1 - mu) gamma^2 + (2 mu - eta) gamma + (2 - mu + eta) = 0 (b = 1 - eps).
    mu : float
        M / (m + 3M), in (0, 1/3).
    eta : float
        l1 / h2 > 0.

    Returns
    -------
    tuple of float
        Ascending; both roots are > 1 when real.

    """
    check_choice('rule', rule, RULES)
    mu = check_range('mu', mu, 0.0, 1.0 / 3.0, True, True)
    eta = check_positive('eta', eta)
    if rule == 'paper':
        k = eta * (1.0 + mu) ** 2
        return quadratic_roots(1.0, -k, k + 2.0)
    return quadratic_roots(1.0 - mu, 2.0 * mu - eta, 2.0 - mu + eta)


def corrected_gamma(mu, eta):
    """Return the compact gamma of the corrected rule, or 1 + sqrt 3 (the branch end) if none."""
    roots = gamma_roots('corrected', mu, eta)
    return roots[0] if roots else GAMMA_BRANCH_END


def case3_coupling(mu, gamma, eta):
    """Return (a, b, eps) of Case III: mu (gamma-1)/eta, eta (gamma-1)/(gamma^2+2), a b."""
    a = mu * (gamma - 1.0) / eta
    b = eta * (gamma - 1.0) / (gamma * gamma + 2.0)
    return a, b, a * b


def den_hartog_d2(eps):
    """
    Return Den Hartog's optimal absorber damping d2 = c2 / (J Omega) = sqrt(3 eps (1 - eps) / 2).

    From (c/c_c)^2 = 3 mu_eff / (8 (1 + mu_eff)^3) with mu_eff = eps / (1 - eps),
    c_c = 2 m_absorber omega_n and omega_n = Omega / sqrt(1 - eps) (see the module docstring).
    Exact for the absolute damping convention.
    """
    eps = check_range('eps', eps, 0.0, 1.0, True, True)
    return math.sqrt(1.5 * eps * (1.0 - eps))


def _group_rule(rule, mu, eta, d1, d2, f1, n_band, damping_mode, length, total_mass):
    """Return the :class:`Tuning` of a Case III rule in the groups (both rules' body)."""
    roots = gamma_roots(rule, mu, eta)
    if not roots:
        raise TuningError('eta', eta, f'the {rule} rule has no real gamma below eta_lim = '
                          f'{rule_eta_limit(rule, mu):.6g} for mu = {mu}')
    gamma = roots[0]
    if rule == 'corrected':
        d2 = den_hartog_d2(case3_coupling(mu, gamma, eta)[2])
    crane, force = model.case3_from_groups(mu, gamma, eta, f1=f1, d1=d1, d2=d2, length=length,
                                           total_mass=total_mass, damping_mode=damping_mode)
    omega = crane.groups()['omega']
    band = (n_band[0] * omega, n_band[1] * omega)
    return make_tuning(rule, crane, roots, band, force.amplitude)


def paper_den_hartog(mu, eta, *, d1=PAPER_SECTION5['d1'], d2=PAPER_D2,
                     f1=PAPER_SECTION5['f1'], n_band=DEFAULT_BAND, damping_mode='absolute',
                     length=20.0, total_mass=1000.0):
    """
    Return the paper's Den Hartog tuning of Case III (Eq 27, raw mu): wrong, kept to reproduce it.

    Parameters
    ----------
    mu, eta : float
        M / (m + 3M) and l1 / h2.
    d1, d2, f1 : float
        Damping rates (units of Omega1; d2 = c2 / J) and side force (units of Omega1^2) at
        which the performance is evaluated. The rule itself fixes no d2: the default is the
        paper's Fig 13b value.
    n_band : (float, float)
        Band in units of Omega1.
    damping_mode : {'absolute', 'relative'}
        The absorber damping on its absolute angle (the paper's) or in the bearing.
    length, total_mass : float
        l1, m, and m + 3M, kg, of the physical crane built by
        :func:`~crane_absorber.model.case3_from_groups`.

    Returns
    -------
    Tuning
        ``roots`` holds both gammas of Eq 27; the crane uses the smaller.

    Raises
    ------
    TuningError
        eta < :func:`eta_limit` (no real root).

    """
    return _group_rule('paper', mu, eta, d1, d2, f1, n_band, damping_mode, length, total_mass)


def corrected_den_hartog(mu, eta, *, d1=PAPER_SECTION5['d1'], f1=PAPER_SECTION5['f1'],
                         n_band=DEFAULT_BAND, damping_mode='absolute', length=20.0,
                         total_mass=1000.0):
    """
    Return Den Hartog correctly applied to Case III: b = 1 - eps and d2 = :func:`den_hartog_d2`.

    Parameters as :func:`paper_den_hartog` (without d2, which the rule sets).

    Raises
    ------
    TuningError
        eta < :func:`corrected_eta_limit`.

    """
    return _group_rule('corrected', mu, eta, d1, 0.0, f1, n_band, damping_mode, length,
                       total_mass)


# --------------------------------------------------------------------------------------------
# Physical cranes


def rule_geometry(crane, rule):
    """
    Return (tuned geometry value m, roots in the group, c2 or None) of a Den Hartog rule.

    The paper's rule sets no damping (None); the corrected one sets Den Hartog's c2 at the
    tuned geometry.

    Raises
    ------
    TuningError
        Not a tunable kind, or (Case III) no real gamma at this cable length.

    """
    name, _ = tuned_field(crane)
    groups = crane.groups()
    mu, eta = groups['mu'], groups['eta']
    length = crane.payload.cable_length
    if name == 'arm_length':
        roots = gamma_roots(rule, mu, eta)
        if not roots:
            h2 = crane.absorber.side_arm_length
            limit = rule_eta_limit(rule, mu)
            raise TuningError('payload.cable_length', length,
                              f'the {rule} Den Hartog rule has no real gamma for eta = l/h2 = '
                              f'{eta:.6g}: needs l >= {limit * h2:.6g} m (eta >= {limit:.6g}) '
                              f'with h2 = {h2} m')
        value = roots[0] * crane.absorber.side_arm_length
    else:
        roots = (1.0 / (1.0 + mu) ** 2,) if rule == 'paper' else (1.0 - mu,)
        value = length / roots[0]
    if rule == 'paper':
        return value, roots, None
    tuned = crane.with_absorber(**{name: value})
    return value, roots, den_hartog_d2(coupling(tuned)[2]) * damping_unit(tuned)


def den_hartog_start(crane):
    """
    Return (geometry m, damping N m s/rad) of the corrected rule: the optimisers' start.

    Where the rule has no root (Case III below its eta_lim) the arm is put at the end of
    its branch, with Den Hartog's damping there.
    """
    try:
        value, _, damping = rule_geometry(crane, 'corrected')
    except TuningError:
        name, _ = tuned_field(crane)
        value = geometry_bounds(crane)[1] if name == 'arm_length' else crane.absorber.length
        tuned = crane.with_absorber(**{name: value})
        damping = den_hartog_d2(coupling(tuned)[2]) * damping_unit(tuned)
    return value, damping


def den_hartog_tuning(crane, rule='corrected', *, band=None, force=None, hold='c2'):
    """
    Return the Den Hartog tuning of a physical crane (Case III: h1 with h2 kept; Case II: L2).

    Parameters
    ----------
    crane : Crane or (Crane, SideForce)
        Case II ('below') or Case III ('tri_pendulum'); a pair as
        :func:`~crane_absorber.tuning.spectrum.tuning_input` takes it.
    rule : {'corrected', 'paper'}
        'corrected' sets the geometry (b = 1 - eps) and the damping (:func:`den_hartog_d2`);
        'paper' sets only the geometry (Eq 27, raw mu) and keeps the damping.
    band, force : optional
        Band (rad/s) and design force (N) of the reported performance, as
        :func:`~crane_absorber.tuning.spectrum.performance` takes them.
    hold : {'c2', 'd2'}
        For 'paper': keep the damper's c2 (N m s/rad) or the group d2 = c2/(J Omega).

    Returns
    -------
    Tuning

    Raises
    ------
    TuningError
        Another absorber kind, or no real root at this cable length.

    """
    crane, force = tuning_input(crane, force)
    check_choice('rule', rule, RULES)
    moved = mover(crane, hold)
    value, roots, damping = rule_geometry(crane, rule)
    tuned = moved(value)
    if damping is not None:
        tuned = tuned.with_absorber(damping=damping)
    return make_tuning(rule, tuned, roots, band, force)


def critical_damping(crane, band=None, *, force=None):
    """
    Return the absorber damping at which the payload FRF over the band turns from two peaks to one.

    The geometry is kept; c2 is bisected (on log c2) between 1e-4 and 1e2 times Omega J on
    the number of interior maxima of the payload amplitude, located exactly (paper Figs 12,
    13a: the flattest response).

    Returns
    -------
    Tuning
        rule 'critical', the crane with c2 at the transition.

    Raises
    ------
    TuningError
        The band does not hold two peaks at light damping, or still two at heavy damping.

    """
    crane, force = tuning_input(crane, force)
    band = design_band(crane, band)
    tuned_field(crane)
    unit = damping_unit(crane)
    low, high = (math.log(s * unit) for s in DAMPING_SPAN)

    def maxima(log_c):
        return payload_peak(crane.with_absorber(damping=math.exp(log_c)), band)[1]

    if maxima(low) < 2:
        raise TuningError('band', band, 'does not hold two payload peaks at light absorber '
                          'damping: widen it or tune the absorber first')
    if maxima(high) >= 2:
        raise TuningError('absorber.damping', math.exp(high),
                          'the payload response still has two peaks at this damping')
    for _ in range(60):
        mid = 0.5 * (low + high)
        if maxima(mid) >= 2:
            low = mid
        else:
            high = mid
        if high - low < 1e-9:
            break
    return make_tuning('critical', crane.with_absorber(damping=math.exp(high)), (), band,
                       force)


def replace_groups(crane, **groups):
    """
    Return a Case III crane with some paper groups changed, the physical scale kept.

    Accepted keys: ``mu``, ``gamma``, ``eta``, ``d1``, ``d2`` (rates in units of Omega1);
    cable length and m + 3M are kept, via :func:`~crane_absorber.model.case3_from_groups`.
    """
    if crane.kind != 'tri_pendulum':
        raise TuningError('absorber.kind', crane.kind, "'tri_pendulum' (Case III)")
    current = crane.groups()
    unknown = set(groups) - {'mu', 'gamma', 'eta', 'd1', 'd2'}
    if unknown:
        raise ParameterError('groups', sorted(unknown), 'mu, gamma, eta, d1, d2')
    values = {k: groups.get(k, current[k]) for k in ('mu', 'gamma', 'eta', 'd1', 'd2')}
    out, _ = model.case3_from_groups(
        values['mu'], values['gamma'], values['eta'], d1=values['d1'], d2=values['d2'],
        length=crane.payload.cable_length, total_mass=crane.reduce().hub_mass,
        gravity=crane.gravity, damping_mode=crane.absorber.damping_mode)
    return out
