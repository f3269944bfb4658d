"""
Tuning of pendulum absorbers: Den Hartog (the paper's and the corrected rule), numerical
optimum at one frequency, H-infinity optimum over a band, critical damping, and retuning as
the cable pays out.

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
below work on :class:`~crane_absorber.linear.LinearModel` and are exact for both conventions.

The paper (Eq 27) applies the frequency rule with the raw mu and omega_n = Omega, i.e.
b = 1/(1 + mu)^2::

    gamma^2 - eta (1 + mu)^2 gamma + eta (1 + mu)^2 + 2 = 0,    eta >= eta_lim = 2 (1 + sqrt 3)
                                                                             / (1 + mu)^2

kept here (:func:`paper_den_hartog`) for reproduction only.

The paper's Fig 11 (mu = 0.05, eta = 10): Eq 27 gives gamma = 1.3456; the "numerical"
gamma = 1.3944 that minimises the payload amplitude at omega = Omega1 is b = 1 exactly
(gamma = 5 - sqrt 13 = 1.394449): the absorber's antiresonance put on the forcing frequency,
which is what :func:`numerical_optimum` returns for d2 -> 0 and any d1 (1.394449 up to
d2 = 5e-4, 1.3946 at d2 = 0.01, 1.3958 at d2 = 0.04, 1.3995 at d2 = 0.08, with d1 = 0.05 and
d2 held). The corrected rule gives 1.3934: the numerical tuning beats the paper's Den Hartog
only because the latter used the wrong mass ratio.

Results are frozen dataclasses; every one carries the absorber's stroke at the design force
(:class:`Performance`), because the absorber swings an order of magnitude more than the payload.
Amplitudes are magnitudes of the linear FRF (the sign of the paper's -F does not matter).

Only scipy, numpy and the core are used: no rclpy, no matplotlib.
"""

from dataclasses import asdict, dataclass
import functools
import math

import numpy as np
import scipy.optimize

from crane_absorber import linear
from crane_absorber import model
from crane_absorber.errors import TuningError  # noqa: F401 (re-exported)

DESIGN_FORCE_FRACTION = 0.002
"""Default design side force as a fraction of the suspended weight m_t g (the paper's f1)."""

DEFAULT_BAND = (0.5, 1.5)
"""Default frequency band for peaks, in units of the reference frequency Omega = sqrt(g/l)."""

PAPER_SECTION5 = {'mu': 0.05, 'eta': 10.0, 'd1': 0.05, 'f1': 0.002}
"""The paper's Case III design point of section 5 (Figs 11-13), rates in units of Omega1."""

PAPER_D2 = 0.04
"""Absorber damping d2 of the paper's Fig 13b; the paper's rule prescribes none."""

RULES = ('paper', 'corrected')
"""Den Hartog rules: the paper's Eq 27 (raw mu) and the corrected one (b = 1 - eps)."""

RETUNE_MODES = ('den_hartog', 'optimal', 'paper_den_hartog')
"""Modes of :func:`retune`: corrected Den Hartog, H-infinity optimum, the paper's Eq 27."""

TUNABLE_KINDS = ('tri_pendulum', 'below')
"""Absorber kinds with a tunable geometry: Case III (arm_length h1), Case II (length L2)."""

_GAMMA_BRANCH_END = 1.0 + math.sqrt(3.0)
# b(gamma) = eta (gamma - 1) / (gamma^2 + 2) is largest at gamma = 1 + sqrt 3: the compact
# branch 1 < gamma <= 1 + sqrt 3 reaches every absorber frequency the arms can give.

_CASE2_SPAN = 100.0    # Case II absorber length searched within [l / span, l span]
_DAMPING_SPAN = (1e-4, 1e2)  # c2 searched within these multiples of Omega J
_REAL_TOL = 1e-7       # a root of the FRF's derivative polynomial counts as real below this


# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class Performance:
    """
    Linear response of a crane to a side force over a frequency band.

    Attributes
    ----------
    band : (float, float)
        Frequency band, rad/s (one frequency when both ends are equal).
    force : float
        Side-force amplitude on the payload, N.
    peak_frequency : float
        Frequency of the payload's largest amplitude in the band, rad/s.
    payload_peak : float
        Largest payload swing amplitude in the band, rad.
    absorber_peak : float
        Largest absorber swing amplitude (its absolute angle) in the band, rad.
    relative_peak : float
        Largest swing of the absorber relative to the hub (the stroke in the bearing, what its
        clearance must allow), rad.
    stroke_ratio : float
        absorber_peak / payload_peak.
    baseline_peak : float
        Largest swing amplitude of the payload alone (same payload mass, cable, damping and
        force, no absorber) in the band, rad.
    reduction : float
        baseline_peak / payload_peak (> 1: the absorber helps).
    payload_maxima : int
        Number of local maxima of the payload amplitude inside the band.

    """

    band: tuple
    force: float
    peak_frequency: float
    payload_peak: float
    absorber_peak: float
    relative_peak: float
    stroke_ratio: float
    baseline_peak: float
    reduction: float
    payload_maxima: int


