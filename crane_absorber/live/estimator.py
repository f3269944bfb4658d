"""
The online sway estimator: frequency, damping and effective cable length, one sample at a time.

Fed with ``(time, angle)`` samples of a measured payload swing (any rate, any jitter), the
estimator averages them into bins of ``sample_period`` (a boxcar: the anti-alias filter of the
decimation; a short gap holds the last bin, a long one restarts the regression history) and
fits the binned series recursively, by recursive least squares (RLS) with exponential
forgetting (time constant ``window``), with a second-order autoregressive model::

    y_k = a_1 y_{k-1} + a_2 y_{k-2} + b + e_k

``b`` a constant offset (a lean of the crane, an IMU's bias). The poles ``z`` of
``z^2 - a_1 z - a_2`` give the continuous pole ``s = ln z / h``: frequency ``|s|`` and damping
ratio ``-Re s / |s|`` of the dominant mode. The fit sees the frequency of the finite swing,
omega_a ~ omega0 (1 - theta0^2 / 16) with theta0 = sqrt(2) times the RMS of the binned
angle; omega0 = omega_a / (1 - theta0^2 / 16) and the effective pendulum length is
``L = g / omega0^2``.

With an absorber (``modes=2``) the payload's swing holds two coupled modes, split about the
tuning by some sqrt(kappa) each side, and a one-mode fit lands between them (its length then
off by up to a few percent, the sign depending on the tuning). The two-mode estimate uses
what the node knows of the absorber it set up: its own frequency Omega2 and damping with the
payload held, and the coupling kappa (:func:`absorber_coupling`). In absolute angles the
payload's swing under a force on the payload is ``theta1 = N(s) / D(s) F`` with
``N(s) = M22 s^2 + C22 s + K22``, the absorber's own factor (known), and
``D(s) = det(M s^2 + C s + K)`` (both modes). The bins are filtered through the inverse of N
(its discrete poles exp(s h) at the absorber's own roots), which leaves the four poles of D,
fitted by ARMA(4, 4) + offset (AR(4) beside it). With K diagonal (gravity acts on each angle
alone) the product of the four poles' moduli is det K / det M = Omega1^2 Omega2^2 /
(1 - kappa) whatever the damping, so the payload's own frequency is
``Omega1^2 = |s_1|^2 |s_2|^2 (1 - kappa) / Omega2^2`` and ``L = g / Omega1^2``; the damping
ratio reported is that of the mode nearest Omega1. kappa enters as (1 - kappa), about 0.998:
a payload mass 20 % off (which changes kappa by 15 %) moves the length by 0.03 %. The
absorber's values are averaged over the window with the fit's forgetting (a retune counts for
the bins it was in force). Without them the absorber is taken as tuned (Omega1 = Omega2,
kappa ~ 0). A locked absorber leaves one mode: the two-mode fit is then not the right model.

Variances: the covariance of the fitted coefficients is ``sigma^2 P / (1 + lambda)`` (an
exponentially weighted least-squares fit with forgetting factor lambda, sigma^2 the residual
variance); each output's variance follows by the delta method, the Jacobian by finite
differences of the coefficients. Both are computed by :meth:`SwayEstimator.estimate` only (a
few times a second); :meth:`SwayEstimator.add` costs one bin update and, once a bin, one RLS
update of five coefficients (nine with two modes, plain Python: some tens of microseconds).

Forced response: a harmonic forcing puts a line into the sway that the fit takes for an
undamped mode at the forcing frequency. A pole whose decay time ``1 / (zeta omega)`` exceeds
:data:`FORCED_DECAY` windows is reported as a forced line (:attr:`Estimate.forced`) and the
estimate is then not used (the caller keeps the last one without). A steady harmonic response
carries no information about the crane's own mode: the estimator needs broadband excitation
(wind, operation, a push and its decay) within the window. A crane so lightly damped that its
free mode decays slower than that is reported as forced too.

No ROS in here: the node (``ros/estimator.py``) feeds it and publishes what it returns.
"""

import copy
from dataclasses import dataclass
import math

from crane_absorber import errors
import numpy as np

P_START = 1e10
"""Initial diagonal of the RLS matrices P, rad^-2: a prior negligible against 1e-4 rad swings."""

