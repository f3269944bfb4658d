"""
The absorber designed for an identified crane (``tune --identified``), with its uncertainty.

:func:`measured` reads what ``identify`` wrote (its JSON document, as a dict): the payload's
effective cable length and its 95 % interval, the payload's damping ratio (one mode: the
payload alone) and, with two modes, the payload's own length from the two-mode estimate
(the payload's damping is then not told apart from the absorber's: the user's, or 0). The
payload mass is the user's; with two modes and Case II it may come from the estimated mass
ratio kappa and the absorber's mass, M1 = M2 (1 - kappa) / kappa.

:func:`propagate` carries the identification's intervals (read as normal, sigma = the 95 %
half-width / 1.96) to

- the tuning (geometry and damping of the H-infinity optimum, and the reduction it
  predicts): *linearised*: each input moved by +-sigma, the optimum found again by the local
  search from the nominal one, the central differences combined in quadrature;
- the reduction the nominal design gives on the crane as it may really be: *Monte Carlo*:
  :data:`DRAWS` draws of the inputs (fixed seed: reproducible), the designed absorber kept,
  the reduction of each drawn crane over the same band (in units of its own Omega) at its
  design force; the 2.5 and 97.5 percentiles.
"""

from dataclasses import dataclass, field, replace
import math
from typing import List, Optional

from crane_absorber import model
from crane_absorber.errors import InputError, shown
from crane_absorber.tuning.hinf import hinf_optimum
from crane_absorber.tuning.results import evaluate
from crane_absorber.tuning.spectrum import DESIGN_FORCE_FRACTION
import numpy as np

Z95 = 1.959964
DRAWS = 400


@dataclass
class Measured:
    """What the identification gives the design: values, their sigmas, and where from."""

    length: float
    length_sigma: float
    zeta: Optional[float]
    zeta_sigma: float
    payload_mass: float
    mass_sigma: float
    gravity: float
    source: str
    notes: List[str] = field(default_factory=list)

    def payload_damping(self, length=None, zeta=None, mass=None):
        """c1 = 2 zeta omega0 m L^2 (N m s/rad) of the payload alone, omega0 = sqrt(g / L)."""
        length = self.length if length is None else length
        zeta = (self.zeta or 0.0) if zeta is None else zeta
        mass = self.payload_mass if mass is None else mass
        return 2.0 * zeta * math.sqrt(self.gravity / length) * mass * length ** 2

    def to_dict(self):
        """Return the fields as a JSON-ready dict."""
        return {'cable_length': self.length, 'cable_length_sigma': self.length_sigma,
                'damping_ratio': self.zeta, 'damping_ratio_sigma': self.zeta_sigma,
                'payload_mass': self.payload_mass, 'payload_mass_sigma': self.mass_sigma,
                'payload_damping': self.payload_damping() if self.zeta is not None else None,
                'gravity': self.gravity, 'source': self.source, 'notes': list(self.notes)}


def _number(doc, key, where):
    value = doc.get(key) if isinstance(doc, dict) else None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value):
        raise InputError(f'{where}: {key} = {shown(value)}; a finite number would do (the '
                         'JSON identify writes)')
    return float(value)


def _sigma(doc, key, value, where):
    ci = doc.get(key) if isinstance(doc, dict) else None
    if not (isinstance(ci, list) and len(ci) == 2 and all(
            isinstance(v, (int, float)) and math.isfinite(v) for v in ci)):
        raise InputError(f'{where}: {key} = {shown(ci)}; a 95 % interval [low, high] would do')
    if not ci[0] <= value <= ci[1]:
        raise InputError(f'{where}: {key} = {shown(ci)} does not hold {value:.6g}')
    return (ci[1] - ci[0]) / (2.0 * Z95)


def measured(doc, kind, payload_mass=None, absorber_mass=None, where='the identification'):
    """
    Return the :class:`Measured` inputs of a design from ``identify``'s JSON document.

    Raises
    ------
    InputError
        Not such a document, no cable length, or no payload mass to be had.

    """
    if not isinstance(doc, dict) or not isinstance(doc.get('modes'), list):
        raise InputError(f'{where}: not the JSON identify writes (no "modes" list)')
    detail = doc.get('cable_length_detail')
    detail = detail if isinstance(detail, dict) else {}
    gravity = float(detail.get('gravity') or model.GRAVITY)
    pair = doc.get('two_mode')
    notes = []
    if isinstance(pair, dict):
        length = _number(pair, 'cable_length', where + ' two_mode')
        length_sigma = _sigma(pair, 'cable_length_ci', length, where + ' two_mode')
        zeta, zeta_sigma = None, 0.0
        notes.append("two modes: the payload's own length from the two-mode estimate; its "
                     "damping is not told apart from the absorber's (--payload-damping, "
                     'else 0)')
        source = 'two-mode estimate'
    else:
        length = _number(doc, 'cable_length', where)
        length_sigma = _sigma(doc, 'cable_length_ci', length, where)
        if not doc['modes']:
            raise InputError(f'{where}: no mode')
        mode = doc['modes'][0]
        zeta = _number(mode, 'damping_ratio', where + ' modes[0]')
        zeta_sigma = _sigma(mode, 'damping_ci', zeta, where + ' modes[0]')
        zeta = max(zeta, 0.0)
        source = 'one mode: the payload alone'
    mass_sigma = 0.0
    if payload_mass is None:
        if not isinstance(pair, dict) or kind != 'below' or absorber_mass is None:
            raise InputError(
                '--payload-mass is needed: the record gives the payload mass only with two '
                'modes, Case II (--case 2) and the absorber mass (--absorber-mass), from '
                'the estimated mass ratio')
        kappa = _number(pair, 'mass_ratio', where + ' two_mode')
        k_sigma = _sigma(pair, 'mass_ratio_ci', kappa, where + ' two_mode')
        if not 0.0 < kappa < 1.0:
            raise InputError(f'{where}: two_mode mass_ratio = {kappa:.6g}; between 0 and 1 '
                             'would do')
        payload_mass = absorber_mass * (1.0 - kappa) / kappa
        mass_sigma = absorber_mass * k_sigma / kappa ** 2
        notes.append(f'payload mass {payload_mass:.4g} kg from the mass ratio {kappa:.4g} and '
                     f'the absorber mass {absorber_mass:.4g} kg')
    return Measured(length, length_sigma, zeta, zeta_sigma, float(payload_mass), mass_sigma,
                    gravity, source, notes)