@dataclass(frozen=True)
class Tuning:
    """
    A tuned crane and how it performs.

    Attributes
    ----------
    rule : str
        'paper', 'corrected', 'numerical', 'optimal' (H-infinity) or 'critical'.
    crane : Crane
        The crane with its absorber tuned.
    geometry : str
        The absorber field that was tuned: 'arm_length' (Case III, h1 with h2 kept) or
        'length' (Case II, L2).
    value : float
        Its tuned value, m.
    damping : float
        Absorber damping c2, N m s/rad.
    roots : tuple of float
        All solutions of the rule in its group (gamma for Case III, eta for Case II), ascending;
        empty for the numerical tunings. ``value`` uses the smallest (the compact arm).
    effective_mass_ratio : float
        eps = S^2 / (m_t J) of the tuned crane.
    objective : float
        What was minimised: the payload amplitude at the forcing frequency ('numerical') or
        the band peak ('optimal'), rad; NaN for the rules.
    performance : Performance
        Response at the design force over the band.
    search : str
        How 'optimal' was found: 'global' (the Nelder-Mead search from Den Hartog) or
        'local' (the equal-peak Newton search from a start, :func:`hinf_optimum`); '' for
        the others.
    evaluations : int
        Payload FRFs (linear models) the search built; 0 for the closed-form rules.

    """

    rule: str
    crane: model.Crane
    geometry: str
    value: float
    damping: float
    roots: tuple
    effective_mass_ratio: float
    objective: float
    performance: Performance
    search: str = ''
    evaluations: int = 0

    @property
    def groups(self):
        """The tuned crane's paper groups (:meth:`Crane.groups`) plus ``eps`` and ``b``."""
        out = self.crane.groups()
        a, b, eps = coupling(self.crane)
        out.update(eps=eps, b=b, a=a)
        return out

    def to_dict(self):
        """Plain numbers (SI, rad) for JSON."""
        return {'rule': self.rule, 'kind': self.crane.kind, 'geometry': self.geometry,
                'value': self.value, 'damping': self.damping, 'roots': list(self.roots),
                'effective_mass_ratio': self.effective_mass_ratio,
                'objective': None if math.isnan(self.objective) else self.objective,
                'groups': self.groups,
                'performance': dict(asdict(self.performance),
                                    band=list(self.performance.band))}


@dataclass(frozen=True)
class Schedule:
    """
    A tuning as a function of the cable length (read-only arrays, one entry per length).

    Entries where the mode has no solution are NaN and ``feasible`` is False there.

    Attributes
    ----------
    mode : str
    cable_length : ndarray
        m.
    value : ndarray
        Tuned geometry (arm_length h1 or absorber length L2), m.
    group : ndarray
        gamma (Case III) or eta = l / L2 (Case II).
    eta : ndarray
        Case III: l / h2 (the descent group); Case II: l / L2.
    damping : ndarray
        c2, N m s/rad.
    d2 : ndarray
        c2 / (J Omega), with Omega = sqrt(g / l) at each length.
    effective_mass_ratio : ndarray
    payload_peak, absorber_peak, baseline_peak : ndarray
        rad, over the band DEFAULT_BAND times each length's Omega, at the design force.
    feasible : ndarray of bool
    cranes : tuple
        The tuned cranes (None where infeasible).

    """

    mode: str
    cable_length: np.ndarray
    value: np.ndarray
    group: np.ndarray
    eta: np.ndarray
    damping: np.ndarray
    d2: np.ndarray
    effective_mass_ratio: np.ndarray
    payload_peak: np.ndarray
    absorber_peak: np.ndarray
    baseline_peak: np.ndarray
    feasible: np.ndarray
    cranes: tuple


# --------------------------------------------------------------------------------------------
# The paper's groups


def eta_limit(mu):
    """
    Smallest eta for which the paper's Eq 27 has real roots, 2 (1 + sqrt 3) / (1 + mu)^2.

    This is the paper's limit, derived from its rule with the raw mu (kept for reproduction;
    see :func:`corrected_eta_limit`).
    """
    mu = model.check_range('mu', mu, 0.0, 1.0 / 3.0, True, True)
    return 2.0 * (1.0 + math.sqrt(3.0)) / (1.0 + mu) ** 2


def corrected_eta_limit(mu):
    """Smallest eta for which the corrected rule has real roots, 2 (1 + sqrt(3 (1 - mu)))."""
    mu = model.check_range('mu', mu, 0.0, 1.0 / 3.0, True, True)
    return 2.0 * (1.0 + math.sqrt(3.0 * (1.0 - mu)))


def _quadratic_roots(a2, a1, a0):
    disc = a1 * a1 - 4.0 * a2 * a0
    if disc < 0.0:
        return ()
    root = math.sqrt(disc)
    # Stable form: no cancellation for either root.
    q = -0.5 * (a1 + math.copysign(root, a1))
    return tuple(sorted((q / a2, a0 / q)))


def gamma_roots(rule, mu, eta):
    """
    Both gamma = h1/h2 of a Den Hartog rule for Case III (empty when none is real).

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
    model.check_choice('rule', rule, RULES)
    mu = model.check_range('mu', mu, 0.0, 1.0 / 3.0, True, True)
    eta = model.check_positive('eta', eta)
    if rule == 'paper':
        k = eta * (1.0 + mu) ** 2
        return _quadratic_roots(1.0, -k, k + 2.0)
    return _quadratic_roots(1.0 - mu, 2.0 * mu - eta, 2.0 - mu + eta)


def case3_coupling(mu, gamma, eta):
    """(a, b, eps) of Case III: mu (gamma-1)/eta, eta (gamma-1)/(gamma^2+2), and their product."""
    a = mu * (gamma - 1.0) / eta
    b = eta * (gamma - 1.0) / (gamma * gamma + 2.0)
    return a, b, a * b


def den_hartog_d2(eps):
    """
    Den Hartog's optimal absorber damping d2 = c2 / (J Omega) = sqrt(3 eps (1 - eps) / 2).

    From (c/c_c)^2 = 3 mu_eff / (8 (1 + mu_eff)^3) with mu_eff = eps / (1 - eps),
    c_c = 2 m_absorber omega_n and omega_n = Omega / sqrt(1 - eps) (see the module docstring).
    Exact for the absolute damping convention.
    """
    eps = model.check_range('eps', eps, 0.0, 1.0, True, True)
    return math.sqrt(1.5 * eps * (1.0 - eps))


def _group_rule(rule, mu, eta, d1, d2, f1, n_band, damping_mode, length, total_mass):
    roots = gamma_roots(rule, mu, eta)
    if not roots:
        limit = eta_limit(mu) if rule == 'paper' else corrected_eta_limit(mu)
        raise TuningError('eta', eta, f'the {rule} rule has no real gamma below eta_lim = '
                          f'{limit:.6g} for mu = {mu}')
    gamma = roots[0]
    if rule == 'corrected':
        d2 = den_hartog_d2(case3_coupling(mu, gamma, eta)[2])
    crane, force = model.case3_from_groups(mu, gamma, eta, f1=f1, d1=d1, d2=d2, length=length,
                                           total_mass=total_mass, damping_mode=damping_mode)
    omega = crane.groups()['omega']
    band = (n_band[0] * omega, n_band[1] * omega)
    return _result(rule, crane, roots, band, force.amplitude)


def paper_den_hartog(mu, eta, *, d1=PAPER_SECTION5['d1'], d2=PAPER_D2,
                     f1=PAPER_SECTION5['f1'], n_band=DEFAULT_BAND, damping_mode='absolute',
                     length=20.0, total_mass=1000.0):
    """
    The paper's Den Hartog tuning of Case III (Eq 27, raw mu): wrong, kept to reproduce it.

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
    Den Hartog correctly applied to Case III: b = 1 - eps and d2 = :func:`den_hartog_d2`.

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


