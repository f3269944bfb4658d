"""
The one vocabulary of absorber kinds and the one builder of a crane from loose inputs.

Every part of the package names an absorber arrangement by its **kind** (:data:`KINDS`):

============== ============ ==================================================
kind           paper        arrangement
============== ============ ==================================================
``none``       baseline     the payload alone
``cable``      Case I       an absorber mass clamped on the cable above the payload
``below``      Case II      a pendulum absorber hung below the payload
``tri_pendulum`` Case III   the tri-pendulum on its bearing in the payload cage
============== ============ ==================================================

The kind is what the YAML (``absorber.kind``), the ROS parameters, the library API, the
command line (``--case``) and the docs use. The paper's case numbers are accepted as
aliases on input (``1``/``2``/``3``, ``I``/``II``/``III``, ``0``/``baseline`` for the payload
alone) and turned into the kind by :func:`kind_of`; nothing downstream sees a number.

A crane is built from loose inputs in exactly one of three ways, two of them here:

* :func:`from_groups` -- the paper's nondimensional groups (mu, eta, gamma, n, d1, d2, f1 or
  lam) plus the scale (``length``, ``total_mass``);
* :func:`from_fields` -- flat SI fields as the live settings hold them (``payload.mass``,
  ``absorber.arm_length`` ...);
* :func:`crane_absorber.tuning.physical.from_physical` -- SI values as the study commands
  take them (:data:`PHYSICAL_REQUIRED`, :data:`PHYSICAL_ALLOWED`), with the absorber's free
  geometry chosen by the corrected Den Hartog rule where it is not given: in ``tuning``,
  since that choice is a tuning rule (this core module imports nothing above it).

Each returns ``(crane, force)`` (and ``from_physical`` also the notes of what it chose);
every value is validated once, by the model's own dataclasses.
"""

import inspect
import math

from crane_absorber import dynamics, model
from crane_absorber.errors import check_non_negative, check_range, ParameterError
import numpy as np

KINDS = ('none', 'cable', 'below', 'tri_pendulum')
"""Absorber kinds, in the paper's order (payload alone, Case I, II, III)."""

WITH_ABSORBER = KINDS[1:]
"""The kinds that have an absorber."""

PAPER_CASE = {'none': 'baseline', 'cable': 'I', 'below': 'II', 'tri_pendulum': 'III'}
"""The paper's name of each kind."""

TITLES = {'none': 'payload alone', 'cable': 'Case I (absorber on the cable)',
          'below': 'Case II (absorber below the payload)',
          'tri_pendulum': 'Case III (tri-pendulum)'}
"""One-line description of each kind, for reports and summaries."""

ALIASES = {'0': 'none', 'baseline': 'none', 'payload': 'none',
           '1': 'cable', 'i': 'cable',
           '2': 'below', 'ii': 'below',
           '3': 'tri_pendulum', 'iii': 'tri_pendulum'}
"""Input aliases (case-insensitive): the paper's case numbers, in digits or roman."""

ABSORBER_FIELDS = {
    'none': (),
    'cable': ('mass', 'payload_drop', 'damping', 'damping_mode'),
    'below': ('mass', 'length', 'damping', 'damping_mode'),
    'tri_pendulum': ('arm_mass', 'arm_length', 'side_arm_length', 'damping', 'damping_mode'),
}
"""The absorber fields (settings ``absorber.<field>``) of each kind."""

GEOMETRY_FIELDS = {'cable': ('payload_drop',), 'below': ('length',),
                   'tri_pendulum': ('arm_length', 'side_arm_length')}
"""Absorber lengths, m: what moves when the absorber is re-set or retuned."""

RETUNED_FIELDS = {'below': 'length', 'tri_pendulum': 'arm_length'}
"""The geometry field a retuning rule moves (Case II: L2; Case III: h1, with h2 kept)."""

GROUPS = {
    'none': ('n', 'd1', 'f1'),
    'cable': ('mu', 'eta', 'n', 'd1', 'd2', 'f1', 'lam'),
    'below': ('mu', 'eta', 'n', 'd1', 'd2', 'f1', 'lam'),
    'tri_pendulum': ('mu', 'gamma', 'eta', 'n', 'd1', 'd2', 'f1'),
}
"""The paper groups of each kind. Cases I and II take the force either as the paper's lam
(F = lam M2 L Omega^2) or as f1 = F / (m_t g), the side force as a fraction of the suspended
weight (lam = f1 / mu)."""