P_LIMIT = 1e14
"""Largest trace of P: without new information P is not inflated further (no wind-up)."""

FORCED_DECAY = 2.0
"""A mode whose decay time exceeds this many windows counts as a forced line."""

GAP_BINS = 4
"""A gap of more than this many empty bins restarts the regression history (not the fit)."""

WARM_BINS = 20
"""Bins fitted before the first estimate."""


class _Fit:
    """One recursive least-squares fit with forgetting, plain Python (a handful of terms)."""

    def __init__(self, size):
        self.n = size
        self.theta = [0.0] * size
        self.P = [[P_START if i == j else 0.0 for j in range(size)] for i in range(size)]
        self.sigma2 = 0.0

    def copy(self):
        """Return an independent duplicate of the fit (its coefficients and P)."""
        other = _Fit.__new__(_Fit)
        other.n, other.theta, other.sigma2 = self.n, list(self.theta), self.sigma2
        other.P = [list(row) for row in self.P]
        return other

    def step(self, phi, y, lam):
        """Update with regressors ``phi`` and value ``y``; return the a-posteriori residual."""
        P, theta, n = self.P, self.theta, self.n
        pphi = [sum(row[j] * phi[j] for j in range(n)) for row in P]
        denominator = lam + sum(phi[i] * pphi[i] for i in range(n))
        prior = y - sum(theta[i] * phi[i] for i in range(n))
        for i in range(n):
            theta[i] += pphi[i] / denominator * prior
        inflate = 1.0 / lam if sum(P[i][i] for i in range(n)) < P_LIMIT else 1.0
        for i in range(n):
            row, g = P[i], pphi[i] / denominator
            for j in range(n):
                row[j] = (row[j] - g * pphi[j]) * inflate
        post = y - sum(theta[i] * phi[i] for i in range(n))
        self.sigma2 = lam * self.sigma2 + (1.0 - lam) * post * post
        return post


@dataclass(frozen=True)
class Estimate:
    """
    What the estimator knows now (every value nan while it has no answer).

    Attributes
    ----------
    frequency : float
        omega0 / 2 pi, Hz: the small-amplitude frequency of the dominant mode.
    damping_ratio : float
        Of that mode.
    cable_length : float
        Effective pendulum length g / omega0^2, m.
    frequency_var, damping_var, cable_length_var : float
        Their variances (delta method), Hz^2, 1 and m^2.
    forced : bool
        A forced line is in the window: the estimate does not describe the crane's mode.
    samples : int
        Bins fitted since the start.
    amplitude : float
        theta0 of the finite-amplitude correction, rad.

    """

    frequency: float
    frequency_var: float
    damping_ratio: float
    damping_var: float
    cable_length: float
    cable_length_var: float
    forced: bool
    samples: int
    amplitude: float

    @property
    def usable(self):
        """Return True for a finite estimate without a forced line."""
        return not self.forced and math.isfinite(self.cable_length)


def nothing(forced=False, samples=0):
    """Return the :class:`Estimate` without an answer."""
    nan = math.nan
    return Estimate(nan, nan, nan, nan, nan, nan, forced, samples, nan)


