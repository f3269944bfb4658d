"""
Stationary random inputs of the crane, as one-sided power spectral densities S(omega).

Wind gusts and, on a ship, the motion of the boom tip in a sea state (the inputs of
:mod:`crane_absorber.studies.broadband`), in units of the input squared per rad/s:

- :class:`WhiteNoise`: band-limited white noise, on either input;
- :class:`DavenportGust`: Davenport's along-wind gust spectrum as a horizontal side force on
  the payload (``'force'``, N);
- :class:`JonswapSea`: a JONSWAP sea state moving the suspension point horizontally
  (``'suspension'``, m/s^2).

Each has ``density(omega)``, ``input``, ``features()`` (where the density changes quickly,
for the quadrature) and ``describe()`` (a JSON-ready summary). Everything in SI.
"""

from dataclasses import dataclass
import functools
import math

from crane_absorber import model
from crane_absorber.errors import check_choice, check_non_negative, check_positive, check_range
import numpy as np

INPUTS = ('force', 'suspension')
"""Inputs of a spectrum: side force on the payload (N) or suspension acceleration (m/s^2)."""

AIR_DENSITY = 1.225
"""Air density at sea level, kg/m^3."""


def _omega_array(omega):
    return np.asarray(omega, dtype=float)


@dataclass(frozen=True)
class WhiteNoise:
    """
    Band-limited white noise: S(omega) = level on [low, high], 0 outside.

    Parameters
    ----------
    level : float
        One-sided power spectral density, input units^2 per rad/s (N^2 s/rad for a force,
        (m/s^2)^2 s/rad for a suspension acceleration).
    low, high : float
        Band edges, rad/s, 0 <= low < high (high may be inf).
    input : {'force', 'suspension'}

    """

    level: float
    low: float = 0.0
    high: float = math.inf
    input: str = 'force'  # noqa: A003 (the spectra's public attribute)

    def __post_init__(self):
        check_non_negative('level', self.level)
        check_non_negative('low', self.low)
        if not (self.high > self.low):
            raise model.ParameterError('high', self.high, f'a number > low = {self.low} rad/s')
        check_choice('input', self.input, INPUTS)

    def density(self, omega):
        """S(omega), input units^2 per rad/s."""
        w = _omega_array(omega)
        return np.where((w >= self.low) & (w <= self.high), self.level, 0.0)

    def features(self):
        """(frequency, width) pairs where the density changes quickly, rad/s."""
        out = [(self.low, 0.0)]
        if math.isfinite(self.high):
            out.append((self.high, 0.0))
        return tuple(out)

    def describe(self):
        return {'spectrum': 'white noise', 'input': self.input, 'level': self.level,
                'band_rad_s': [self.low, self.high]}


@dataclass(frozen=True)
class DavenportGust:
    """
    Davenport's along-wind gust spectrum, acting as a horizontal drag force on the payload.

    Gust velocity, one-sided in cyclic frequency f (Hz)::

        f S_u(f) = 4 kappa U10^2 x^2 / (1 + x^2)^(4/3),    x = L_u f / U10

    whose variance is 6 kappa U10^2. The fluctuating drag of the payload, linearised about the
    mean wind, is F' = rho Cd A U10 u, so S_F = (rho Cd A U10)^2 S_u. The mean drag
    ``mean_force`` only shifts the swing's centre by about mean_force / (m g) and is left out.

    Parameters
    ----------
    mean_wind_speed : float
        U10, mean wind speed at 10 m, m/s.
    drag_area : float
        Cd A of the payload, m^2.
    surface_drag : float
        Davenport's surface drag coefficient kappa (0.005 open country, 0.015-0.05 city).
    length_scale : float
        L_u, m (Davenport: 1200 m).
    air_density : float
        kg/m^3.

    """

    mean_wind_speed: float
    drag_area: float
    surface_drag: float = 0.005
    length_scale: float = 1200.0
    air_density: float = AIR_DENSITY
    input = 'force'  # noqa: A003 (the spectra's public attribute)

    def __post_init__(self):
        check_positive('mean_wind_speed', self.mean_wind_speed)
        check_non_negative('drag_area', self.drag_area)
        check_positive('surface_drag', self.surface_drag)
        check_positive('length_scale', self.length_scale)
        check_positive('air_density', self.air_density)

    @property
    def gust_std(self):
        """Return the standard deviation of the gust velocity, sqrt(6 kappa) U10, m/s."""
        return math.sqrt(6.0 * self.surface_drag) * self.mean_wind_speed

    @property
    def mean_force(self):
        """Mean drag 1/2 rho Cd A U10^2, N (not part of the fluctuating input)."""
        return 0.5 * self.air_density * self.drag_area * self.mean_wind_speed ** 2

    @property
    def force_gain(self):
        """dF/du = rho Cd A U10, N per m/s."""
        return self.air_density * self.drag_area * self.mean_wind_speed

    def velocity_density(self, omega):
        """One-sided gust velocity PSD per rad/s, (m/s)^2 s/rad."""
        w = _omega_array(omega)
        f = w / (2.0 * math.pi)
        u = self.mean_wind_speed
        x = self.length_scale * f / u
        with np.errstate(divide='ignore', invalid='ignore'):
            per_hz = np.where(f > 0.0, 4.0 * self.surface_drag * u * u * x * x
                              / np.power(1.0 + x * x, 4.0 / 3.0) / np.where(f > 0, f, 1.0),
                              0.0)
        return per_hz / (2.0 * math.pi)

    def density(self, omega):
        """One-sided PSD of the fluctuating side force, N^2 s/rad."""
        return self.force_gain ** 2 * self.velocity_density(omega)

    def features(self):
        # The peak of f S_u is at x = sqrt(3): a broad hump, resolved by the log panels.
        return ((2.0 * math.pi * math.sqrt(3.0) * self.mean_wind_speed / self.length_scale,
                 0.0),)

    def describe(self):
        return {'spectrum': 'Davenport gust', 'input': self.input,
                'mean_wind_speed_m_s': self.mean_wind_speed, 'drag_area_m2': self.drag_area,
                'surface_drag': self.surface_drag, 'length_scale_m': self.length_scale,
                'air_density_kg_m3': self.air_density, 'gust_std_m_s': self.gust_std,
                'mean_force_N': self.mean_force}