def coupling(crane):
    """
    (a, b, eps) of a crane whose absorber hangs from the payload's hub.

    a = S / (m_t l), b = S l / J, eps = a b = S^2 / (m_t J) (dimensionless).

    Raises
    ------
    TuningError
        The payload is not the hub (Case I) or there is no absorber.

    """
    r = crane.reduce()
    if not r.has_body2 or r.payload_on_body2:
        raise TuningError('absorber.kind', crane.kind,
                          'an absorber hanging from the payload (below, tri_pendulum, arms)')
    return (r.first_moment / (r.hub_mass * r.cable_length),
            r.first_moment * r.cable_length / r.inertia,
            r.first_moment ** 2 / (r.hub_mass * r.inertia))


_GEOMETRY_FIELDS = {'tri_pendulum': 'arm_length', 'below': 'length'}


def _geometry(crane):
    """(name, value m) of the absorber field that tuning moves."""
    if crane.kind not in TUNABLE_KINDS:
        raise TuningError('absorber.kind', crane.kind,
                          "'tri_pendulum' (Case III) or 'below' (Case II): only they have a "
                          'geometry to tune')
    name = _GEOMETRY_FIELDS[crane.kind]
    return name, getattr(crane.absorber, name)


def _reference_frequency(crane):
    return math.sqrt(crane.gravity / crane.reduce().payload_distance)


def _band(crane, band):
    if band is None:
        omega = _reference_frequency(crane)
        return (DEFAULT_BAND[0] * omega, DEFAULT_BAND[1] * omega)
    try:
        low, high = (float(v) for v in band)
    except (TypeError, ValueError):
        raise model.ParameterError('band', band, '(low, high) in rad/s') from None
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low <= high and high > 0.0):
        raise model.ParameterError('band', band, '(low, high) rad/s with 0 <= low <= high, '
                                   'high > 0, both finite')
    return (low, high)


def _force_amplitude(crane, force):
    if force is None:
        return DESIGN_FORCE_FRACTION * crane.reduce().hub_mass * crane.gravity
    amplitude = force.amplitude if isinstance(force, model.SideForce) else force
    return model.check_non_negative('force', amplitude)


def _damping_unit(crane):
    """Omega J: c2 = d2 Omega J, N m s/rad per unit d2."""
    return _reference_frequency(crane) * crane.reduce().inertia


def _sub(p, q):
    """p - q for ascending coefficient arrays of any lengths."""
    out = np.zeros(max(len(p), len(q)), dtype=np.result_type(p, q))
    out[:len(p)] += p
    out[:len(q)] -= q
    return out


def _der(p):
    if len(p) < 2:
        return np.zeros(1, dtype=p.dtype)
    return p[1:] * np.arange(1, len(p))


def _abs2(coefficients):
    """|p(omega)|^2 as a real polynomial in x = omega^2 (p(omega) = sum r_k (i omega)^k)."""
    return np.convolve(coefficients, np.conj(coefficients)).real[::2]


class _Spectrum:
    """
    |H(omega)|^2 of a linear model's outputs as rational functions of x = (omega/w0)^2.

    Rows of K - omega^2 M + i omega C are scaled by the diagonal of K (H is unchanged), so the
    coefficients are O(1) and the stationary points are roots of a low-degree polynomial: the
    peaks are exact, not sampled. Coefficients are ascending.
    """

    def __init__(self, lm, w0):
        n = lm.dof
        m, c, k = lm.mass[:n, :n], lm.damping[:n, :n], lm.stiffness[:n, :n]
        scale = 1.0 / np.diag(k)
        z = [[np.array([k[i, j], 1j * w0 * c[i, j], -w0 * w0 * m[i, j]]) * scale[i]
              for j in range(n)] for i in range(n)]
        b = lm.force_input[:n] * scale
        if n == 1:
            det, self._nums = z[0][0], [np.array([b[0] + 0j]), np.zeros(1, complex)]
        else:
            det = np.convolve(z[0][0], z[1][1]) - np.convolve(z[0][1], z[1][0])
            self._nums = [z[1][1] * b[0] - z[0][1] * b[1], z[0][0] * b[1] - z[1][0] * b[0]]
        self._det = det
        self.den = _abs2(det)
        self._num = {}
        self._slope = {}
        self._lists = {}

    def _numerator(self, key):
        return (self._nums[1] - self._nums[0]) if key == 'relative' else self._nums[key]

    def num(self, key):
        """|numerator|^2 of output ``key``: 0 (th1), 1 (th2) or 'relative' (th2 - th1)."""
        if key not in self._num:
            self._num[key] = _abs2(self._numerator(key))
        return self._num[key]

    def value(self, key, x):
        """
        |H|^2 at x = (omega/w0)^2, (rad/N)^2 (inf on an undamped resonance).

        Evaluated from the complex numerator and determinant, never negative (the squared
        polynomials can cancel badly where the determinant is small).
        """
        w = np.sqrt(np.asarray(x, dtype=float))
        numerator = np.abs(_horner(self._numerator(key), w)) ** 2
        with np.errstate(divide='ignore'):
            return numerator / np.abs(_horner(self._det, w)) ** 2

    def peak(self, key, x_low, x_high):
        """(x at the largest |H|^2 in [x_low, x_high], that |H|^2, number of interior maxima)."""
        p, q = self.num(key), self.den
        if not np.any(p):
            return x_low, 0.0, 0
        if x_high <= x_low:
            return x_low, float(self.value(key, x_low)), 0
        r = _sub(np.convolve(_der(p), q), np.convolve(p, _der(q)))
        nonzero = np.flatnonzero(r)
        candidates = [x_low, x_high]
        maxima = 0
        if len(nonzero) and nonzero[-1] > 0:
            r = r[:nonzero[-1] + 1]
            dr = _der(r)
            for root in np.roots(r[::-1]):
                x = root.real
                if abs(root.imag) <= _REAL_TOL * max(1.0, abs(x)) and x_low < x < x_high:
                    candidates.append(x)
                    if _horner(dr, x) < 0.0:
                        maxima += 1
        values = self.value(key, candidates)
        best = int(np.argmax(values))
        return candidates[best], float(values[best]), maxima


    def slope(self, key):
        """(r, r') with r = p' q - p q' (same sign as d|H|^2/dx) for output ``key``, cached."""
        if key not in self._slope:
            p, q = self.num(key), self.den
            r = _sub(np.convolve(_der(p), q), np.convolve(p, _der(q)))
            nonzero = np.flatnonzero(r)
            r = r[:nonzero[-1] + 1] if len(nonzero) else r[:1]
            self._slope[key] = (r, _der(r), r.tolist(), _der(r).tolist())
        return self._slope[key][:2]

    def maxima(self, key, x_low, x_high):
        """Ascending x of the interior local maxima of |H|^2 in (x_low, x_high)."""
        r, dr = self.slope(key)
        if len(r) < 2:
            return []
        out = []
        for root in np.roots(r[::-1]):
            x = root.real
            if (abs(root.imag) <= _REAL_TOL * max(1.0, abs(x)) and x_low < x < x_high
                    and _horner(dr, x) < 0.0):
                out.append(float(x))
        return sorted(out)

    def refine(self, key, x, x_low, x_high):
        """The local maximum of |H|^2 next to ``x`` (Newton on r), or None if there is none."""
        self.slope(key)
        r, dr = self._slope[key][2:]
        x = float(x)
        for _ in range(4):
            curvature = _horner_scalar(dr, x)
            if not curvature < 0.0:
                return None
            move = _horner_scalar(r, x) / curvature
            x -= move
            if not x_low < x < x_high:
                return None
            if abs(move) <= 1e-15 * max(1.0, abs(x)):
                break
        return x

    def value_at(self, key, x):
        """:meth:`value` at one x, in plain floats (the local search's inner loop)."""
        if key not in self._lists:
            self._lists[key] = (self._numerator(key).tolist(), self._det.tolist())
        numerator, det = self._lists[key]
        w = math.sqrt(x)
        bottom = abs(_horner_scalar(det, w)) ** 2
        return abs(_horner_scalar(numerator, w)) ** 2 / bottom if bottom > 0.0 else math.inf