class SwayEstimator:
    """
    Recursive tracker of a payload swing (module docstring).

    Parameters
    ----------
    sample_period : float
        Bin width h, s (a tenth of the swing period or less, longer than the samples' spacing).
    window : float
        Forgetting time constant, s (several swing periods; lambda = 1 - h / window).
    gravity : float
        m/s^2.
    modes : {1, 2}
        1: one mode, ARMA(2, 2) (a crane without an absorber, or one that couples weakly);
        2: the payload and its absorber, ARMA(4, 4): the payload's own frequency then comes
        from the two coupled modes and the absorber's own frequency (:meth:`set_absorber`).

    Raises
    ------
    ParameterError
        A bin width that is not positive, a window shorter than 20 bins, modes not 1 or 2.

    """

    def __init__(self, sample_period=0.5, window=600.0, gravity=9.81, modes=1):
        """Start with no sample."""
        self.h = errors.check_positive('sample_period', sample_period, 's')
        if not window >= 20.0 * self.h:
            raise errors.ParameterError('window', window,
                                        f'at least 20 sample periods ({20 * self.h:g} s)')
        self.window = float(window)
        self.gravity = errors.check_positive('gravity', gravity, 'm/s^2')
        self.lam = 1.0 - self.h / self.window
        if modes not in (1, 2):
            raise errors.ParameterError('modes', modes, '1 or 2')
        self.modes = modes
        self.order = order = 2 * modes
        self._arma = _Fit(2 * order + 1)
        self._ar = _Fit(order + 1)
        self._absorber = None           # Omega2^2 / (1 - kappa) now, rad^2/s^2
        self._divisor = 0.0             # its average with the fit's forgetting
        self._divisor_weight = 0.0
        self._zero = None               # the absorber's own factor, discrete (n1, n2)
        self._u1 = self._u2 = 0.0       # the bins through its inverse
        self.sigma2 = 0.0
        self.power = 0.0
        self.mean = 0.0
        self.weight = 0.0
        self.samples = 0
        self.gaps = 0
        self._ys = [0.0] * order         # y_{k-1}, y_{k-2}, ...
        self._es = [0.0] * order         # the ARMA fit's residuals, the same way
        self._filled = 0
        self._bin = None
        self._sum = 0.0
        self._count = 0
        self._last_t = -math.inf

    def add(self, t, angle):
        """
        Take one sample (time s, angle rad); return '' or why it was refused.

        Refused: a time or an angle that is not finite, a time not after the last one.
        """
        if not (math.isfinite(t) and math.isfinite(angle)):
            return 'not finite'
        if t <= self._last_t:
            return 'out of order'
        self._last_t = t
        k = math.floor(t / self.h)
        if self._bin is None:
            self._bin = k
        elif k != self._bin:
            self._close(k)
        self._sum += angle
        self._count += 1
        return ''

    def _close(self, k):
        """End the current bin (it has samples); a long gap of empty bins restarts."""
        mean = self._sum / self._count
        skipped = k - self._bin - 1
        self._bin = k
        self._sum = 0.0
        self._count = 0
        self._update(mean)
        if skipped > GAP_BINS:
            self.gaps += 1
            self._filled = 0
            return
        for _ in range(skipped):        # a short gap: the last bin held
            self._update(mean)

    def set_absorber(self, omega2, kappa, zeta2=0.0):
        """
        Take the absorber's own frequency (rad/s), damping ratio and coupling kappa.

        Frequency and damping ratio with the payload held (:func:`absorber_coupling`). What
        a two-mode estimate needs (module docstring): the bins are filtered through the
        inverse of the absorber's own second-order factor, and Omega2^2 / (1 - kappa) is
        averaged over the window with the fit's forgetting, so that a retune (a moving
        absorber mass) counts for the bins it was in force.
        """
        omega2 = errors.check_positive('absorber frequency', omega2, 'rad/s')
        if not 0.0 <= kappa < 1.0:
            raise errors.ParameterError('kappa', kappa, 'a coupling in [0, 1)')
        if not 0.0 <= zeta2 < 1.0:
            raise errors.ParameterError('absorber damping ratio', zeta2, 'in [0, 1)')
        self._absorber = omega2 * omega2 / (1.0 - kappa)
        radius = math.exp(-zeta2 * omega2 * self.h)
        self._zero = (2.0 * radius * math.cos(omega2 * math.sqrt(1.0 - zeta2 ** 2) * self.h),
                      -radius * radius)

    def _update(self, y):
        """One step of both fits with the bin mean ``y``."""
        raw = y
        zero = self._zero
        if zero is not None and self.modes == 2:     # u = y / N(z): only D's poles are left
            y = raw + zero[0] * self._u1 + zero[1] * self._u2
            self._u2, self._u1 = self._u1, y
        ys, es = self._ys, self._es
        if self._filled < self.order:
            ys.insert(0, y)
            ys.pop()
            self._filled += 1
            return
        lam = self.lam
        post = self._arma.step(ys + es + [1.0], y, lam)
        self._ar.step(ys + [1.0], y, lam)
        self.sigma2 = lam * self.sigma2 + (1.0 - lam) * post * post
        self.weight = lam * self.weight + (1.0 - lam)     # 1 - lambda^k: the start's bias
        self.mean = lam * self.mean + (1.0 - lam) * raw
        centred = raw - self.mean / self.weight
        self.power = lam * self.power + (1.0 - lam) * centred * centred
        if self._absorber is not None:
            self._divisor = lam * self._divisor + (1.0 - lam) * self._absorber
            self._divisor_weight = lam * self._divisor_weight + (1.0 - lam)
        ys.insert(0, y)
        ys.pop()
        es.insert(0, post)
        es.pop()
        self.samples += 1

    def snapshot(self):
        """
        Return a copy to estimate from on another thread (the fits copied: microseconds).

        The copy's :meth:`estimate` is that of this estimator now; samples added here later
        do not reach it.
        """
        other = copy.copy(self)
        other._arma, other._ar = self._arma.copy(), self._ar.copy()
        other._ys, other._es = list(self._ys), list(self._es)
        return other

    # -- the estimate ------------------------------------------------------------------------

    def _mode(self, a1, a2):
        """Return (omega, zeta) of the AR(2) coefficients (nan, nan: no oscillating pair)."""
        disc = 0.25 * a1 * a1 + a2
        if disc >= 0.0 or a2 >= 0.0:
            return math.nan, math.nan
        radius = math.sqrt(-a2)
        angle = math.atan2(math.sqrt(-disc), 0.5 * a1)
        sigma = -math.log(radius) / self.h      # decay rate
        omega_d = angle / self.h
        omega = math.hypot(sigma, omega_d)
        return omega, sigma / omega

    def _pairs(self, coefs):
        """Return [(omega, zeta), ...] of the oscillating pole pairs, or None (not ``modes``)."""
        if self.order == 2:
            omega, zeta = self._mode(*coefs)
            return None if not math.isfinite(omega) else [(omega, zeta)]
        roots = np.roots([1.0] + [-a for a in coefs])
        upper = [z for z in roots if z.imag > 1e-12 and abs(z) > 0.0]
        if len(upper) != self.modes:
            return None
        pairs = []
        for z in upper:
            sigma = -math.log(abs(z)) / self.h
            omega = math.hypot(sigma, math.atan2(z.imag, z.real) / self.h)
            pairs.append((omega, sigma / omega))
        return sorted(pairs)

    def _outputs(self, coefs):
        """Return (omega, zeta, pairs): the payload's own frequency and its mode's damping."""
        pairs = self._pairs(coefs)
        if pairs is None:
            return math.nan, math.nan, None
        if len(pairs) == 1:
            return pairs[0][0], pairs[0][1], pairs
        product = (pairs[0][0] * pairs[1][0]) ** 2         # det K / det M, damping or not
        if self._divisor_weight > 0.0:
            divisor = self._divisor / self._divisor_weight     # Omega2^2 / (1 - kappa)
        else:
            divisor = math.sqrt(product)                       # assumed tuned, kappa ~ 0
        omega = math.sqrt(product / divisor)
        nearest = min(pairs, key=lambda pair: abs(pair[0] - omega))
        return omega, nearest[1], pairs

    def estimate(self):
        """
        Return the :class:`Estimate` now (:func:`nothing` before :data:`WARM_BINS` bins).

        A few microseconds more than a sample with one mode (closed-form roots), some
        hundred with two (numpy's roots of a quartic, five times): call it at the publishing
        rate (the node calls it off its timer thread).
        """
        if self.samples < WARM_BINS:
            return nothing(samples=self.samples)
        order = self.order
        fit = self._arma
        coefs = fit.theta[:order]
        omega, zeta, pairs = self._outputs(coefs)
        if pairs is None:                       # a nearly noise-free record: the ARMA fit is
            fit = self._ar                      # degenerate, the AR fit is not
            coefs = fit.theta[:order]
            omega, zeta, pairs = self._outputs(coefs)
        if pairs is None:
            return nothing(samples=self.samples)
        forced = any(z * w * self.window * FORCED_DECAY < 1.0 for w, z in pairs)
        amplitude = math.sqrt(2.0 * max(self.power, 0.0) / self.weight)
        correction = 1.0 - amplitude ** 2 / 16.0 if amplitude < 1.0 else 1.0
        w0 = omega / correction                 # omega_a ~ omega0 (1 - theta0^2 / 16)
        scale = fit.sigma2 / (1.0 + self.lam)
        P = fit.P
        cov = [[P[i][j] * scale for j in range(order)] for i in range(order)]
        jac = []
        for j in range(order):
            step = max(math.sqrt(max(cov[j][j], 0.0)) * 1e-3, 1e-12)
            shifted = list(coefs)
            shifted[j] += step
            w, z, _ = self._outputs(shifted)
            jac.append(((w - omega) / step, (z - zeta) / step))

        def variance(k):
            return sum(jac[i][k] * cov[i][j] * jac[j][k]
                       for i in range(order) for j in range(order))

        w_var = variance(0) / correction ** 2
        two_pi = 2.0 * math.pi
        length = self.gravity / w0 ** 2
        length_var = w_var * (2.0 * self.gravity / w0 ** 3) ** 2
        return Estimate(w0 / two_pi, w_var / two_pi ** 2, zeta, variance(1), length,
                        length_var, forced, self.samples, amplitude)


