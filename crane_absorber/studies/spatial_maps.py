"""
Maps of the spatial crane: the steady swing over two inputs, spatial ones among them.

A spatial map is a map (:mod:`crane_absorber.studies.maps`: the same grid, chunks, execution
layer, sinks and CSV) whose points are spatial cranes (:mod:`crane_absorber.spatial`): the
planar builder's ``(crane, force)`` of the point, in space with the spatial inputs
(:data:`SPATIAL_INPUTS`, each an axis or held):

- ``wind_heading_deg``: the heading of the side force in the horizontal plane, degrees from
  the trolley axis x towards y (default 0);
- ``absorber_heading_deg``: the heading of the tri-pendulum unit's plane, degrees (default 0;
  a tri-pendulum or arms only);
- ``second_unit``: 0 or 1, a second identical unit at the heading + 90 degrees (default 0; a
  tri-pendulum or arms only);
- ``follower``: 0 (a horizontal force) or 1 (a follower force); default the builder's force.

Each point gives the payload's amplitude radially (its largest swing angle from the
vertical: ``payload``, ``linear_payload``) and per axis (``payload_x``, ``payload_y`` and
their linear twins: the swing along x is the angle th, the planar model's; along y the asin
of the cable direction's y component), the absorber's (as :func:`crane_absorber.spatial.
steady.steady_amplitudes`) and the second unit's, and the payload alone's linear radial
amplitude (``baseline``). A linear amplitude is of the linearised spatial model's harmonic
orbit: its semi-major axis radially (the largest swing over a period), the moduli of the two
angles' complex amplitudes per axis. At heading 0 without a second unit the map is the
planar one: ``payload_x`` is the planar map's ``payload`` to rounding (the spatial equations
round differently), ``payload`` the same to the crest interpolation (of sin^2 of the swing
angle instead of the angle, of order (2 pi / steps per period)^4 / 384 of the amplitude).
The radial amplitude is never below an axis's: the swing angle is at least the swing along
each axis at every instant, so of the estimates the largest is taken.

The chunk functions (the planar scan, :func:`crane_absorber.studies.maps.scan_chunk`, and
:func:`spatial_map_chunk`) travel to a cluster's workers by name. No matplotlib, no rclpy.
"""

from dataclasses import dataclass
import math
import time

from crane_absorber import execution
from crane_absorber.errors import check_choice, check_finite, check_positive
from crane_absorber.errors import CraneAbsorberError, DivergenceError, ParameterError
from crane_absorber.spatial import model as spatial_model
from crane_absorber.spatial import steady as spatial_steady
from crane_absorber.studies import maps, steady
from crane_absorber.studies.map_chunks import MapChunks, MapPart, MapSettings
from crane_absorber.studies.map_grid import _count, _describe, map_grid, REJECTED
from crane_absorber.studies.map_summary import MapArrays, MapPreview
from crane_absorber.studies.map_summary import MapResult
import numpy as np

SPATIAL_INPUTS = ('wind_heading_deg', 'absorber_heading_deg', 'second_unit', 'follower')
"""The inputs a spatial map adds to the planar ones (axes or held)."""

UNIT_INPUTS = ('absorber_heading_deg', 'second_unit')
"""Spatial inputs of a tri-pendulum unit: only for the kinds of ``spatial.model.UNIT_KINDS``."""

FLAG_INPUTS = ('second_unit', 'follower')
"""Spatial inputs that are 0 or 1."""

MEASURES = ('radial', 'x', 'y')
"""The payload amplitudes of a spatial map: radial, along x, along y."""

COST_FACTOR = 10.0
"""
A spatial RK4 step of a map point over a planar one, an order of magnitude for the estimate
(twice the angles, the 4x4 mass matrix and the per-axis trackers: about 5-20x measured).
"""


def is_spatial(names):
    """Return True when any of ``names`` is a spatial input (:data:`SPATIAL_INPUTS`)."""
    return any(name in SPATIAL_INPUTS for name in names)