def _horner_scalar(coefficients, x):
    """Ascending ``coefficients`` (a list) at one number ``x``."""
    out = 0.0
    for coefficient in reversed(coefficients):
        out = out * x + coefficient
    return out


def _horner(coefficients, x):
    out = np.zeros(np.shape(x), dtype=np.result_type(coefficients, x))
    for coefficient in coefficients[::-1]:
        out = out * x + coefficient
    return out


def _spectrum(crane):
    w0 = _reference_frequency(crane)
    return _Spectrum(linear.linearize_crane(crane), w0), w0


def _payload_key(crane):
    return 1 if crane.reduce().payload_on_body2 else 0


def _payload_peak(crane, band):
    """(peak |H_payload| over band, rad/N; number of interior maxima)."""
    spec, w0 = _spectrum(crane)
    x_low, x_high = (band[0] / w0) ** 2, (band[1] / w0) ** 2
    _, value, maxima = spec.peak(_payload_key(crane), x_low, x_high)
    return math.sqrt(value), maxima


def performance(crane, band=None, force=None):
    """
    Linear response of ``crane`` over a band, at the design force.

    Parameters
    ----------
    crane : Crane
        Any kind (the payload alone gives zero absorber amplitudes).
    band : (float, float), optional
        rad/s; default :data:`DEFAULT_BAND` times Omega = sqrt(g / payload distance).
    force : float or SideForce, optional
        Side-force amplitude, N; default :data:`DESIGN_FORCE_FRACTION` of the suspended weight.

    Returns
    -------
    Performance

    """
    band = _band(crane, band)
    amplitude = _force_amplitude(crane, force)
    spec, w0 = _spectrum(crane)
    x_low, x_high = (band[0] / w0) ** 2, (band[1] / w0) ** 2
    key = _payload_key(crane)
    x_peak, payload, maxima = spec.peak(key, x_low, x_high)
    absorber = spec.peak(1 - key, x_low, x_high)[1]
    relative = spec.peak('relative', x_low, x_high)[1] if crane.reduce().has_body2 else 0.0
    base = _Spectrum(linear.linearize_crane(crane.baseline()), w0)
    baseline = base.peak(0, x_low, x_high)[1]
    payload, absorber = math.sqrt(payload) * amplitude, math.sqrt(absorber) * amplitude
    baseline = math.sqrt(baseline) * amplitude
    return Performance(
        band=band, force=amplitude, peak_frequency=w0 * math.sqrt(x_peak),
        payload_peak=payload, absorber_peak=absorber,
        relative_peak=math.sqrt(relative) * amplitude,
        stroke_ratio=absorber / payload if payload > 0 else math.nan,
        baseline_peak=baseline, reduction=baseline / payload if payload > 0 else math.nan,
        payload_maxima=maxima)


def _result(rule, crane, roots, band, force, objective=math.nan, search='', evaluations=0):
    name, value = _geometry(crane)
    return Tuning(rule=rule, crane=crane, geometry=name, value=value,
                  damping=crane.absorber.damping, roots=tuple(roots),
                  effective_mass_ratio=coupling(crane)[2], objective=objective,
                  performance=performance(crane, band, force), search=search,
                  evaluations=evaluations)


def evaluate(crane, *, band=None, force=None, rule='given'):
    """The crane as it is, as a :class:`Tuning` (rule ``rule``), to compare with tunings."""
    return _result(rule, crane, (), _band(crane, band), force)