SCALE = ('length', 'total_mass')
"""The scale of a crane given in groups: l (m) and m_t (kg)."""

PHYSICAL_REQUIRED = {
    'none': ('payload_mass', 'cable_length'),
    'cable': ('payload_mass', 'cable_length', 'absorber_mass', 'payload_drop'),
    'below': ('payload_mass', 'cable_length', 'absorber_mass'),
    'tri_pendulum': ('payload_mass', 'cable_length', 'arm_mass', 'side_arm_length'),
}
"""SI inputs ``tuning.physical.from_physical`` needs for each kind."""

PHYSICAL_ALLOWED = {
    'none': ('payload_mass', 'cable_length', 'payload_damping', 'force_amplitude',
             'force_frequency'),
    'cable': ('payload_mass', 'cable_length', 'payload_damping', 'absorber_mass',
              'payload_drop', 'absorber_damping', 'force_amplitude', 'force_frequency'),
    'below': ('payload_mass', 'cable_length', 'payload_damping', 'absorber_mass',
              'absorber_length', 'absorber_damping', 'force_amplitude', 'force_frequency'),
    'tri_pendulum': ('payload_mass', 'cable_length', 'payload_damping', 'arm_mass',
                     'arm_length', 'side_arm_length', 'absorber_damping', 'force_amplitude',
                     'force_frequency'),
}
"""SI inputs ``tuning.physical.from_physical`` accepts for each kind."""

DESIGN_FORCE_FRACTION = 0.002
"""Default design side force as a fraction of the suspended weight m_t g (the paper's f1)."""


def kind_of(value, name='absorber.kind'):
    """
    Return the kind named by ``value``: a kind, or one of the paper's aliases.

    Raises
    ------
    ParameterError
        Anything else, naming ``name``, the value and the allowed names.

    """
    if isinstance(value, bool):
        raise ParameterError(name, value, _allowed_kinds())
    text = str(value).strip()
    if text in KINDS:
        return text
    kind = ALIASES.get(text.lower())
    if kind is None:
        raise ParameterError(name, value, _allowed_kinds())
    return kind


def _allowed_kinds():
    return ('one of ' + ', '.join(repr(k) for k in KINDS)
            + " (or the paper's case 0-3 / I-III)")


def absorber_of(kind, **fields):
    """
    Build the absorber of ``kind`` from flat fields (as ROS parameters hold them).

    Unknown fields for the kind are ignored; missing ones take the class default.
    """
    cls = model.ABSORBER_KINDS[kind_of(kind)]
    names = list(cls.__dataclass_fields__)
    return cls(**{k: v for k, v in fields.items() if k in names})


# --------------------------------------------------------------------------------------------
# From the paper's groups


def from_groups(kind, **groups):
    """
    ``(crane, force)`` of ``kind`` from the paper's groups and the scale.

    Parameters
    ----------
    kind : str
        A kind or an alias (:func:`kind_of`).
    **groups
        The kind's groups (:data:`GROUPS`) and the scale ``length`` (m) and ``total_mass``
        (kg, m_t), plus ``damping_mode``, ``direction`` and ``gravity``. Cases I and II accept
        ``f1`` in place of ``lam``; the payload alone takes ``length``/``total_mass`` as its
        cable length and mass and ignores mu, eta, gamma and d2 (so that a map of a case and
        of its baseline can share one set of groups).

    """
    kind = kind_of(kind, 'case')
    g = dict(groups)
    if kind == 'none':
        return model.baseline_from_groups(
            d1=g.get('d1', 0.0), f1=g.get('f1', 0.0), n=g.get('n', 1.0),
            cable_length=g.get('length', 20.0), mass=g.get('total_mass', 1000.0),
            gravity=g.get('gravity', model.GRAVITY),
            direction=g.get('direction', 'follower'))
    if kind in ('cable', 'below'):
        if g.get('f1') is not None:
            if g.get('lam') is not None:
                raise ParameterError('f1', g['f1'], 'either f1 or lam, not both')
            mu = check_range('mu', g.get('mu'), 0.0, 1.0, True, True)
            g['lam'] = check_non_negative('f1', g['f1']) / mu
        g.pop('f1', None)
        g.pop('gamma', None)
        maker = model.case1_from_groups if kind == 'cable' else model.case2_from_groups
        return maker(**g)
    g.pop('lam', None)
    return model.case3_from_groups(**g)