def check_spatial(kind, axes, held):
    """
    Check the spatial inputs of a map before anything runs (one error for the first bad one).

    Parameters
    ----------
    kind : str or None
        The absorber kind of the builder ('' or None: not known, checked at each point).
    axes : dict
        Axis name -> values (the spatial ones are checked).
    held : dict
        Held input name -> value.

    Raises
    ------
    ParameterError
        A heading that is not finite, a flag other than 0 or 1, a unit input on a kind
        without a unit.

    """
    given = {n: v for n, v in list(axes.items()) + list(held.items()) if n in SPATIAL_INPUTS}
    for name, value in given.items():
        values = np.atleast_1d(np.asarray(value, dtype=float))
        value = values.tolist() if values.size > 1 else float(values[0])
        if not np.all(np.isfinite(values)):
            raise ParameterError(name, value, 'finite values (degrees)' if 'heading' in name
                                 else '0 or 1')
        if name in FLAG_INPUTS and not np.all((values == 0.0) | (values == 1.0)):
            raise ParameterError(name, value, '0 or 1')
        given[name] = value
    units = [n for n in given if n in UNIT_INPUTS]
    if kind and units and kind not in spatial_model.UNIT_KINDS:
        raise ParameterError(units[0], given[units[0]],
                             f'no {units[0]} for absorber kind {kind!r}: it applies to a '
                             f'unit in a plane ({", ".join(spatial_model.UNIT_KINDS)}); the '
                             'other kinds swing alike in every heading')


class PlanarPart:
    """
    The planar builder of a spatial map, called with the spatial inputs left out.

    So that the planar scan of a map (:func:`crane_absorber.studies.maps.scan_grid`, the
    builder's ``batch`` included) runs unchanged on a spatial map's grid.
    """

    def __init__(self, planar):
        self.planar = planar
        self.case = getattr(planar, 'case', '')
        if getattr(planar, 'batch', None) is not None:
            self.batch = self._batch
        if getattr(planar, 'spatial_batch', None) is not None:
            self.spatial_batch = planar.spatial_batch

    def __call__(self, **inputs):
        """Return ``planar(**inputs)`` without the spatial inputs: ``(crane, force)``."""
        return self.planar(**_planar_inputs(inputs))

    def _batch(self, inputs, size):
        return self.planar.batch(_planar_inputs(inputs), size)


def _planar_inputs(inputs):
    return {k: v for k, v in inputs.items() if k not in SPATIAL_INPUTS}


@dataclass(frozen=True)
class SpatialMapPart(MapPart):
    """A chunk's results of a spatial map (:class:`MapPart` and the per-axis fields)."""

    linear_payload_x: object = None
    linear_payload_y: object = None
    payload_x: object = None
    payload_y: object = None
    linear_second_absorber: object = None
    second_absorber: object = None

    FIELDS = MapPart.FIELDS + ('linear_payload_x', 'linear_payload_y', 'payload_x',
                               'payload_y', 'linear_second_absorber', 'second_absorber')


@dataclass(frozen=True)
class SpatialMapResult(MapResult):
    """
    A spatial map (:class:`MapResult`; the payload's fields are its radial amplitudes).

    Attributes
    ----------
    linear_payload_x, linear_payload_y, payload_x, payload_y : ndarray or None
        The payload's amplitude along x and along y, linear and nonlinear, rad.
    linear_second_absorber, second_absorber : ndarray or None
        The second unit's (0 without one), rad.

    """

    linear_payload_x: np.ndarray = None
    linear_payload_y: np.ndarray = None
    payload_x: np.ndarray = None
    payload_y: np.ndarray = None
    linear_second_absorber: np.ndarray = None
    second_absorber: np.ndarray = None

    FIELDS = SpatialMapPart.FIELDS

    def measure(self, which='radial'):
        """Return the map with ``payload`` and ``linear_payload`` of one of :data:`MEASURES`."""
        check_choice('measure', which, MEASURES)
        if which == 'radial':
            return self
        import dataclasses

        return dataclasses.replace(self, payload=getattr(self, 'payload_' + which),
                                   linear_payload=getattr(self, 'linear_payload_' + which),
                                   best_known={})


START_STATES = ('linear', 'rest')
"""Where the nonlinear points start: the linear steady state (the default), or at rest."""