def _rule_geometry(crane, rule):
    """(tuned geometry value m, roots in the group, c2 or None) of a Den Hartog rule."""
    name, _ = _geometry(crane)
    groups = crane.groups()
    mu, eta = groups['mu'], groups['eta']
    length = crane.payload.cable_length
    if name == 'arm_length':
        roots = gamma_roots(rule, mu, eta)
        if not roots:
            h2 = crane.absorber.side_arm_length
            limit = eta_limit(mu) if rule == 'paper' else corrected_eta_limit(mu)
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
    return value, roots, den_hartog_d2(coupling(tuned)[2]) * _damping_unit(tuned)


HOLDS = ('c2', 'd2')
"""What a geometry change keeps: the damper's c2 (N m s/rad) or the group d2 = c2/(J Omega)."""


def _mover(crane, hold):
    """A function geometry value -> crane with the absorber moved, damping held per ``hold``."""
    model.check_choice('hold', hold, HOLDS)
    name, _ = _geometry(crane)
    d2 = crane.absorber.damping / _damping_unit(crane)

    def moved(value):
        tuned = crane.with_absorber(**{name: value})
        if hold == 'd2':
            tuned = tuned.with_absorber(damping=d2 * _damping_unit(tuned))
        return tuned
    return moved


def den_hartog_tuning(crane, rule='corrected', *, band=None, force=None, hold='c2'):
    """
    Den Hartog tuning of a physical crane (Case III: h1 with h2 kept; Case II: L2).

    Parameters
    ----------
    crane : Crane
        Case II ('below') or Case III ('tri_pendulum').
    rule : {'corrected', 'paper'}
        'corrected' sets the geometry (b = 1 - eps) and the damping (:func:`den_hartog_d2`);
        'paper' sets only the geometry (Eq 27, raw mu) and keeps the damping.
    band, force : see :func:`performance`.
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
    model.check_choice('rule', rule, RULES)
    moved = _mover(crane, hold)
    value, roots, damping = _rule_geometry(crane, rule)
    tuned = moved(value)
    if damping is not None:
        tuned = tuned.with_absorber(damping=damping)
    return _result(rule, tuned, roots, band, force)


def _geometry_bounds(crane):
    name, _ = _geometry(crane)
    if name == 'arm_length':
        h2 = crane.absorber.side_arm_length
        return h2 * (1.0 + 1e-6), h2 * _GAMMA_BRANCH_END
    length = crane.payload.cable_length
    return length / _CASE2_SPAN, length * _CASE2_SPAN


def _to_search(name, value):
    return value if name == 'arm_length' else math.log(value)


def _from_search(name, u):
    return u if name == 'arm_length' else math.exp(u)


def numerical_optimum(crane, frequency, *, band=None, force=None, hold='c2'):
    """
    The geometry that minimises the payload amplitude at one forcing frequency.

    The damping is kept (``hold``). Case III moves h1 with h2 fixed over the compact branch
    1 < gamma <= 1 + sqrt 3 (an optimum at its end means the arms cannot reach the target);
    Case II searches L2 in [l / 100, 100 l]. This is the paper's Fig 11a (omega = Omega1).

    Parameters
    ----------
    crane : Crane
    frequency : float
        Forcing frequency, rad/s.
    band, force : see :func:`performance` (for the reported performance).
    hold : {'c2', 'd2'}
        Keep the damper's c2 (N m s/rad) or the group d2 = c2/(J Omega) while h1 or L2 moves.

    Returns
    -------
    Tuning
        ``objective`` is the payload amplitude at ``frequency`` and the design force, rad.

    """
    frequency = model.check_positive('frequency', frequency)
    name, _ = _geometry(crane)
    moved = _mover(crane, hold)
    low, high = (_to_search(name, v) for v in _geometry_bounds(crane))
    w0 = _reference_frequency(crane)
    x = (frequency / w0) ** 2
    key = _payload_key(crane)

    def objective(u):
        lm = linear.linearize_crane(moved(_from_search(name, u)))
        return float(_Spectrum(lm, w0).value(key, x))

    grid = np.linspace(low, high, 81)
    values = [objective(u) for u in grid]
    best = int(np.argmin(values))
    lo, hi = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
    found = scipy.optimize.minimize_scalar(objective, bounds=(lo, hi), method='bounded',
                                           options={'xatol': 1e-10 * max(1.0, abs(hi))})
    u = found.x if found.fun <= values[best] else grid[best]
    amplitude = _force_amplitude(crane, force)
    return _result('numerical', moved(_from_search(name, u)), (), band, force,
                   math.sqrt(max(objective(u), 0.0)) * amplitude)


def _start(crane):
    """Corrected Den Hartog geometry and damping, or the branch end when it has no root."""
    try:
        value, _, damping = _rule_geometry(crane, 'corrected')
    except TuningError:
        name, _ = _geometry(crane)
        value = _geometry_bounds(crane)[1] if name == 'arm_length' else crane.absorber.length
        tuned = crane.with_absorber(**{name: value})
        damping = den_hartog_d2(coupling(tuned)[2]) * _damping_unit(tuned)
    return value, damping


_LOCAL_STEP = 1e-4       # finite-difference step of the local search, in its coordinates
_LOCAL_RADIUS = 0.25     # longest step of one local iteration, in the same coordinates
_LOCAL_ITERATIONS = 15   # from a neighbour 3 or 4 are typical
_LOCAL_HALVINGS = 6
_LOCAL_TOL = 1e-7        # converged after an accepted step this short
_LOCAL_NOISE = 1e-13     # increase of the log peak that counts as none (rounding)
_LOCAL_MARGIN = 2.0      # candidates this far (in log |H|^2) below the peak stay out of a step


class _LocalFailure(Exception):
    """The local H-infinity search cannot go on; the global search takes over."""


class _PeakSearch:
    """
    The payload's band peak of log |H|^2 as a function of a point (q, s) of the local
    search: q = h1 / h2 (Case III) or log L2 (Case II), s = log c2.

    Counts the linear models it builds (:attr:`spectra`).
    """

    def __init__(self, crane, band):
        self.crane = crane
        self.name, _ = _geometry(crane)
        self.key = _payload_key(crane)
        self.w0 = _reference_frequency(crane)
        self.x_low, self.x_high = ((b / self.w0) ** 2 for b in band)
        self.side = crane.absorber.side_arm_length if self.name == 'arm_length' else None
        self.spectra = 0

    def point(self, value, damping):
        q = value / self.side if self.side else math.log(value)
        return np.array([q, math.log(damping)])

    def value(self, point):
        """Geometry value of a point, m."""
        return point[0] * self.side if self.side else math.exp(point[0])

    def crane_at(self, point):
        return self.crane.with_absorber(**{self.name: self.value(point),
                                           'damping': math.exp(point[1])})

    def bounds(self, unit):
        """(low, high) corners of the points the global search may reach, too."""
        g_low, g_high = _geometry_bounds(self.crane)
        if self.side:
            g_low, g_high = g_low / self.side, g_high / self.side
        else:
            g_low, g_high = math.log(g_low), math.log(g_high)
        c_low, c_high = (math.log(f * unit) for f in _DAMPING_SPAN)
        return np.array([g_low, c_low]), np.array([g_high, c_high])

    def spectrum(self, point):
        self.spectra += 1
        try:
            return _Spectrum(linear.linearize_crane(self.crane_at(point)), self.w0)
        except (model.ModelError, ValueError, ArithmeticError) as exc:
            raise _LocalFailure(str(exc)) from None

    def candidates(self, spec):
        """Where the band's maximum can be: (x, interior) of the band ends and the maxima."""
        ends = [(self.x_low, False)]
        if self.x_high > self.x_low:
            ends.append((self.x_high, False))
        return ends + [(x, True) for x in spec.maxima(self.key, self.x_low, self.x_high)]

    def level(self, spec, x, interior):
        """log |H|^2 of a candidate (an interior maximum is followed to its new place)."""
        if interior:
            x = spec.refine(self.key, x, self.x_low, self.x_high)
            if x is None:
                raise _LocalFailure('a payload peak vanished within a finite-difference step')
        value = spec.value_at(self.key, x)
        if not (value > 0.0 and math.isfinite(value)):
            raise _LocalFailure(f'payload |H|^2 = {value!r}')
        return math.log(value)

    def levels(self, spec):
        found = self.candidates(spec)
        return found, np.array([self.level(spec, x, interior) for x, interior in found])

    def local_model(self, point, found, levels):
        """
        Gradients and Hessians of every candidate's log |H|^2 at ``point`` (differences
        over a stencil of five more linear models)."""
        h = _LOCAL_STEP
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


