"""
Every tuning of one crane side by side, and their frequency responses: the library of ``tune``.

:func:`compare_tunings` runs the paper's rule, the corrected rule, the numerical optimum, the
H-infinity optimum and the critical damping of the corrected geometry on one crane, keeping
the reason where one has no solution; :func:`frequency_responses` samples the payload and
absorber FRFs of each for the figure.
"""

from crane_absorber import linear
from crane_absorber.errors import TuningError
from crane_absorber.tuning.hinf import hinf_optimum
from crane_absorber.tuning.numerical import numerical_optimum
from crane_absorber.tuning.results import evaluate, Tuning
from crane_absorber.tuning.rules import critical_damping, den_hartog_tuning

import numpy as np


def compare_tunings(crane, given, band, frequency, force, hold):
    """
    Return [(name, Tuning or the reason it has none)] of every tuning, in table order.

    Parameters
    ----------
    crane : Crane
        Case II or Case III.
    given : bool
        Also evaluate the crane as it is (first row, 'given').
    band : (float, float)
        rad/s.
    frequency : float
        Forcing frequency of the numerical optimum, rad/s.
    force : float
        Design side force, N.
    hold : {'c2', 'd2'}
        What the rows that keep the damping (the paper's rule, the numerical optimum) hold.

    Returns
    -------
    list of (str, Tuning or str)
        'given' (if asked), 'paper', 'corrected', 'numerical', 'optimal', and 'critical'
        (the critical damping at the corrected geometry) when the corrected rule has a
        solution.

    """
    rows = []
    if given:
        rows.append(('given', lambda: evaluate(crane, band=band, force=force)))
    rows += [('paper', lambda: den_hartog_tuning(crane, 'paper', band=band, force=force,
                                                 hold=hold)),
             ('corrected', lambda: den_hartog_tuning(crane, 'corrected', band=band,
                                                     force=force)),
             ('numerical', lambda: numerical_optimum(crane, frequency, band=band,
                                                     force=force, hold=hold)),
             ('optimal', lambda: hinf_optimum(crane, band, force=force))]
    out = [(name, _outcome(make)) for name, make in rows]
    # Critical damping (Figs 12, 13a) at the corrected geometry, when there is one.
    corrected = dict(out).get('corrected')
    if isinstance(corrected, Tuning):
        out.append(('critical', _outcome(
            lambda: critical_damping(corrected.crane, band, force=force))))
    return out


def _outcome(make):
    """Return ``make()``, or the message of the TuningError it raises."""
    try:
        return make()
    except TuningError as exc:
        return str(exc)


def frequency_responses(rows, crane, band, force, points=1201):
    """
    Return (omega / Omega grid, {name: (payload, absorber) amplitudes, rad}) of the tunings.

    ``rows`` as :func:`compare_tunings` returns them (rows without a tuning are left out);
    'baseline' is the payload alone (absorber None). Linear FRFs at ``force`` N over
    ``band`` rad/s, ``points`` frequencies.
    """
    omega = crane.groups()['omega']
    n = np.linspace(band[0] / omega, band[1] / omega, points)
    out = {}
    base = linear.linearize_crane(crane.baseline())
    out['baseline'] = (np.abs(base.payload_frf(n * omega)) * force, None)
    for name, result in rows:
        if isinstance(result, str):
            continue
        lm = linear.linearize_crane(result.crane)
        out[name] = (np.abs(lm.payload_frf(n * omega)) * force,
                     np.abs(lm.absorber_frf(n * omega)) * force)
    return n, out