@dataclass(frozen=True)
class SpatialMapSettings(MapSettings):
    """
    :class:`MapSettings` of a spatial map and its start.

    ``start`` (:data:`START_STATES`) and ``lateral_start``, an angle (rad) added to the
    cable's out-of-plane angle ps1 of every point at the start (not of the pacer): a
    disturbance that lets a swing in one plane leave it.
    """

    start: str = 'linear'
    lateral_start: float = 0.0


class SpatialMapArrays(MapArrays):
    """:class:`MapArrays` of a spatial map."""

    part_type = SpatialMapPart
    result_type = SpatialMapResult


class SpatialMapPreview(MapPreview):
    """:class:`MapPreview` of a spatial map."""

    part_type = SpatialMapPart
    result_type = SpatialMapResult


# --------------------------------------------------------------------------------------------
# The points


def _spatial(crane, force, spatial, memo, baseline):
    """
    Return the SpatialParams of a point and of its payload alone (memo: by crane).

    ``crane`` is a :class:`~crane_absorber.model.Crane`, or a spatial crane itself (a
    :class:`~crane_absorber.spatial.model.SpatialParams`: its unit headings and second unit
    are its own, and a map of such points has no baseline), forced by ``force``.
    """
    heading = math.radians(spatial.get('absorber_heading_deg', 0.0))
    second = bool(spatial.get('second_unit', 0.0))
    key = (crane, heading, second)
    made = memo.get(key)
    if made is None and isinstance(crane, spatial_model.SpatialParams):
        given = [n for n in UNIT_INPUTS if n in spatial]
        if given or baseline:
            name = given[0] if given else 'baseline'
            raise ParameterError(name, spatial[name] if given else baseline,
                                 'none for a builder of spatial cranes (its units are its '
                                 'own; no payload alone to compare with)')
        made = (crane, None)
        memo[key] = made
    if made is None:
        made = (spatial_model.make_params(crane, heading=heading, second_unit=second),
                spatial_model.make_params(crane.baseline()) if baseline else None)
        memo[key] = made
    follower = spatial.get('follower', 1.0 if force.direction == 'follower' else 0.0)
    forcing = {'force_amplitude': float(force.amplitude),
               'force_frequency': float(force.frequency), 'force_phase': float(force.phase),
               'follower': float(follower),
               'force_heading': math.radians(spatial.get('wind_heading_deg', 0.0))}
    return (made[0]._replace(**forcing),
            None if made[1] is None else made[1]._replace(**forcing))


def build_spatial_points(grid, start, stop):
    """
    Build the points ``start .. stop - 1`` of a spatial map (what a chunk computes).

    Returns ``(valid, reasons, params, baseline)``: the points the builders accepted, the
    rejection texts and counts, and the stacked SpatialParams of the valid points (and of
    their payloads alone; None without ``grid.baseline`` or without a valid point).

    A builder with ``spatial_batch(inputs, size, baseline)`` builds them all at once (the
    inputs as arrays over the points, the spatial ones too) and returns the same four: the
    numbers of its points one by one (so a map of many linear points is not a Python loop).
    """
    size = stop - start
    batch = getattr(grid.builder, 'spatial_batch', None)
    if batch is not None:
        xs, ys = grid.axis_values(start, stop)
        inputs = dict(grid.fixed)
        inputs.update({grid.x_name: xs, grid.y_name: ys})
        return batch(inputs, size, grid.baseline)
    valid = np.zeros(size, dtype=bool)
    reasons, points, bases, memo = {}, [], [], {}
    for k in range(size):
        inputs = steady._point_inputs(grid.fixed, grid.point(start + k))
        spatial = {n: float(inputs[n]) for n in SPATIAL_INPUTS if n in inputs}
        try:
            crane, force = grid.builder(**inputs)
            params, base = _spatial(crane, force, spatial, memo, grid.baseline)
        except REJECTED as exc:
            _count(reasons, str(exc))
            continue
        valid[k] = True
        points.append(params)
        bases.append(base)
    if not points:
        return valid, reasons, None, None
    return (valid, reasons, spatial_model.stack_params(points),
            spatial_model.stack_params(bases) if grid.baseline else None)


# --------------------------------------------------------------------------------------------
# The amplitudes

_FORCING = ('force_amplitude', 'force_frequency', 'force_phase', 'follower', 'force_heading')
_SCALARS = ('spherical', 'moving')