def _positive(matrix):
    """A symmetric matrix with its eigenvalues made positive (absolute values, floored)."""
    values, vectors = np.linalg.eigh(0.5 * (matrix + matrix.T))
    values = np.abs(values)
    values = np.maximum(values, 1e-8 * max(1.0, float(np.max(values))))
    return (vectors * values) @ vectors.T


def _minimax_qp(levels, grads, weight, low, high, weights):
    """
    Step of min t + step W step / 2 subject to levels + grads step <= t, low <= step <=
    high (by enumeration of the active sets; W need only be positive along them). A variable
    at its bound stays there while the gradient weighted by ``weights`` pushes outwards.
    Returns (step, multipliers), or None without a minimum."""
    n = len(levels)
    push = weights @ grads
    fixed = {k: 0.0 for k in range(2)
             if (low[k] >= -1e-12 and push[k] > 0.0) or (high[k] <= 1e-12 and push[k] < 0.0)}
    for _ in range(3):
        free = [k for k in range(2) if k not in fixed]
        best = None
        for size in range(1, min(n, len(free) + 1) + 1):
            for active in _subsets(n, size):
                found = _kkt(levels, grads, weight, free, fixed, active)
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
    raise _LocalFailure('the local minimax step leaves the search bounds')


def _subsets(n, size):
    if size == 0:
        yield ()
        return
    for first in range(n):
        for rest in _subsets(n - first - 1, size - 1):
            yield (first,) + tuple(first + 1 + r for r in rest)


def _kkt(levels, grads, weight, free, fixed, active):
    """Solve the QP's optimality conditions for one active set (None if singular)."""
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
    return step, out[nf], out[nf + 1:], _convex(w_ff, g[1:, free] - g[0, free])


def _convex(weight, normals):
    """True if ``weight`` (1x1 or 2x2) is positive on the null space of ``normals``."""
    n = len(weight)
    rank = np.linalg.matrix_rank(normals, 1e-12 * max(1.0, float(np.max(np.abs(normals)))))\
        if normals.size else 0
    if rank >= n:
        return True
    if n == 1:
        return bool(weight[0, 0] > 0.0)
    if rank == 0:
        return bool(weight[0, 0] > 0.0 and np.linalg.det(weight) > 0.0)
    normal = normals[int(np.argmax(np.abs(normals).sum(axis=1)))]
    tangent = np.array([-normal[1], normal[0]])
    return bool(tangent @ weight @ tangent > 0.0)


def _local_hinf(search, start, low, high):
    """
    Minimise the band peak from ``start`` (a point, see :class:`_PeakSearch`): Newton steps
    of the minimax conditions (equal peaks with a stationary weighted sum, a bound, or a
    smooth single peak), each from a quadratic model of every candidate peak, with a
    backtracking line search on the peak. Returns (point, log |H|^2 peak)."""
    point = np.clip(np.asarray(start, dtype=float), low, high)
    spec = search.spectrum(point)
    found, levels = search.levels(spec)
    radius = _LOCAL_RADIUS
    last_kinds, weights = None, None
    for _ in range(_LOCAL_ITERATIONS):
        top = float(np.max(levels))
        keep = np.flatnonzero(levels >= top - _LOCAL_MARGIN)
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
        for _ in range(passes):
            weight = np.tensordot(weights, hessians, axes=1)
            weight = 0.5 * (weight + weight.T)
            found_step = _minimax_qp(levels[keep], grads, weight, low - point, high - point,
                                     weights)
            if found_step is None:
                found_step = _minimax_qp(levels[keep], grads, _positive(weight),
                                         low - point, high - point, weights)
            if found_step is None:
                raise _LocalFailure('no solution of the local minimax step')
            step, weights = found_step
        length = float(np.max(np.abs(step)))
        cut = length > radius
        if cut:
            step *= radius / length
            length = radius
        if length < _LOCAL_TOL:
            return point, top
        for attempt in range(_LOCAL_HALVINGS):
            trial = np.clip(point + step, low, high)
            trial_spec = search.spectrum(trial)
            trial_found, trial_levels = search.levels(trial_spec)
            if np.max(trial_levels) <= top + _LOCAL_NOISE:
                break
            step *= 0.5
            length *= 0.5
        else:
            raise _LocalFailure('no descent along the local minimax step')
        # Trust radius: doubled after a cut step that held, else the step that held.
        radius = min(2.0 * radius, 16.0) if cut and attempt == 0 else max(length, _LOCAL_RADIUS)
        point, found, levels = trial, trial_found, trial_levels
        if length < _LOCAL_TOL:
            return point, float(np.max(levels))
    raise _LocalFailure(f'no convergence in {_LOCAL_ITERATIONS} local iterations')


