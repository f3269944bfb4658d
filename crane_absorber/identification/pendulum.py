"""
What the modes say about the crane: the cable length and the payload-absorber pair.

Cable length. A pendulum of length L swinging at amplitude theta0 has the frequency
omega_a ~ omega0 (1 - theta0^2 / 16), omega0 = sqrt(g / L); so L = g / omega0^2 with
omega0 = omega_a / (1 - theta0^2 / 16).

Two coupled modes. The package's linear model (:func:`crane_absorber.linear.linearize`) of
every absorber kind, in the absolute swing angles (payload 1, absorber 2), has a diagonal
stiffness K (gravity acts on each angle alone) and a coupled mass matrix M. Its frequency
equation det(K - omega^2 M) = 0 is then::

    (1 - kappa) omega^4 - (Omega1^2 + Omega2^2) omega^2 + Omega1^2 Omega2^2 = 0

with Omega1^2 = K11 / M11 (the payload with the absorber held), Omega2^2 = K22 / M22 (the
absorber with the payload held) and kappa = M12^2 / (M11 M22). For the hanging absorber
(Case II: payload M1 on L1, absorber M2 on L2 below it) Omega1^2 = g / L1,
Omega2^2 = g / L2 and kappa = M2 / (M1 + M2), the paper's mu. The two measured frequencies
give S = omega_a^2 + omega_b^2 = (Omega1^2 + Omega2^2) / (1 - kappa) and
P = omega_a^2 omega_b^2 = Omega1^2 Omega2^2 / (1 - kappa): two equations for three
unknowns. One more is needed:

- the absorber's own frequency Omega2 (from its length, which its maker knows):
  Omega1^2 = Omega2^2 P / (S Omega2^2 - P);
- or the payload's Omega1 (a known cable length): Omega2^2 = Omega1^2 P / (S Omega1^2 - P);
- or kappa: Omega1^2, Omega2^2 are the roots of x^2 - S (1 - kappa) x + P (1 - kappa); the
  payload's is taken as the one nearer the dominant mode;
- or nothing: the absorber is assumed tuned (Omega2 = Omega1); kappa is then the largest
  value 1 - 4 P / S^2 that the two frequencies allow (real Omega1^2, Omega2^2 need
  S^2 (1 - kappa)^2 >= 4 P (1 - kappa)): a detuned absorber has less coupling.

In every case kappa = 1 - Omega1^2 Omega2^2 / P and the tuning is Omega2 / Omega1. Intervals
come from the modes' frequency intervals (normal, 4000 draws, fixed seed: reproducible).
"""

import math

from crane_absorber.errors import IdentificationError
from crane_absorber.identification.results import CableLength, TwoMode
import numpy as np

DRAWS = 4000


def small_amplitude(omega, amplitude):
    """omega0 of a pendulum that swings at ``omega`` with amplitude ``amplitude`` (rad)."""
    if amplitude is None:
        return omega
    return omega / (1.0 - amplitude ** 2 / 16.0)


def cable_length(mode, amplitude, gravity):
    """
    Return the :class:`CableLength` of ``mode`` swinging at ``amplitude`` rad (None: uncorrected).

    Raises
    ------
    IdentificationError
        ``amplitude`` beyond 1 rad, where the first-order correction no longer holds.

    """
    if amplitude is not None and not 0.0 <= amplitude <= 1.0:
        raise IdentificationError(f'a swing amplitude of {amplitude:.4g} rad: the '
                                  'finite-amplitude correction holds up to 1 rad (57 deg); '
                                  'a record of a smaller swing would do')
    w0 = small_amplitude(mode.omega, amplitude)
    scale = w0 / mode.omega
    hi_w = 2.0 * math.pi * mode.frequency_ci[1] * scale
    lo_w = 2.0 * math.pi * max(mode.frequency_ci[0], 1e-12) * scale
    return CableLength(gravity / w0 ** 2, (gravity / hi_w ** 2, gravity / lo_w ** 2),
                       mode.frequency, w0 / (2.0 * math.pi), amplitude, gravity)