_ONE_CRANE = {}
"""Linearisations of the one-crane chunks seen in this process, by crane (at most 64)."""


def _linearised(params):
    """Return M, C, K, B of every crane of a flat batch, each distinct crane linearised once."""
    size = steady.batch_shape(params)[0]
    names = [f for f in spatial_model.SpatialParams._fields
             if f not in _FORCING and f not in _SCALARS]
    rows = np.stack([np.broadcast_to(np.asarray(getattr(params, f), dtype=float), (size,))
                     for f in names], axis=1)
    one = bool(np.all(rows == rows[:1]))
    key = (rows[0].tobytes(),) + tuple(float(getattr(params, f)) for f in _SCALARS)
    if one and key in _ONE_CRANE:       # the same one-crane batch as before: its numbers
        return [np.broadcast_to(part, (size,) + part.shape[1:]) for part in _ONE_CRANE[key]]
    if one:                             # one crane under many forcings (no sort)
        distinct, inverse = rows[:1], np.zeros(size, dtype=int)
    else:
        distinct, inverse = np.unique(rows, axis=0, return_inverse=True)
    fields = dict(zip(names, distinct.T))
    fields.update({f: np.zeros(distinct.shape[0]) for f in _FORCING})
    fields.update({f: getattr(params, f) for f in _SCALARS})
    parts = spatial_steady.linearized_batch(spatial_model.SpatialParams(**fields))
    if one:
        if len(_ONE_CRANE) >= 64:
            _ONE_CRANE.clear()
        _ONE_CRANE[key] = parts
    inverse = np.ravel(inverse)
    return [part[inverse] for part in parts]


def _orbit(a, b):
    """Return the semi-major axis of the orbit (Im(a e^{iwt}), Im(b e^{iwt})), a, b complex."""
    uu = a.real ** 2 + b.real ** 2
    vv = a.imag ** 2 + b.imag ** 2
    uv = a.real * a.imag + b.real * b.imag
    return np.sqrt(0.5 * (uu + vv) + np.hypot(0.5 * (uu - vv), uv))


def _radial(radial, along_x, along_y):
    """
    Return the radial amplitude, at least each axis's.

    The swing angle is at least the swing along each axis at every instant, so its largest
    value is at least theirs: of the estimates (each to its rounding or crest interpolation)
    the largest.
    """
    return np.maximum(radial, np.maximum(along_x, along_y))


def linear_spatial_amplitudes(params):
    """
    Linear steady amplitudes of a flat batch of spatial cranes, rad.

    The linearised model's harmonic response Z = (K - w^2 M + i w C)^-1 B (cos h, sin h)
    F e^{i phase} (as :func:`crane_absorber.spatial.steady.linear_steady_state`).

    Returns
    -------
    dict
        ``payload`` (the semi-major axis of the payload's orbit), ``payload_x``,
        ``payload_y`` (|Z| of its two angles), ``absorber`` (of a spherical body 2 its
        orbit's semi-major axis, of a unit |Z| of its angle; 0 without an absorber),
        ``second_absorber`` (|Z| of the second unit's angle; 0 without one).

    """
    size = steady.batch_shape(params)[0]

    def field(name):
        return np.broadcast_to(np.asarray(getattr(params, name), dtype=float), (size,))

    freq = field('force_frequency')
    if not np.all(np.isfinite(freq) & (freq > 0.0)):
        raise ParameterError('force_frequency', float(freq[~(freq > 0.0)][0]),
                             'a finite number > 0 rad/s for every point')
    mass, damping, stiffness, b = _linearised(params)
    heading = field('force_heading')
    load = b[..., 0] * np.cos(heading)[:, None] + b[..., 1] * np.sin(heading)[:, None]
    w = freq[:, None, None]
    z = np.linalg.solve(stiffness - w * w * mass + 1j * w * damping, load[..., None])[..., 0]
    z = z * (field('force_amplitude') * np.exp(1j * field('force_phase')))[:, None]
    on2 = field('payload_on_body2') > 0.5
    spherical = bool(params.spherical)
    pay = [np.where(on2, z[:, 2], z[:, 0]), np.where(on2, z[:, 3], z[:, 1])]
    other = [np.where(on2, z[:, 0], z[:, 2]), np.where(on2, z[:, 1], z[:, 3])]
    has_a, has_b = field('has_a') > 0.5, field('has_b') > 0.5
    absorber = _orbit(*other) if spherical else np.abs(z[:, 2])
    along = np.abs(pay[0]), np.abs(pay[1])
    return {'payload': _radial(_orbit(*pay), *along), 'payload_x': along[0],
            'payload_y': along[1],
            'absorber': np.where(has_a, absorber, 0.0),
            'second_absorber': np.where(has_b & (not spherical), np.abs(z[:, 3]), 0.0)}