def imu_angle(x, y, z, w):
    """
    Return the swing angle of an IMU's orientation quaternion: its rotation about its y axis.

    ``atan2(R[0][2], R[2][2])`` of the rotation matrix R: the tilt of the body's z axis in the
    x-z plane (the swing plane of the planar model), rad.
    """
    return math.atan2(2.0 * (x * z + w * y), 1.0 - 2.0 * (x * x + y * y))


def absorber_coupling(crane):
    """
    Return ``(Omega2, kappa, zeta2)`` of a crane: what :meth:`SwayEstimator.set_absorber` takes.

    From the linear model in absolute swing angles (:func:`crane_absorber.linear.linearize`):
    Omega2^2 = K22 / M22 and zeta2 = C22 / (2 sqrt(K22 M22)), the absorber's own frequency
    and damping with the payload held (its geometry and damper alone: the payload's mass and
    cable length do not enter), kappa = M12^2 / (M11 M22), the coupling (about 0.002 for the
    default tri-pendulum; a payload mass 20 % off changes it by 15 %, the payload frequency
    recovered with it by 0.03 %). None without an absorber.
    """
    from crane_absorber import linear

    model = linear.linearize(crane)
    if not model.has_body2:
        return None
    m, c, k = model.mass, model.damping, model.stiffness
    a = 0 if model.payload_on_body2 else 1          # the absorber's angle
    return (math.sqrt(k[a][a] / m[a][a]), m[0][1] ** 2 / (m[0][0] * m[1][1]),
            c[a][a] / (2.0 * math.sqrt(k[a][a] * m[a][a])))