def _carried(crane, tuned):
    """
    (geometry m, damping N m s/rad) for ``crane``'s length with the tuning of ``tuned`` (the
    same kind at another cable length) carried over in the groups that the optimum keeps
    best: the frequency ratio b / (1 - eps) of the corrected rule and d2 relative to Den
    Hartog's d2. An arm at the end of its branch stays there."""
    name, value = _geometry(tuned)
    _, b, eps = coupling(tuned)
    ratio = b / (1.0 - eps)
    scale = tuned.absorber.damping / _damping_unit(tuned) / den_hartog_d2(eps)
    groups = crane.groups()
    mu, eta = groups['mu'], groups['eta']
    if name == 'length':
        value = crane.payload.cable_length / (ratio * (1.0 - mu))
    else:
        h2 = crane.absorber.side_arm_length
        end = _GAMMA_BRANCH_END
        if value < h2 * end * (1.0 - 1e-9):
            roots = _quadratic_roots(ratio * (1.0 - mu), 2.0 * ratio * mu - eta,
                                     ratio * (2.0 - mu) + eta)
            value = h2 * (min(roots[0], end) if roots else end)
        else:
            value = h2 * end
    low, high = _geometry_bounds(crane)
    moved = crane.with_absorber(**{name: min(max(value, low), high)})
    return (getattr(moved.absorber, name),
            scale * den_hartog_d2(coupling(moved)[2]) * _damping_unit(moved))


def _start_pair(crane, start):
    """(geometry value m, damping N m s/rad) of a ``start`` given as a pair or a tuning."""
    if isinstance(start, Tuning):
        start = start.crane
    if isinstance(start, model.Crane):
        if start.kind != crane.kind:
            raise model.ParameterError('start', start.kind, f'a {crane.kind!r} crane')
        if start.payload.cable_length != crane.payload.cable_length:
            start = _carried(crane, start)
        else:
            name, _ = _geometry(start)
            start = (getattr(start.absorber, name), start.absorber.damping)
    try:
        value, damping = (float(v) for v in start)
    except (TypeError, ValueError):
        raise model.ParameterError('start', start, '(geometry m, damping N m s/rad), a Crane '
                                   'or a Tuning') from None
    return (model.check_positive('start geometry', value),
            model.check_positive('start damping', damping))


def hinf_optimum(crane, band=None, *, force=None, start=None):
    """
    H-infinity optimum: minimise the payload's peak amplitude over a band, jointly in the
    geometry (Case III h1 with h2 kept, Case II L2) and the absorber damping c2.

    Works for both damping conventions and any d1 (numerical on the linear model); the peak
    of each trial is exact (roots of the FRF's derivative), not sampled.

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
    crane : Crane
    band : (float, float), optional
        rad/s; default :data:`DEFAULT_BAND` times Omega.
    force : see :func:`performance`.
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
    band = _band(crane, band)
    amplitude = _force_amplitude(crane, force)
    if start is not None:
        start = _start_pair(crane, start)
    tuned, peak, search, evaluations = _hinf_search(crane, band, start)
    return _result('optimal', tuned, (), band, force, peak * amplitude, search, evaluations)


def _hinf_search(crane, band, start):
    """
    (tuned crane, peak |H_payload| rad/N, 'global' or 'local', FRFs built) of
    :func:`hinf_optimum` over a checked band, ``start`` a checked pair or None."""
    name, _ = _geometry(crane)
    value0, damping0 = _start(crane)
    unit = _damping_unit(crane.with_absorber(**{name: value0}))
    if start is not None:
        search = _PeakSearch(crane, band)
        try:
            point, level = _local_hinf(search, search.point(*start), *search.bounds(unit))
            # A local optimum worse than Den Hartog is on the wrong branch (e.g. an arm held
            # at the end of its branch after the rule has found a root again).
            search.spectra += 1
            rule = crane.with_absorber(**{name: value0, 'damping': damping0})
            if level > 2.0 * math.log(_payload_peak(rule, band)[0]) + 1e-9:
                raise _LocalFailure('a local optimum above the Den Hartog peak')
        except _LocalFailure:
            tuned, peak, _, evaluations = _hinf_search(crane, band, None)
            return tuned, peak, 'global', evaluations + search.spectra
        return search.crane_at(point), math.exp(0.5 * level), 'local', search.spectra
    g_low, g_high = (_to_search(name, v) for v in _geometry_bounds(crane))
    c_low, c_high = (math.log(s * unit) for s in _DAMPING_SPAN)
    count = [0]

    def trial(v):
        return crane.with_absorber(**{name: _from_search(name, v[0]), 'damping': math.exp(v[1])})

    def objective(v):
        count[0] += 1
        return math.log(_payload_peak(trial(v), band)[0])

    v = np.array([_to_search(name, value0), math.log(damping0)])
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


def critical_damping(crane, band=None, *, force=None):
    """
    The absorber damping at which the payload FRF over the band turns from two peaks to one.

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
    band = _band(crane, band)
    name, _ = _geometry(crane)
    unit = _damping_unit(crane)
    low, high = (math.log(s * unit) for s in _DAMPING_SPAN)

    def maxima(log_c):
        return _payload_peak(crane.with_absorber(damping=math.exp(log_c)), band)[1]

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
    return _result('critical', crane.with_absorber(damping=math.exp(high)), (), band, force)


# --------------------------------------------------------------------------------------------
# Retuning while hoisting