@functools.lru_cache(maxsize=32)
def _jonswap_scale(enhancement):
    """Integral of the JONSWAP shape over that of Pierson-Moskowitz (omega_p = 1)."""
    from scipy.integrate import quad

    def shape(w, gamma):
        sigma = 0.07 if w <= 1.0 else 0.09
        peak = gamma ** math.exp(-((w - 1.0) ** 2) / (2.0 * sigma * sigma))
        return w ** -5 * math.exp(-1.25 * w ** -4) * peak

    total = 0.0
    edges = (0.2, 0.8, 0.95, 1.0, 1.05, 1.2, 2.0, 5.0, 50.0)
    for a, b in zip(edges[:-1], edges[1:]):
        total += quad(shape, a, b, args=(enhancement,), epsabs=0.0, epsrel=1e-12,
                      limit=200)[0]
    total += quad(shape, 50.0, math.inf, args=(enhancement,), epsabs=0.0, epsrel=1e-12)[0]
    return total * 5.0       # the Pierson-Moskowitz shape integrates to 1/5


@dataclass(frozen=True)
class JonswapSea:
    """
    A JONSWAP sea state moving the suspension point (boom tip) horizontally.

    Wave elevation, one-sided per rad/s, normalised so that 4 sqrt(m0) = Hs::

        S_eta(omega) = (5/16) Hs^2 omega_p^4 omega^-5 exp(-5/4 (omega_p/omega)^4)
                       * gamma^r / C(gamma),     r = exp(-(omega - omega_p)^2 /
                                                         (2 sigma^2 omega_p^2))

    sigma = 0.07 below the peak and 0.09 above, C(gamma) the normalisation (C(1) = 1:
    Pierson-Moskowitz). The boom tip moves horizontally by ``motion_gain`` metres per metre
    of wave elevation (a flat response amplitude operator: a deliberate simplification of
    the ship's roll and sway), so its acceleration has S_a = motion_gain^2 omega^4 S_eta.

    Parameters
    ----------
    significant_height : float
        Hs, m.
    peak_period : float
        Tp, s (omega_p = 2 pi / Tp).
    peak_enhancement : float
        JONSWAP gamma >= 1 (3.3 typical; 1 gives Pierson-Moskowitz).
    motion_gain : float
        Horizontal boom-tip motion per wave elevation, m/m.

    """

    significant_height: float
    peak_period: float
    peak_enhancement: float = 3.3
    motion_gain: float = 0.2
    input = 'suspension'  # noqa: A003 (the spectra's public attribute)

    def __post_init__(self):
        check_non_negative('significant_height', self.significant_height)
        check_positive('peak_period', self.peak_period)
        check_range('peak_enhancement', self.peak_enhancement, 1.0, 20.0)
        check_non_negative('motion_gain', self.motion_gain)

    @property
    def peak_frequency(self):
        """omega_p = 2 pi / Tp, rad/s."""
        return 2.0 * math.pi / self.peak_period

    def elevation_density(self, omega):
        """One-sided wave elevation PSD, m^2 s/rad."""
        w = _omega_array(omega)
        wp = self.peak_frequency
        with np.errstate(divide='ignore', over='ignore', invalid='ignore'):
            safe = np.where(w > 0.0, w, 1.0)
            ratio = wp / safe
            base = (5.0 / 16.0 * self.significant_height ** 2 * wp ** 4 * safe ** -5
                    * np.exp(-1.25 * ratio ** 4))
            sigma = np.where(w <= wp, 0.07, 0.09)
            peak = self.peak_enhancement ** np.exp(-((w - wp) ** 2) / (2.0 * (sigma * wp) ** 2))
        out = base * peak / _jonswap_scale(float(self.peak_enhancement))
        return np.where(w > 0.0, out, 0.0)

    def density(self, omega):
        """One-sided PSD of the suspension point's horizontal acceleration, (m/s^2)^2 s/rad."""
        w = _omega_array(omega)
        return self.motion_gain ** 2 * w ** 4 * self.elevation_density(w)

    def features(self):
        wp = self.peak_frequency
        return ((wp, 0.07 * wp),)

    def describe(self):
        return {'spectrum': 'JONSWAP sea state', 'input': self.input,
                'significant_height_m': self.significant_height,
                'peak_period_s': self.peak_period, 'peak_enhancement': self.peak_enhancement,
                'motion_gain_m_per_m': self.motion_gain}


def check_spectrum(spectrum):
    """Return ``spectrum`` if it has ``density(omega)`` and an ``input`` of :data:`INPUTS`."""
    if not (hasattr(spectrum, 'density') and getattr(spectrum, 'input', None) in INPUTS):
        raise model.ParameterError('spectrum', spectrum,
                                   'a spectrum with density(omega) and input in '
                                   + ', '.join(INPUTS))
    return spectrum


__all__ = ['AIR_DENSITY', 'DavenportGust', 'INPUTS', 'JonswapSea', 'WhiteNoise',
           'check_spectrum']
