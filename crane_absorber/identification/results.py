"""The results of an identification: modes, cable length, the two-mode estimate, the whole."""

from dataclasses import dataclass, field
import math

import numpy as np


def _number(value):
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _pair(values):
    return None if values is None else [_number(v) for v in values]


@dataclass(frozen=True)
class Mode:
    """
    One identified mode.

    Attributes
    ----------
    frequency : float
        Undamped natural frequency |lambda| / (2 pi), Hz.
    damping_ratio : float
        -Re(lambda) / |lambda|.
    amplitude : float
        Free decay: the amplitude at the start of the fit; SSI: sqrt(2) x the mode's RMS
        share of the record (the amplitude of a sine of that variance); in the record's units.
    frequency_ci, damping_ci : (float, float)
        95 % confidence intervals (lo, hi).
    method : str
        ``'free_decay'`` or ``'ssi'``.

    """

    frequency: float
    damping_ratio: float
    amplitude: float
    frequency_ci: tuple
    damping_ci: tuple
    method: str = ''

    @property
    def omega(self):
        """Undamped natural frequency, rad/s."""
        return 2.0 * math.pi * self.frequency

    @property
    def frequency_sigma(self):
        """Return the standard deviation of the frequency implied by its 95 % interval, Hz."""
        return (self.frequency_ci[1] - self.frequency_ci[0]) / (2.0 * 1.959964)

    def to_dict(self):
        """Return the fields as a JSON-ready dict."""
        return {'frequency': _number(self.frequency),
                'damping_ratio': _number(self.damping_ratio),
                'amplitude': _number(self.amplitude),
                'frequency_ci': _pair(self.frequency_ci),
                'damping_ci': _pair(self.damping_ci),
                'method': self.method}


@dataclass(frozen=True)
class CableLength:
    """
    Effective pendulum length of the dominant mode, with its finite-amplitude correction.

    Attributes
    ----------
    length : float
        L = g / omega0^2, m.
    ci : (float, float)
        95 % interval, m (from the frequency's interval).
    frequency : float
        The measured (finite-amplitude) frequency, Hz.
    small_amplitude_frequency : float
        omega0 / (2 pi) = frequency / (1 - theta0^2 / 16), Hz.
    amplitude : float or None
        theta0, rad (None when the record is no angle: no correction).
    gravity : float
        g, m/s^2.

    """

    length: float
    ci: tuple
    frequency: float
    small_amplitude_frequency: float
    amplitude: float
    gravity: float

    def to_dict(self):
        """Return the fields as a JSON-ready dict."""
        return {'length': _number(self.length), 'ci': _pair(self.ci),
                'frequency': _number(self.frequency),
                'small_amplitude_frequency': _number(self.small_amplitude_frequency),
                'amplitude': _number(self.amplitude), 'gravity': _number(self.gravity)}


@dataclass(frozen=True)
class TwoMode:
    """
    Payload and absorber from a pair of coupled modes (see docs/identification.md).

    Attributes
    ----------
    payload_frequency, absorber_frequency : float
        Omega1 / 2 pi (payload, absorber held), Omega2 / 2 pi (absorber, payload held), Hz.
    tuning : float
        Omega2 / Omega1.
    mass_ratio : float
        kappa = M12^2 / (M11 M22); for the hanging absorber (Case II) the absorber's share
        M2 / (M1 + M2).
    largest_mass_ratio : float
        The largest kappa the two frequencies allow (reached at tuning 1), whatever is assumed.
    cable_length : float
        g / Omega1^2, m: the payload's own pendulum length.
    tuning_ci, mass_ratio_ci, cable_length_ci : (float, float)
        95 % intervals, from the modes' frequency intervals.
    assumed : str
        What the estimate takes as known, in words.

    """

    payload_frequency: float
    absorber_frequency: float
    tuning: float
    mass_ratio: float
    largest_mass_ratio: float
    cable_length: float
    tuning_ci: tuple
    mass_ratio_ci: tuple
    cable_length_ci: tuple
    assumed: str

    def to_dict(self):
        """Return the fields as a JSON-ready dict."""
        out = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            out[name] = (value if isinstance(value, str) else
                         _pair(value) if isinstance(value, tuple) else _number(value))
        return out


@dataclass(frozen=True)
class Identification:
    """
    What :func:`crane_absorber.identification.identify` found in a record.

    Attributes
    ----------
    modes : list of Mode
        By decreasing amplitude.
    harmonics : list of Harmonic
        Forced lines (never among the modes).
    cable_length : CableLength or None
        Of the dominant mode (None without a mode).
    two_mode : TwoMode or None
        When two modes are found.
    method : str
        ``'free_decay'`` or ``'ssi'``.
    reason : str
        Why this method (the automatic choice, or 'asked for').
    notes : list of str
        Repairs and other remarks (resampling, decimation, the part of the record used).
    rate : float
        Sampling rate the methods worked at, Hz (after decimation).
    spectrum : dict
        ``{'frequency': ndarray (Hz), 'psd': ndarray (units^2/Hz)}`` of the record.
    stabilisation : dict or None
        SSI: ``{'order', 'frequency', 'damping_ratio', 'stable'}`` flat arrays, one entry a
        pole (positive frequency) per model order; None for the free decay.
    fit : dict or None
        Free decay: ``{'time', 'values', 'model'}`` arrays of the span fitted.

    """

    modes: list
    harmonics: list
    cable_length: CableLength
    two_mode: TwoMode
    method: str
    reason: str
    notes: list = field(default_factory=list)
    rate: float = math.nan
    spectrum: dict = field(default_factory=dict)
    stabilisation: dict = None
    fit: dict = None

    def to_dict(self, arrays=False):
        """
        Return a JSON-ready dict: ``{"modes": [{"frequency": ..., ...}], "cable_length": ...}``.

        ``cable_length`` is the length in m (or None), its detail under
        ``cable_length_detail``; ``arrays=True`` adds the spectrum and the stabilisation
        diagram as lists.
        """
        out = {'modes': [m.to_dict() for m in self.modes],
               'harmonics': [h.to_dict() for h in self.harmonics],
               'cable_length': None if self.cable_length is None else
               _number(self.cable_length.length),
               'cable_length_ci': None if self.cable_length is None else
               _pair(self.cable_length.ci),
               'cable_length_detail': None if self.cable_length is None else
               self.cable_length.to_dict(),
               'two_mode': None if self.two_mode is None else self.two_mode.to_dict(),
               'method': self.method, 'reason': self.reason, 'notes': list(self.notes),
               'rate': _number(self.rate)}
        if arrays:
            out['spectrum'] = {k: np.asarray(v, dtype=float).tolist()
                               for k, v in self.spectrum.items()}
            out['stabilisation'] = None if self.stabilisation is None else {
                k: np.asarray(v).tolist() for k, v in self.stabilisation.items()}
        return out
