"""
Retuning the absorber as the cable pays out: :func:`retune` and its :func:`schedule`.

While hoisting, the payload's pendulum frequency sqrt(g / l) changes with the cable length
l, and the absorber is retuned by moving its geometry (Case III: the arm mass along its
arm, h1; Case II: the absorber length L2) and its damping, by one of :data:`RETUNE_MODES`.
"""

from dataclasses import dataclass
import functools
import math

from crane_absorber import model
from crane_absorber.errors import check_choice, check_positive, TuningError
from crane_absorber.tuning import hinf
from crane_absorber.tuning.geometry import coupling, tuned_field
from crane_absorber.tuning.results import Tuning
from crane_absorber.tuning.rules import rule_geometry
from crane_absorber.tuning.spectrum import design_band, performance, tuning_input

import numpy as np

RETUNE_MODES = ('den_hartog', 'optimal', 'paper_den_hartog')
"""Modes of :func:`retune`: corrected Den Hartog, H-infinity optimum, the paper's Eq 27."""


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


@functools.lru_cache(maxsize=256)
def cached_optimum(crane, band, start=None):
    """
    Return the crane of the H-infinity optimum over ``band``, cached (256 entries).

    ``start`` is None (the global search), a Crane (carried over by
    :func:`~crane_absorber.tuning.hinf.start_pair`) or a checked pair; the cache key is the
    exact crane, band and start. ``cached_optimum.cache_clear()`` empties it.
    """
    if isinstance(start, model.Crane):
        start = hinf.start_pair(crane, start)
    return hinf.hinf_search(crane, band, start)[0]


def retune(crane, mode, cable_length=None, *, band=None, start=None):
    """
    Return the crane with its absorber retuned for a cable length.

    Parameters
    ----------
    crane : Crane or (Crane, SideForce)
        Case II ('below': the absorber length L2 changes) or Case III ('tri_pendulum': the
        arm mass h1 moves along its arm, h2 is kept); of a pair only the crane is used.
    mode : {'den_hartog', 'optimal', 'paper_den_hartog'}
        'den_hartog': corrected rule, geometry and damping, closed form (microseconds).
        'optimal': :func:`~crane_absorber.tuning.hinf.hinf_optimum` over ``band``: the
        global search (0.1-1 s) or, with ``start``, the local one (a few ms); cached on the
        exact crane, length, band and start, so repeated calls with the same inputs are free.
        'paper_den_hartog': Eq 27 geometry, damping c2 kept.
    cable_length : float, optional
        New cable length l, m; default the crane's.
    band : (float, float), optional
        For 'optimal', rad/s; default DEFAULT_BAND times Omega at the new length.
    start : Crane, Tuning or (float, float), optional
        For 'optimal': start of the local search (:func:`~crane_absorber.tuning.hinf.
        hinf_optimum`), best the optimum at a neighbouring cable length as a crane (its
        tuning is carried over to the new length in the groups); a pair (geometry m, c2
        N m s/rad) is taken as it is. Ignored by the other modes.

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
    crane, _ = tuning_input(crane)
    check_choice('mode', mode, RETUNE_MODES)
    if cable_length is not None:
        crane = crane.with_payload(cable_length=cable_length)
    if mode == 'optimal':
        if isinstance(start, Tuning):
            start = start.crane
        elif start is not None and not isinstance(start, model.Crane):
            start = hinf.start_pair(crane, start)
        return cached_optimum(crane, design_band(crane, band), start)
    rule = 'paper' if mode == 'paper_den_hartog' else 'corrected'
    value, _, damping = rule_geometry(crane, rule)
    changes = {tuned_field(crane)[0]: value}
    if damping is not None:
        changes['damping'] = damping
    return crane.with_absorber(**changes)


def _frozen(values, dtype=float):
    out = np.array(values, dtype=dtype)
    out.flags.writeable = False
    return out


def _schedule_row(tuned, force):
    """Return the :class:`Schedule` entries of one tuned crane, in field order."""
    name, value = tuned_field(tuned)
    groups = tuned.groups()
    perf = performance(tuned, None, force)
    group = groups['gamma'] if name == 'arm_length' else groups['eta']
    return (value, group, groups['eta'], tuned.absorber.damping, groups['d2'],
            coupling(tuned)[2], perf.payload_peak, perf.absorber_peak, perf.baseline_peak,
            True)


def schedule(crane, mode, lengths, *, force=None):
    """
    Return the tuning of :func:`retune` as a function of the cable length.

    Parameters
    ----------
    crane : Crane
        Case II ('below') or Case III ('tri_pendulum'), at any cable length.
    mode : {'den_hartog', 'optimal', 'paper_den_hartog'}
        As :func:`retune`.
    lengths : array_like
        Cable lengths, m.
    force : float or SideForce, optional
        Design force, N, as :func:`~crane_absorber.tuning.spectrum.performance` takes it.

    Returns
    -------
    Schedule
        NaN (and ``feasible`` False) where the mode has no solution.

    """
    crane, force = tuning_input(crane, force)
    check_choice('mode', mode, RETUNE_MODES)
    lengths = [check_positive('lengths', v) for v in np.atleast_1d(lengths)]
    rows, cranes = [], []
    for length in lengths:
        try:
            tuned = retune(crane, mode, length)
        except TuningError:
            rows.append((math.nan,) * 9 + (False,))
            cranes.append(None)
            continue
        rows.append(_schedule_row(tuned, force))
        cranes.append(tuned)
    cols = list(zip(*rows)) if rows else [()] * 10
    return Schedule(mode=mode, cable_length=_frozen(lengths), value=_frozen(cols[0]),
                    group=_frozen(cols[1]), eta=_frozen(cols[2]), damping=_frozen(cols[3]),
                    d2=_frozen(cols[4]), effective_mass_ratio=_frozen(cols[5]),
                    payload_peak=_frozen(cols[6]), absorber_peak=_frozen(cols[7]),
                    baseline_peak=_frozen(cols[8]), feasible=_frozen(cols[9], bool),
                    cranes=tuple(cranes))
