"""
A crane from SI values, with the absorber's free geometry tuned where it is not given.

The third way of :mod:`crane_absorber.cases` to build a crane from loose inputs, the one the
study commands take: the same tables (:data:`~crane_absorber.cases.PHYSICAL_REQUIRED`,
:data:`~crane_absorber.cases.PHYSICAL_ALLOWED`), with a missing absorber length of Case II or
arm length of Case III chosen by the corrected Den Hartog rule. It lives in ``tuning``, above
the core, because that choice is a tuning rule.
"""

import math

from crane_absorber import cases, model
from crane_absorber.errors import InputError
from crane_absorber.tuning.rules import den_hartog_tuning


def _tuned_default(crane, name):
    """Corrected Den Hartog value of the absorber's geometry field, and its damping."""
    tuned = den_hartog_tuning(crane, 'corrected').crane
    return getattr(tuned.absorber, name), tuned.absorber.damping


def _option(name):
    return '--' + name.replace('_', '-')


def from_physical(kind, values):
    """
    ``(crane, force, notes)`` from SI values, with the free geometry chosen where missing.

    Parameters
    ----------
    kind : str
        A kind or an alias.
    values : dict
        SI inputs by name (:data:`~crane_absorber.cases.PHYSICAL_ALLOWED`),
        ``damping_mode``, ``direction`` and optionally ``n`` (forcing frequency in units of
        Omega, instead of ``force_frequency``). A missing absorber length of Case II or arm
        length of Case III comes from the corrected Den Hartog rule (and its damping with
        it, when that is missing too); a missing force amplitude is
        :data:`~crane_absorber.cases.DESIGN_FORCE_FRACTION` of the suspended weight; a
        missing frequency is the payload's Omega.

    Returns
    -------
    crane : Crane
    force : SideForce
    notes : list of str
        What was chosen for the user.

    Raises
    ------
    InputError
        A required input is missing, or both ``n`` and ``force_frequency`` are given.

    """
    kind = cases.kind_of(kind, 'case')
    v = values
    notes = []
    required = cases.PHYSICAL_REQUIRED[kind]
    for name in required:
        if v.get(name) is None:
            raise InputError(f'missing {_option(name)} (physical units for {cases.TITLES[kind]} '
                             f'need {", ".join(_option(n) for n in required)})')
    payload = model.Payload(v['payload_mass'], v['cable_length'], v.get('payload_damping') or 0.0)
    mode = v.get('damping_mode') or 'absolute'
    c2 = v.get('absorber_damping')
    if kind == 'none':
        crane = model.Crane(payload)
    elif kind == 'cable':
        crane = model.Crane(payload, model.CableAbsorber(v['absorber_mass'], v['payload_drop'],
                                                         c2 or 0.0, mode))
    elif kind == 'below':
        length = v.get('absorber_length')
        start = length if length is not None else v['cable_length']
        crane = model.Crane(payload, model.HangingAbsorber(v['absorber_mass'], start,
                                                           c2 or 0.0, mode))
        if length is None:
            length, tuned_c2 = _tuned_default(crane, 'length')
            notes.append(f'absorber length L2 = {length:.4g} m from the corrected Den Hartog '
                         'rule')
            if c2 is None:
                c2 = tuned_c2
                notes.append(f'absorber damping c2 = {c2:.4g} N m s/rad from Den Hartog')
            crane = crane.with_absorber(length=length, damping=c2)
    else:
        h2 = v['side_arm_length']
        h1 = v.get('arm_length')
        start = h1 if h1 is not None else h2 * (1.0 + math.sqrt(3.0))
        crane = model.Crane(payload, model.TriPendulum(v['arm_mass'], start, h2, c2 or 0.0,
                                                       mode))
        if h1 is None:
            h1, tuned_c2 = _tuned_default(crane, 'arm_length')
            notes.append(f'arm length h1 = {h1:.4g} m from the corrected Den Hartog rule')
            if c2 is None:
                c2 = tuned_c2
                notes.append(f'absorber damping c2 = {c2:.4g} N m s/rad from Den Hartog')
            crane = crane.with_absorber(arm_length=h1, damping=c2)
    omega = crane.groups()['omega']
    amplitude = v.get('force_amplitude')
    if amplitude is None:
        amplitude = cases.DESIGN_FORCE_FRACTION * crane.reduce().hub_mass * crane.gravity
    frequency = v.get('force_frequency')
    if v.get('n') is not None:
        if frequency is not None:
            raise InputError('give --n or --force-frequency, not both')
        frequency = v['n'] * omega
    if frequency is None:
        frequency = omega
    force = model.SideForce(amplitude, frequency, 0.0, v.get('direction') or 'horizontal')
    return crane, force, notes