def _solve(wa2, wb2, known, value, dominant2):
    """Return ``(Omega1^2, Omega2^2)`` arrays for the assumption ``known``."""
    s, p = wa2 + wb2, wa2 * wb2
    with np.errstate(invalid='ignore', divide='ignore'):
        if known == 'absorber_frequency':
            o2 = np.full_like(s, value)
            o1 = o2 * p / (s * o2 - p)
        elif known == 'payload_frequency':
            o1 = np.full_like(s, value)
            o2 = o1 * p / (s * o1 - p)
        elif known == 'mass_ratio':
            half = 0.5 * s * (1.0 - value)
            root = np.sqrt(half ** 2 - p * (1.0 - value))
            up, down = half + root, half - root
            o1 = np.where(np.abs(up - dominant2) < np.abs(down - dominant2), up, down)
            o2 = np.where(o1 == up, down, up)
        else:
            o1 = o2 = 2.0 * p / s
    bad = ~((o1 > 0) & (o2 > 0) & (o1 >= wa2 * (1 - 1e-9)) & (o1 <= wb2 * (1 + 1e-9))
            & (o2 >= wa2 * (1 - 1e-9)) & (o2 <= wb2 * (1 + 1e-9)))
    return np.where(bad, np.nan, o1), np.where(bad, np.nan, o2)


def two_mode(modes, gravity, absorber_frequency=None, payload_frequency=None,
             mass_ratio=None):
    """
    Payload and absorber from two coupled modes (module docstring).

    Parameters
    ----------
    modes : sequence of two Mode
        The pair; ``modes[0]`` the dominant one.
    gravity : float
        g, m/s^2.
    absorber_frequency, payload_frequency : float, optional
        The absorber's Omega2 / 2 pi or the payload's Omega1 / 2 pi, Hz, if known.
    mass_ratio : float, optional
        kappa, if known.

    Returns
    -------
    TwoMode or None
        None when the assumption is inconsistent with the two frequencies (a known
        uncoupled frequency must lie between them).

    Raises
    ------
    IdentificationError
        More than one of the three known values given.

    """
    given = {k: v for k, v in (('absorber_frequency', absorber_frequency),
                               ('payload_frequency', payload_frequency),
                               ('mass_ratio', mass_ratio)) if v is not None}
    if len(given) > 1:
        raise IdentificationError(f'{" and ".join(given)} are both given: one of '
                                  'absorber_frequency, payload_frequency or mass_ratio would '
                                  'do (the other follows from the two modes)')
    known, value = next(iter(given.items())) if given else (None, None)
    if known in ('absorber_frequency', 'payload_frequency'):
        value = (2.0 * math.pi * float(value)) ** 2
    low, high = sorted(modes[:2], key=lambda m: m.frequency)
    dominant2 = modes[0].omega ** 2
    rng = np.random.default_rng(0)
    fa = np.concatenate(([low.frequency], rng.normal(low.frequency, low.frequency_sigma,
                                                     DRAWS)))
    fb = np.concatenate(([high.frequency], rng.normal(high.frequency, high.frequency_sigma,
                                                      DRAWS)))
    wa2, wb2 = (2.0 * math.pi * fa) ** 2, (2.0 * math.pi * fb) ** 2
    o1, o2 = _solve(wa2, wb2, known, value, dominant2)
    kappa = 1.0 - o1 * o2 / (wa2 * wb2)
    largest = 1.0 - 4.0 * wa2 * wb2 / (wa2 + wb2) ** 2
    tuning = np.sqrt(o2 / o1)
    length = gravity / o1
    if not math.isfinite(o1[0]):
        return None

    def ci(values):
        values = values[1:][np.isfinite(values[1:])]
        if len(values) < DRAWS // 2:
            return (math.nan, math.nan)
        return tuple(float(v) for v in np.percentile(values, [2.5, 97.5]))

    if known == 'absorber_frequency':
        assumed = (f"the absorber's own frequency {absorber_frequency:.6g} Hz "
                   '(payload held)')
    elif known == 'payload_frequency':
        assumed = f"the payload's own frequency {payload_frequency:.6g} Hz (absorber held)"
    elif known == 'mass_ratio':
        assumed = (f'the mass ratio {mass_ratio:.6g}; the payload frequency taken as the root '
                   'nearer the dominant mode')
    else:
        assumed = ('the absorber tuned to the payload (Omega2 = Omega1): the mass ratio is '
                   'then the largest the two frequencies allow; give the absorber frequency '
                   '(from its length) to measure the detuning')
    return TwoMode(float(math.sqrt(o1[0]) / (2 * math.pi)),
                   float(math.sqrt(o2[0]) / (2 * math.pi)), float(tuning[0]),
                   float(kappa[0]), float(largest[0]), float(length[0]), ci(tuning), ci(kappa),
                   ci(length), assumed)