def _take(params, part):
    """Return the cranes ``part`` (a slice) of a flat batch."""
    return spatial_model.SpatialParams(*(v if f in _SCALARS else np.asarray(v)[part]
                                         for f, v in zip(params._fields, params)))


def _joined(params, pacer):
    return spatial_model.SpatialParams(*(
        v if f in _SCALARS else np.concatenate([np.ravel(v), np.ravel(q)])
        for f, v, q in zip(params._fields, params, pacer)))


def spatial_pacer(point):
    """
    Return the pacer of a spatial map from its slowest point (see ``maps.pacer_params``).

    Unforced, it rests where it starts whatever its headings: they are set to 1 rad so that
    the headings are variables of the compiled kernel in every chunk (a chunk whose points
    all had a heading 0 would have it folded in: another rounding).
    """
    return point._replace(force_amplitude=0.0, ext_fx=0.0, ext_fy=0.0, ext_fz=0.0,
                          accel_x=0.0, accel_y=0.0, accel_up=0.0, heading=1.0,
                          force_heading=1.0)


def spatial_nonlinear_chunk(params, h, periods_settle, periods_measure, pacer, x0=None):
    """
    Return the nonlinear amplitudes of one flat chunk of spatial cranes (divergence bisected).

    As :func:`crane_absorber.studies.maps.nonlinear_chunk`: ``(amplitudes, settled,
    t_end)``, amplitudes a dict of ``payload``, ``payload_x``, ``payload_y``, ``absorber``,
    ``second_absorber`` (NaN where a crane diverged). ``x0``: the start states of the
    cranes, shape (size, 8) (default their linear steady states; the pacer's is its own).
    """
    size = steady.batch_shape(params)[0]
    joined = _joined(params, pacer)
    start = None
    if x0 is not None:
        start = np.concatenate([x0, spatial_steady.linear_steady_state(pacer, 0.0).reshape(
            -1, 8)])
    try:
        res = spatial_steady.steady_amplitudes(joined, x0=start,
                                               periods_settle=periods_settle,
                                               periods_measure=periods_measure, step=h,
                                               axes=True)
        out = {name: np.asarray(getattr(res, name))[:size] for name in _NONLINEAR}
        out['payload'] = _radial(out['payload'], out['payload_x'], out['payload_y'])
        return out, np.ones(size, dtype=bool), res.t_end
    except DivergenceError:
        if size == 1:
            return ({name: np.full(1, np.nan) for name in _NONLINEAR}, np.zeros(1, dtype=bool),
                    math.nan)
    except CraneAbsorberError as exc:
        if size == 1:
            exc.point = 0
            raise
    half = size // 2
    parts = []
    for offset, part in ((0, slice(0, half)), (half, slice(half, size))):
        try:
            parts.append(spatial_nonlinear_chunk(_take(params, part), h, periods_settle,
                                                 periods_measure, pacer,
                                                 None if x0 is None else x0[part]))
        except CraneAbsorberError as exc:
            exc.point = offset + getattr(exc, 'point', 0)
            raise
    ends = [p[2] for p in parts if math.isfinite(p[2])]
    return ({name: np.concatenate([p[0][name] for p in parts]) for name in _NONLINEAR},
            np.concatenate([p[1] for p in parts]), max(ends) if ends else math.nan)


_NONLINEAR = ('payload', 'payload_x', 'payload_y', 'absorber', 'second_absorber')