@functools.lru_cache(maxsize=256)
def _optimal_cached(crane, band, start=None):
    if isinstance(start, model.Crane):
        start = _start_pair(crane, start)
    return _hinf_search(crane, band, start)[0]


def retune(crane, mode, cable_length=None, *, band=None, start=None):
    """
    The crane with its absorber retuned for a cable length.

    Parameters
    ----------
    crane : Crane
        Case II ('below': the absorber length L2 changes) or Case III ('tri_pendulum': the
        arm mass h1 moves along its arm, h2 is kept).
    mode : {'den_hartog', 'optimal', 'paper_den_hartog'}
        'den_hartog': corrected rule, geometry and damping, closed form (microseconds).
        'optimal': :func:`hinf_optimum` over ``band``: the global search (0.1-1 s) or,
        with ``start``, the local one (a few ms); cached on the exact crane, length, band
        and start, so repeated calls with the same inputs are free.
        'paper_den_hartog': Eq 27 geometry, damping c2 kept.
    cable_length : float, optional
        New cable length l, m; default the crane's.
    band : (float, float), optional
        For 'optimal', rad/s; default :data:`DEFAULT_BAND` times Omega at the new length.
    start : Crane, Tuning or (float, float), optional
        For 'optimal': start of the local search (:func:`hinf_optimum`), best the optimum at
        a neighbouring cable length as a crane (its tuning is carried over to the new length
        in the groups); a pair (geometry m, c2 N m s/rad) is taken as it is. Ignored by the
        other modes.

    Returns
    -------
    Crane

    Raises
    ------
    TuningError
        Not tunable (kind) or no solution at this length (the message names the length and the
        shortest workable one).
    ParameterError
        Invalid mode or length.

    """
    model.check_choice('mode', mode, RETUNE_MODES)
    if cable_length is not None:
        crane = crane.with_payload(cable_length=cable_length)
    if mode == 'optimal':
        if isinstance(start, Tuning):
            start = start.crane
        elif start is not None and not isinstance(start, model.Crane):
            start = _start_pair(crane, start)
        return _optimal_cached(crane, _band(crane, band), start)
    rule = 'paper' if mode == 'paper_den_hartog' else 'corrected'
    value, _, damping = _rule_geometry(crane, rule)
    changes = {_geometry(crane)[0]: value}
    if damping is not None:
        changes['damping'] = damping
    return crane.with_absorber(**changes)


def _frozen(values, dtype=float):
    out = np.array(values, dtype=dtype)
    out.flags.writeable = False
    return out


def schedule(crane, mode, lengths, *, force=None):
    """
    The tuning of :func:`retune` as a function of the cable length.

    Parameters
    ----------
    crane : Crane
    mode : {'den_hartog', 'optimal', 'paper_den_hartog'}
    lengths : array_like
        Cable lengths, m.
    force : see :func:`performance`.

    Returns
    -------
    Schedule
        NaN (and ``feasible`` False) where the mode has no solution.

    """
    model.check_choice('mode', mode, RETUNE_MODES)
    lengths = [model.check_positive('lengths', v) for v in np.atleast_1d(lengths)]
    rows, cranes = [], []
    for length in lengths:
        try:
            tuned = retune(crane, mode, length)
        except TuningError:
            rows.append((math.nan,) * 9 + (False,))
            cranes.append(None)
            continue
        name, value = _geometry(tuned)
        groups = tuned.groups()
        perf = performance(tuned, None, force)
        group = groups['gamma'] if name == 'arm_length' else groups['eta']
        rows.append((value, group, groups['eta'], tuned.absorber.damping, groups['d2'],
                     coupling(tuned)[2], perf.payload_peak, perf.absorber_peak,
                     perf.baseline_peak, True))
        cranes.append(tuned)
    cols = list(zip(*rows)) if rows else [()] * 10
    return Schedule(mode=mode, cable_length=_frozen(lengths), value=_frozen(cols[0]),
                    group=_frozen(cols[1]), eta=_frozen(cols[2]), damping=_frozen(cols[3]),
                    d2=_frozen(cols[4]), effective_mass_ratio=_frozen(cols[5]),
                    payload_peak=_frozen(cols[6]), absorber_peak=_frozen(cols[7]),
                    baseline_peak=_frozen(cols[8]), feasible=_frozen(cols[9], bool),
                    cranes=tuple(cranes))


def replace_groups(crane, **groups):
    """
    A Case III crane with some paper groups changed, the physical scale kept.

    Accepted keys: ``mu``, ``gamma``, ``eta``, ``d1``, ``d2`` (rates in units of Omega1);
    cable length and m + 3M are kept, via :func:`~crane_absorber.model.case3_from_groups`.
    """
    if crane.kind != 'tri_pendulum':
        raise TuningError('absorber.kind', crane.kind, "'tri_pendulum' (Case III)")
    current = crane.groups()
    unknown = set(groups) - {'mu', 'gamma', 'eta', 'd1', 'd2'}
    if unknown:
        raise model.ParameterError('groups', sorted(unknown), 'mu, gamma, eta, d1, d2')
    values = {k: groups.get(k, current[k]) for k in ('mu', 'gamma', 'eta', 'd1', 'd2')}
    out, _ = model.case3_from_groups(
        values['mu'], values['gamma'], values['eta'], d1=values['d1'], d2=values['d2'],
        length=crane.payload.cable_length, total_mass=crane.reduce().hub_mass,
        gravity=crane.gravity, damping_mode=crane.absorber.damping_mode)
    return out


__all__ = ['DEFAULT_BAND', 'DESIGN_FORCE_FRACTION', 'PAPER_D2', 'PAPER_SECTION5',
           'RETUNE_MODES', 'RULES', 'TUNABLE_KINDS', 'Performance', 'Schedule', 'Tuning',
           'TuningError', 'corrected_den_hartog', 'corrected_eta_limit', 'coupling',
           'case3_coupling', 'critical_damping', 'den_hartog_d2', 'den_hartog_tuning',
           'eta_limit', 'evaluate', 'gamma_roots', 'HOLDS', 'hinf_optimum', 'numerical_optimum',
           'paper_den_hartog', 'performance', 'replace_groups', 'retune', 'schedule']
