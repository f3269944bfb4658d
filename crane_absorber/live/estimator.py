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

The dominant mode is the payload's own when the absorber couples weakly: the tri-pendulum's
coupling kappa = S^2 / (m_t J) is about 0.002 with the default crane, and the fit finds the
cable length within 1 % (``test/live/test_estimator.py``). A strongly coupled absorber (Case
II, kappa = mu ~ 0.1) splits the sway into two modes about as strong; the second-order fit
then lands between them and the length is biased towards the stronger: the offline
identification (two modes) is the tool for that case.

Variances: the covariance of the fitted coefficients is ``sigma^2 P / (1 + lambda)`` (an
exponentially weighted least-squares fit with forgetting factor lambda, sigma^2 the residual
variance); each output's variance follows by the delta method, the Jacobian by finite
differences of the coefficients. Both are computed by :meth:`SwayEstimator.estimate` only (a
few times a second); :meth:`SwayEstimator.add` costs one bin update and, once a bin, one RLS
update of three coefficients.

Forced response: a harmonic forcing puts a line into the sway that the fit takes for an
undamped mode at the forcing frequency. A pole whose decay time ``1 / (zeta omega)`` exceeds
:data:`FORCED_DECAY` windows is reported as a forced line (:attr:`Estimate.forced`) and the
estimate is then not used (the caller keeps the last one without). A steady harmonic response
carries no information about the crane's own mode: the estimator needs broadband excitation
(wind, operation, a push and its decay) within the window. A crane so lightly damped that its
free mode decays slower than that is reported as forced too.

No ROS in here: the node (``ros/estimator.py``) feeds it and publishes what it returns.
"""

from dataclasses import dataclass
import math

from crane_absorber import errors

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

    Raises
    ------
    ParameterError
        A bin width that is not positive, a window shorter than 20 bins.

    """

    def __init__(self, sample_period=0.5, window=600.0, gravity=9.81):
        """Start with no sample."""
        self.h = errors.check_positive('sample_period', sample_period, 's')
        if not window >= 20.0 * self.h:
            raise errors.ParameterError('window', window,
                                        f'at least 20 sample periods ({20 * self.h:g} s)')
        self.window = float(window)
        self.gravity = errors.check_positive('gravity', gravity, 'm/s^2')
        self.lam = 1.0 - self.h / self.window
        self._arma = _Fit(5)
        self._ar = _Fit(3)
        self.sigma2 = 0.0
        self.power = 0.0
        self.mean = 0.0
        self.weight = 0.0
        self.samples = 0
        self.gaps = 0
        self._y1 = self._y2 = 0.0
        self._e1 = self._e2 = 0.0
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

    def _update(self, y):
        """One step of both fits with the bin mean ``y``."""
        if self._filled < 2:
            self._y2, self._y1 = self._y1, y
            self._filled += 1
            return
        lam = self.lam
        post = self._arma.step((self._y1, self._y2, self._e1, self._e2, 1.0), y, lam)
        self._ar.step((self._y1, self._y2, 1.0), y, lam)
        self.sigma2 = lam * self.sigma2 + (1.0 - lam) * post * post
        self.weight = lam * self.weight + (1.0 - lam)     # 1 - lambda^k: the start's bias
        self.mean = lam * self.mean + (1.0 - lam) * y
        centred = y - self.mean / self.weight
        self.power = lam * self.power + (1.0 - lam) * centred * centred
        self._y2, self._y1 = self._y1, y
        self._e2, self._e1 = self._e1, post
        self.samples += 1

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

    def estimate(self):
        """
        Return the :class:`Estimate` now (:func:`nothing` before :data:`WARM_BINS` bins).

        A few microseconds more than a sample: call it at the publishing rate.
        """
        if self.samples < WARM_BINS:
            return nothing(samples=self.samples)
        fit = self._arma
        a1, a2 = fit.theta[0], fit.theta[1]
        omega, zeta = self._mode(a1, a2)
        if not math.isfinite(omega) and fit is self._arma:   # a nearly noise-free record:
            fit = self._ar                      # the ARMA fit is degenerate, the AR(2) is not
            a1, a2 = fit.theta[0], fit.theta[1]
            omega, zeta = self._mode(a1, a2)
        if not math.isfinite(omega):
            return nothing(samples=self.samples)
        forced = zeta * omega * self.window * FORCED_DECAY < 1.0
        amplitude = math.sqrt(2.0 * max(self.power, 0.0) / self.weight)
        correction = 1.0 - amplitude ** 2 / 16.0 if amplitude < 1.0 else 1.0
        w0 = omega / correction                 # omega_a ~ omega0 (1 - theta0^2 / 16)
        scale = fit.sigma2 / (1.0 + self.lam)
        P = fit.P
        cov = ((P[0][0] * scale, P[0][1] * scale), (P[1][0] * scale, P[1][1] * scale))
        jac = []
        for j in range(2):
            step = max(math.sqrt(max(cov[j][j], 0.0)) * 1e-3, 1e-12)
            shifted = [a1, a2]
            shifted[j] += step
            w, z = self._mode(*shifted)
            jac.append(((w - omega) / step, (z - zeta) / step))

        def variance(k):
            return sum(jac[i][k] * cov[i][j] * jac[j][k] for i in range(2) for j in range(2))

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