def _crane(crane, length, damping, mass):
    """Return ``crane`` with the payload's length, damping and mass replaced."""
    payload = replace(crane.payload, mass=mass, cable_length=length, damping=damping)
    return replace(crane, payload=payload)


def _design_force(crane):
    return DESIGN_FORCE_FRACTION * crane.reduce().hub_mass * crane.gravity


def _band(crane, band_n):
    omega = crane.groups()['omega']
    return (band_n[0] * omega, band_n[1] * omega)


def _inputs(m, user_damping):
    """Return ``[(name, value, sigma)]`` of the inputs that carry an uncertainty."""
    out = [('cable_length', m.length, m.length_sigma)]
    if m.zeta is not None and user_damping is None:
        out.append(('damping_ratio', m.zeta, m.zeta_sigma))
    out.append(('payload_mass', m.payload_mass, m.mass_sigma))
    return [item for item in out if item[2] > 0.0]


def _drawn(crane, m, values, user_damping):
    length = values.get('cable_length', m.length)
    mass = values.get('payload_mass', m.payload_mass)
    damping = user_damping if user_damping is not None else m.payload_damping(
        length, max(values.get('damping_ratio', m.zeta or 0.0), 0.0), mass)
    return _crane(crane, length, damping, mass)


def propagate(design, m, band_n, user_damping=None, draws=DRAWS, seed=0):
    """
    Return the uncertainty of an H-infinity ``design`` (a Tuning) from the intervals of ``m``.

    ``band_n``: the design band in units of Omega; ``user_damping``: the c1 the user gave
    (then the damping ratio carries no uncertainty). Returns a JSON-ready dict (module
    docstring: what is linearised and what is drawn).
    """
    crane = design.crane
    inputs = _inputs(m, user_damping)
    sums = {'value': 0.0, 'damping': 0.0, 'reduction': 0.0}
    parts = []
    for name, value, sigma in inputs:
        ends = []
        for sign in (-1.0, 1.0):
            moved = _drawn(crane, m, {name: max(value + sign * sigma, 1e-9)}, user_damping)
            tuned = hinf_optimum(moved, _band(moved, band_n), force=_design_force(moved),
                                 start=design)
            ends.append(tuned)
        deltas = {'value': 0.5 * (ends[1].value - ends[0].value),
                  'damping': 0.5 * (ends[1].damping - ends[0].damping),
                  'reduction': 0.5 * (ends[1].performance.reduction
                                      - ends[0].performance.reduction)}
        for key, delta in deltas.items():
            sums[key] += delta ** 2
        parts.append(dict(input=name, sigma=sigma, **deltas))
    rng = np.random.default_rng(seed)
    reductions = []
    for _ in range(draws):
        values = {name: rng.normal(value, sigma) for name, value, sigma in inputs}
        if values.get('cable_length', 1.0) <= 0 or values.get('payload_mass', 1.0) <= 0:
            continue
        drawn = _drawn(crane, m, values, user_damping)
        reductions.append(evaluate(drawn, band=_band(drawn, band_n),
                                   force=_design_force(drawn)).performance.reduction)
    reductions = np.array(reductions)
    lo, mid, hi = (np.percentile(reductions, [2.5, 50.0, 97.5]) if len(reductions)
                   else (math.nan,) * 3)
    return {'method': {'tuning': 'linearised (central differences at +-sigma of each input, '
                                 'the local H-infinity search from the design)',
                       'reduction': f'Monte Carlo, {len(reductions)} draws of the inputs '
                                    '(normal, sigma = 95 % half-width / 1.96, seed '
                                    f'{seed}), the designed absorber kept'},
            'inputs': [{'input': n, 'value': v, 'sigma': s} for n, v, s in inputs],
            'geometry': design.geometry, 'value': design.value,
            'value_sigma': math.sqrt(sums['value']), 'damping': design.damping,
            'damping_sigma': math.sqrt(sums['damping']),
            'reduction': design.performance.reduction,
            'reduction_sigma': math.sqrt(sums['reduction']),
            'reduction_of_the_design': {'median': float(mid), 'low': float(lo),
                                        'high': float(hi)},
            'parts': parts}