def spatial_map_chunk(grid, settings, start, stop):
    """
    Build the points ``start .. stop - 1`` of a spatial map and compute them (a chunk function).

    Returns a :class:`SpatialMapPart`; as :func:`crane_absorber.studies.maps.map_chunk`.
    """
    size = stop - start
    valid, reasons, params, base = build_spatial_points(grid, start, stop)

    def blank():
        return np.full(size, np.nan)

    out = dict.fromkeys(SpatialMapPart.FIELDS)
    frequency, settled, t_end = blank(), valid.copy(), math.nan
    if settings.linear:
        out.update({'linear_' + n: blank() for n in _NONLINEAR})
    if grid.baseline:
        out['baseline'] = blank()
    if settings.nonlinear:
        out.update({n: blank() for n in _NONLINEAR})
    if params is not None:
        frequency[valid] = params.force_frequency
        if settings.linear:
            for name, value in linear_spatial_amplitudes(params).items():
                out['linear_' + name][valid] = value
        if grid.baseline:
            out['baseline'][valid] = linear_spatial_amplitudes(base)['payload']
        if settings.nonlinear:
            try:
                got, ok, t_end = spatial_nonlinear_chunk(params, settings.step,
                                                         settings.periods_settle,
                                                         settings.periods_measure,
                                                         settings.pacer,
                                                         _start_states(params, settings))
            except CraneAbsorberError as exc:
                if getattr(exc, 'point', None) is not None:
                    exc.point = int(np.flatnonzero(valid)[exc.point])
                raise
            for name, value in got.items():
                out[name][valid] = value
            settled[valid] = ok
    return SpatialMapPart(start, stop, valid, settled, frequency, reasons=reasons, t_end=t_end,
                          **out)


def _start_states(params, settings):
    """Return the start states of a chunk's cranes (None: their linear steady states)."""
    start = getattr(settings, 'start', 'linear')
    lateral = getattr(settings, 'lateral_start', 0.0)
    if start == 'linear' and lateral == 0.0:
        return None
    size = steady.batch_shape(params)[0]
    x0 = (np.zeros((size, 8)) if start == 'rest'
          else np.array(spatial_steady.linear_steady_state(params, 0.0)).reshape(size, 8))
    x0[:, 1] += lateral
    return x0


# --------------------------------------------------------------------------------------------
# The map


def spatial_grid(builder, x, y, fixed=None, baseline=True):
    """Return the :class:`~crane_absorber.studies.maps.MapGrid` of a spatial map (checked)."""
    from crane_absorber import cases

    if isinstance(builder, (str, int)):
        builder = cases.groups_builder(builder)
    if not isinstance(builder, PlanarPart):
        builder = PlanarPart(builder)
    grid = map_grid(builder, x, y, fixed, baseline)
    held = {k: v for k, v in grid.fixed.items() if k in SPATIAL_INPUTS}
    for name, value in held.items():
        check_finite(name, value, 'a finite number')
    check_spatial(builder.case, {grid.x_name: grid.x, grid.y_name: grid.y}, held)
    return grid