LENGTH_SPREAD = 0.01
"""A measured length is used when its standard deviation is at most this fraction of it."""
MIN_PERIODS = 10.0
"""...and when the bins fitted span at least this many swing periods: the delta-method
variance of a record of one or two periods is optimistic (16 s of a 22 m swing gave
20.3 +- 0.09 m), and a wrong length would retune the absorber away from its crane."""


def usable_length(estimate, sample_period):
    """
    Return the estimate's cable length if it may retune the absorber, else None.

    Usable: no forced line, finite, a standard deviation of at most :data:`LENGTH_SPREAD` of
    the length (about 0.2 m at 20 m), and ``estimate.samples`` bins of ``sample_period`` s
    spanning at least :data:`MIN_PERIODS` periods of the estimated frequency.
    """
    if not estimate.usable:
        return None
    length, var = estimate.cable_length, estimate.cable_length_var
    if not (var >= 0.0 and math.sqrt(var) <= LENGTH_SPREAD * length):
        return None
    if not estimate.samples * sample_period * estimate.frequency >= MIN_PERIODS:
        return None
    return length


def for_settings(settings, kind):
    """
    Return the :class:`SwayEstimator` of the ``estimator.*`` settings for an absorber ``kind``.

    Two modes with an absorber (``kind`` not 'none'), one without.
    """
    return SwayEstimator(settings['estimator.sample_period'], settings['estimator.window'],
                         settings['gravity'], modes=1 if kind == 'none' else 2)