def groups_builder(kind):
    """
    Return ``build(**groups) -> (crane, force)`` of ``kind`` (:func:`from_groups`).

    The builder carries its kind as ``build.case``.
    """
    kind = kind_of(kind, 'case')

    def build(**groups):
        return from_groups(kind, **groups)

    def batch(groups, size):
        return batch_from_groups(kind, groups, size)
    build.case = kind
    build.batch = batch
    return build


# --------------------------------------------------------------------------------------------
# Many points of the paper's groups at once (the maps)


_MAKERS = {'cable': model.case1_from_groups, 'below': model.case2_from_groups,
           'tri_pendulum': model.case3_from_groups}

_SIGNATURES = {kind: {name: parameter.default
                      for name, parameter in inspect.signature(maker).parameters.items()}
               for kind, maker in _MAKERS.items()}
_SIGNATURES['none'] = {'d1': 0.0, 'f1': 0.0, 'n': 1.0, 'length': 20.0, 'total_mass': 1000.0,
                       'gravity': model.GRAVITY, 'direction': 'follower'}
"""Each kind's inputs and their defaults (required: ``inspect.Parameter.empty``)."""

_CHOICES = {'damping_mode': model.DAMPING_MODES, 'direction': model.FORCE_DIRECTIONS}

_EXACT_INT = 2 ** 26
"""An int input up to this size gives the same numbers as its float (its square is exact)."""

_THIRD = 2.0 * math.pi / 3.0


def _points(value, size):
    """Return a numeric input as float64 over the points, or None for one the batch leaves."""
    if isinstance(value, np.ndarray):
        return value if value.dtype == np.float64 and value.shape == (size,) else None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if isinstance(value, int) and abs(value) > _EXACT_INT:
        return None
    return np.full(size, float(value))


def _squared(values):
    """Return ``values ** 2`` element by element as Python computes it (pow, not x * x)."""
    return np.array([v ** 2 for v in values.tolist()], dtype=float).reshape(values.shape)


def _summed(*terms):
    """Return the point-by-point sum of the terms as :func:`model.added` adds them."""
    total = 0.0 + terms[0]
    for term in terms[1:]:
        total = total + term
    return total


def _inputs_of(kind, groups, size):
    """Return the inputs of each point (numbers as arrays, choices as str), or None."""
    known = _SIGNATURES[kind]
    if kind != 'none' and set(groups) - set(known):
        return None                     # the builder raises TypeError: its own path says so
    out = {}
    for name, default in known.items():
        value = groups.get(name, default)
        if value is inspect.Parameter.empty:
            return None
        if name in _CHOICES:
            if not isinstance(value, str) or value not in _CHOICES[name]:
                return None
            out[name] = value
            continue
        out[name] = _points(value, size)
        if out[name] is None:
            return None
    return out


def _params(size, **fields):
    """Return a :class:`dynamics.Params` of 1-D fields over ``size`` points (others 0)."""
    zero = np.zeros(size)
    return dynamics.Params(*(np.asarray(fields[name], dtype=float) if name in fields else zero
                             for name in dynamics.Params._fields))


def batch_from_groups(kind, groups, size):
    """
    Return the parameter sets of ``size`` points of :func:`from_groups` at once, or None.

    The numbers are those of ``dynamics.make_params(crane.reduce(), force)`` (and of the
    crane's baseline) of each point's ``from_groups(kind, **point)``, bit for bit: the same
    operations in the same order (powers and sums as Python does them).

    Parameters
    ----------
    kind : str
        A kind or an alias.
    groups : dict
        The inputs, each a number (held) or a float64 array of ``size`` (one per point), and
        the choices (``damping_mode``, ``direction``).
    size : int
        Points.

    Returns
    -------
    (params, baseline, ok) or None
        ``params`` and ``baseline`` :class:`dynamics.Params` of 1-D fields over the points;
        ``ok``: the points :func:`from_groups` accepts for sure, whose fields hold their
        numbers (the others hold anything: build them one by one, which gives their error).
        None when the inputs are not of a form this takes (build every point one by one).

    """
    kind = kind_of(kind, 'case')
    g = dict(groups)
    if kind in ('cable', 'below'):
        f1 = g.pop('f1', None)
        g.pop('gamma', None)
        if f1 is not None:
            if g.get('lam') is not None:
                return None
            mu, f1 = _points(g.get('mu'), size), _points(f1, size)
            if mu is None or f1 is None:
                return None
            with np.errstate(all='ignore'):
                g['lam'] = f1 / mu
            g['mu'] = mu
            early = np.isfinite(mu) & (mu > 0.0) & (mu < 1.0) & np.isfinite(f1) & (f1 >= 0.0)
        else:
            early = np.ones(size, dtype=bool)
    elif kind == 'tri_pendulum':
        g.pop('lam', None)
    v = _inputs_of(kind, g, size)
    if v is None:
        return None
    with np.errstate(all='ignore'):
        if kind == 'none':
            return _batch_none(v, size)
        if kind == 'tri_pendulum':
            return _batch_case3(v, size)
        params, base, ok = _batch_case12(kind, v, size)
        return params, base, ok & early