def stream_spatial_map(builder, x, y, fixed=None, *, on_part, method='both', baseline=True,
                       periods_settle=steady.DEFAULT_PERIODS_SETTLE,
                       periods_measure=steady.DEFAULT_PERIODS_MEASURE,
                       steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD,
                       chunk=maps.DEFAULT_CHUNK, progress=None, executor=None,
                       start='linear', lateral_start=0.0):
    """
    Compute a spatial map chunk by chunk, each :class:`SpatialMapPart` to ``on_part``, in order.

    As :func:`crane_absorber.studies.maps.stream_map` (the same scan for the step and the
    pacer, the same chunks and execution layer); returns a
    :class:`~crane_absorber.studies.maps.MapInfo`. ``start`` and ``lateral_start``: see
    :class:`SpatialMapSettings`.
    """
    check_choice('method', method, maps.METHODS)
    check_choice('start', start, START_STATES)
    lateral_start = check_finite('lateral_start', lateral_start, 'a finite angle, rad')
    steps_per_period = int(check_positive('steps_per_period', steps_per_period))
    chunk = int(check_positive('chunk', chunk))
    grid = spatial_grid(builder, x, y, fixed, baseline)
    nonlinear = method in ('nonlinear', 'both')
    elapsed = {}
    settings = MapSettings(linear=method in ('linear', 'both'), nonlinear=nonlinear)
    if nonlinear:
        begin = time.perf_counter()
        shortest, index = maps.scan_grid(grid, chunk, executor)
        slowest = build_spatial_points(grid, index, index + 1)[2]
        settings = SpatialMapSettings(method == 'both', True, shortest / steps_per_period,
                                      periods_settle, periods_measure, spatial_pacer(slowest),
                                      start, lateral_start)
        elapsed['scan'] = time.perf_counter() - begin
    reasons, counts = {}, {'valid': 0, 't_end': 0.0}

    def store(index, part):
        for text, count in part.reasons.items():
            _count(reasons, text, count)
        if math.isfinite(part.t_end):
            counts['t_end'] = max(counts['t_end'], part.t_end)
        counts['valid'] += int(np.count_nonzero(part.valid))
        on_part(part)

    begin = time.perf_counter()
    execution.run(spatial_map_chunk, MapChunks(grid, chunk), executor=executor,
                  label='spatial map', on_result=store, progress=progress, ordered=True,
                  where=maps._where(grid), shared=(grid, settings))
    elapsed['chunks'] = time.perf_counter() - begin
    if not counts['valid']:
        raise maps._no_valid_point(grid, next(iter(reasons), ''))
    shown = {k: _describe(v) for k, v in grid.fixed.items()}
    return maps.MapInfo(case=grid.builder.case, x_name=grid.x_name, y_name=grid.y_name,
                        x=grid.x, y=grid.y, fixed=shown, method=method,
                        baseline=grid.baseline, reasons=reasons, points=grid.size,
                        valid_points=counts['valid'],
                        step=settings.step if nonlinear else math.nan,
                        t_end=counts['t_end'] if nonlinear else math.nan,
                        periods_settle=float(periods_settle),
                        periods_measure=float(periods_measure), elapsed=elapsed)


def spatial_map(builder, x, y, fixed=None, *, method='both', baseline=True,
                periods_settle=steady.DEFAULT_PERIODS_SETTLE,
                periods_measure=steady.DEFAULT_PERIODS_MEASURE,
                steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD, chunk=maps.DEFAULT_CHUNK,
                progress=None, executor=None, start='linear', lateral_start=0.0):
    """
    Steady amplitudes of the spatial crane over a grid of two inputs: a :class:`SpatialMapResult`.

    Parameters are those of :func:`crane_absorber.studies.maps.steady_map`; ``x``, ``y`` and
    ``fixed`` may name the spatial inputs (:data:`SPATIAL_INPUTS`) besides the builder's.
    ``start``, ``lateral_start``: where the nonlinear points start
    (:class:`SpatialMapSettings`).
    The result does not depend on ``chunk`` nor on ``executor``.

    Examples
    --------
    Case III over the wind heading and the unit's heading::

        spatial_map('tri_pendulum', ('wind_heading_deg', np.linspace(0, 90, 7)),
                    ('absorber_heading_deg', np.linspace(0, 90, 7)),
                    {'mu': 0.05, 'eta': 10.0, 'gamma': 1.3, 'n': 1.0, 'd1': 0.05,
                     'd2': 0.08, 'f1': 0.005})

    """
    check_choice('method', method, maps.METHODS)
    grid = spatial_grid(builder, x, y, fixed, baseline)
    sink = SpatialMapArrays(grid.shape)
    info = stream_spatial_map(grid.builder, (grid.x_name, grid.x), (grid.y_name, grid.y),
                              grid.fixed, on_part=sink, method=method, baseline=baseline,
                              periods_settle=periods_settle, periods_measure=periods_measure,
                              steps_per_period=steps_per_period, chunk=chunk,
                              progress=progress, executor=executor, start=start,
                              lateral_start=lateral_start)
    return sink.result(info)


__all__ = ['COST_FACTOR', 'FLAG_INPUTS', 'MEASURES', 'PlanarPart', 'SPATIAL_INPUTS',
           'START_STATES', 'SpatialMapArrays', 'SpatialMapPart', 'SpatialMapPreview',
           'SpatialMapResult', 'SpatialMapSettings', 'UNIT_INPUTS', 'build_spatial_points',
           'check_spatial', 'is_spatial', 'linear_spatial_amplitudes', 'spatial_grid',
           'spatial_map', 'spatial_map_chunk', 'spatial_nonlinear_chunk', 'spatial_pacer',
           'stream_spatial_map']