def _finite(*values, positive=(), non_negative=()):
    """Return the mask of points where every value is finite and the signs hold."""
    ok = np.ones(np.shape(values[0]), dtype=bool)
    for value in values:
        ok &= np.isfinite(value)
    for value in positive:
        ok &= value > 0.0
    for value in non_negative:
        ok &= value >= 0.0
    return ok


def _batch_none(v, size):
    """:func:`batch_from_groups` of the payload alone (:func:`model.baseline_from_groups`)."""
    d1, f1, n, length, mass, gravity = (v[k] for k in ('d1', 'f1', 'n', 'length',
                                                       'total_mass', 'gravity'))
    omega = np.sqrt(gravity / length)
    c1 = d1 * omega * mass * _squared(length)
    amplitude = f1 * _squared(omega) * mass * length
    frequency = n * omega
    ok = _finite(d1, f1, n, length, mass, gravity, omega, c1, amplitude, frequency,
                 positive=(length, mass, gravity), non_negative=(d1, f1, n, c1, amplitude,
                                                                 frequency))
    common = {'hub_mass': mass, 'inertia': np.ones(size), 'c1': c1, 'relative': np.ones(size),
              'gravity': gravity, 'force_amplitude': amplitude, 'force_frequency': frequency,
              'follower': np.full(size, 1.0 if v['direction'] == 'follower' else 0.0)}
    return (_params(size, length=length, **common),
            _params(size, length=length + 0.0, **common), ok)


def _batch_case12(kind, v, size):
    """:func:`batch_from_groups` of Case I (cable) and Case II (below)."""
    mu, eta, lam, n, d1, d2, length, total_mass, gravity = (
        v[k] for k in ('mu', 'eta', 'lam', 'n', 'd1', 'd2', 'length', 'total_mass', 'gravity'))
    omega = np.sqrt(gravity / length)
    if kind == 'cable':
        drop = length / (1.0 + eta)
        payload_mass, absorber_mass = mu * total_mass, (1.0 - mu) * total_mass
        cable = eta * drop
        body2_mass = payload_mass           # body 2 is the payload
        forced_mass = payload_mass
    else:
        absorber_mass, payload_mass = mu * total_mass, (1.0 - mu) * total_mass
        drop = length / eta
        cable = length
        body2_mass = absorber_mass
        forced_mass = absorber_mass
    drop_squared = _squared(drop)
    c1 = d1 * omega * total_mass * _squared(cable)
    c2 = d2 * omega * body2_mass * drop_squared
    amplitude = lam * _squared(omega) * forced_mass * length
    frequency = n * omega
    ok = _finite(mu, eta, lam, n, d1, d2, length, total_mass, gravity, omega, payload_mass,
                 absorber_mass, drop, cable, c1, c2, amplitude, frequency,
                 positive=(eta, length, total_mass, gravity, payload_mass, absorber_mass,
                           drop, cable),
                 non_negative=(lam, n, d1, d2, c1, c2, amplitude, frequency))
    ok &= (mu > 0.0) & (mu < 1.0)
    on_body2 = kind == 'cable'
    force = {'gravity': gravity, 'force_amplitude': amplitude, 'force_frequency': frequency,
             'follower': np.full(size, 1.0 if v['direction'] == 'follower' else 0.0)}
    params = _params(size, hub_mass=absorber_mass + payload_mass,
                     first_moment=body2_mass * drop, inertia=body2_mass * drop_squared,
                     c1=c1, c2=c2,
                     relative=np.full(size, 1.0 if v['damping_mode'] == 'relative' else 0.0),
                     payload_lever=drop if on_body2 else np.zeros(size),
                     payload_on_body2=np.full(size, 1.0 if on_body2 else 0.0), length=cable,
                     **force)
    base = _params(size, hub_mass=payload_mass, inertia=np.ones(size), c1=c1,
                   relative=np.ones(size), length=cable + (drop if on_body2 else 0.0),
                   **force)
    return params, base, ok


def _batch_case3(v, size):
    """:func:`batch_from_groups` of Case III (:func:`model.case3_from_groups`)."""
    mu, gamma, eta, f1, n, d1, d2, length, total_mass, gravity = (
        v[k] for k in ('mu', 'gamma', 'eta', 'f1', 'n', 'd1', 'd2', 'length', 'total_mass',
                       'gravity'))
    omega = np.sqrt(gravity / length)
    arm_mass = mu * total_mass
    h2 = length / eta
    h1 = gamma * h2
    h1_squared, h2_squared = _squared(h1), _squared(h2)
    inertia = arm_mass * (h1_squared + 2.0 * h2_squared)
    payload_mass = total_mass - 3.0 * arm_mass
    c1 = d1 * omega * total_mass * _squared(length)
    c2 = d2 * omega * inertia
    amplitude = f1 * _squared(omega) * total_mass * length
    frequency = n * omega
    ok = _finite(mu, gamma, eta, f1, n, d1, d2, length, total_mass, gravity, omega, arm_mass,
                 h1, h2, inertia, payload_mass, c1, c2, amplitude, frequency,
                 positive=(eta, length, total_mass, gravity, arm_mass, h1, h2, payload_mass),
                 non_negative=(f1, n, d1, d2, c1, c2, amplitude, frequency))
    ok &= (gamma > 1.0) & (mu > 0.0) & (mu < 1.0 / 3.0) & (h1 > h2)
    # model.reduce_arms of the three arms (h1 at 0, h2 at +-120 deg), term by term.
    lower, upper = arm_mass * h1, arm_mass * h2
    sx = _summed(lower * math.sin(0.0), upper * math.sin(_THIRD), upper * math.sin(-_THIRD))
    sy = _summed(lower * math.cos(0.0), upper * math.cos(_THIRD), upper * math.cos(-_THIRD))
    first_moment = np.array([math.hypot(a, b) for a, b in zip(sx.tolist(), sy.tolist())],
                            dtype=float)
    arms_inertia = _summed(arm_mass * h1_squared, arm_mass * h2_squared,
                           arm_mass * h2_squared)
    force = {'gravity': gravity, 'force_amplitude': amplitude, 'force_frequency': frequency,
             'follower': np.full(size, 1.0 if v['direction'] == 'follower' else 0.0)}
    params = _params(size, hub_mass=payload_mass + 3.0 * arm_mass, first_moment=first_moment,
                     inertia=arms_inertia, c1=c1, c2=c2,
                     relative=np.full(size, 1.0 if v['damping_mode'] == 'relative' else 0.0),
                     length=length, **force)
    base = _params(size, hub_mass=payload_mass, inertia=np.ones(size), c1=c1,
                   relative=np.ones(size), length=length + 0.0, **force)
    return params, base, ok


# --------------------------------------------------------------------------------------------
# From flat SI fields (the live settings)


def from_fields(kind, payload_mass, cable_length, payload_damping=0.0, *, gravity=model.GRAVITY,
                force_amplitude=0.0, force_frequency=1.0, force_phase=0.0,
                force_direction='horizontal', **absorber_fields):
    """
    ``(crane, force)`` from flat SI fields: the payload, the absorber fields, the force.

    ``absorber_fields`` are the kind's :data:`ABSORBER_FIELDS`; those of other kinds are
    ignored (flat settings hold every kind's), and a name that is no kind's field (a typo such
    as ``absorber_mass``) is a :class:`ParameterError` naming it and the kind's fields.
    """
    allowed = ABSORBER_FIELDS[kind_of(kind)]
    known = {f for fields in ABSORBER_FIELDS.values() for f in fields}
    unknown = sorted(set(absorber_fields) - known)
    if unknown:
        raise ParameterError(
            'absorber field', unknown[0], 'a field of the absorber kind {!r}: {}'.format(
                kind_of(kind), ', '.join(allowed) or 'none (the payload alone)'))
    payload = model.Payload(payload_mass, cable_length, payload_damping)
    crane = model.Crane(payload, absorber_of(kind, **absorber_fields), gravity)
    force = model.SideForce(force_amplitude, force_frequency, force_phase, force_direction)
    return crane, force
