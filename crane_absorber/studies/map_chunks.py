"""
The chunks of a map: what each computes where it is sent, and how a map is cut into them.

Part of :mod:`crane_absorber.studies.maps` (which re-exports every name here). The chunk
functions (:func:`nonlinear_chunk`, :func:`scan_chunk`, :func:`map_chunk`) are pure
functions of their arguments that travel to a cluster's workers by name.
"""

from collections.abc import Sequence
from dataclasses import dataclass
import math

from crane_absorber import dynamics, execution, integrate
from crane_absorber.errors import check_positive, CraneAbsorberError, ParameterError
from crane_absorber.studies import steady
from crane_absorber.studies.map_build import build_points
import numpy as np


DEFAULT_CHUNK = 5000
"""Points per call of the batch integrator (a progress report after each; one task on a
cluster). The result does not depend on it. In this process any size runs as fast; on a
cluster each chunk costs the client and the scheduler a few ms of CPU on the cores the
chunks share, so fewer, larger chunks are faster, until too few are left to balance the
workers: a 200 x 200 nonlinear map (a chunk of 5000 points runs about 0.3 s) on 2 local
workers ran fastest in chunks of 2500-5000 points, barely faster than one process in
chunks of 625 and a little slower in chunks of 10000, four for two workers
(bench/bench_distributed.py: the chunk-size rows)."""


# --------------------------------------------------------------------------------------------
# Linear steady amplitudes


def linear_amplitudes(params):
    """
    Linear steady swing amplitudes of the payload and the absorber, vectorised.

    The moduli |X| of the linearised model's steady harmonic response
    (:func:`crane_absorber.studies.steady.linear_steady_state` at two forcing phases a quarter
    period apart give Im and Re of the complex amplitude).

    Parameters
    ----------
    params : dynamics.Params
        Any batch shape; harmonic forcing (``force_frequency > 0``), no hoisting.

    Returns
    -------
    payload, absorber : ndarray
        rad, over the batch shape (absorber 0 without an absorber).

    """
    shape = steady.batch_shape(params)
    amp = steady.linear_complex_amplitude(params)     # one solve for both phases
    freq = np.broadcast_to(np.asarray(params.force_frequency, dtype=float), shape)

    def at(phase):      # the state at t = 0 of linear_steady_state with this forcing phase
        return steady.state_at_phase(amp, freq * 0.0 + np.broadcast_to(
            np.asarray(phase, dtype=float), shape))
    a = at(params.force_phase)
    b = at(np.asarray(params.force_phase) + 0.5 * math.pi)
    th1 = np.hypot(a[..., 0], b[..., 0])
    th2 = np.hypot(a[..., 1], b[..., 1])
    on_body2, has_body2 = steady.body_roles(params, shape)
    payload = np.where(on_body2, th2, th1)
    absorber = np.where(has_body2, np.where(on_body2, th1, th2), 0.0)
    return payload, absorber


def _diverged(size):
    """Return the result of a chunk of ``size`` points whose integration diverged."""
    return np.full(size, np.nan), np.full(size, np.nan), np.zeros(size, dtype=bool), math.nan


def pacer_params(flat):
    """
    Return the one-point batch that makes every chunk of a map simulate the same time.

    :func:`crane_absorber.studies.steady.steady_amplitudes` integrates its batch for
    (settle + measure) *longest* forcing periods of the batch; a chunk of short periods
    would stop earlier than the whole map and measure another window. Every chunk carries
    this extra point: the slowest forcing frequency of the whole batch, with every force and
    suspension input zero, so that it rests where it starts and never diverges. Its result
    is dropped.
    """
    slowest = int(np.argmin(np.asarray(flat.force_frequency, dtype=float)))
    point = steady.take_params(flat, slice(slowest, slowest + 1))
    zero = np.zeros(1)
    return point._replace(force_amplitude=zero, ext_fx=zero, ext_fy=zero, accel_x=zero,
                          accel_up=zero)


def _joined(params, pacer):
    """Return the flat batch ``params`` with the pacer point appended."""
    return dynamics.Params(*(np.concatenate([np.asarray(v, dtype=float).ravel(),
                                             np.asarray(q, dtype=float).ravel()])
                             for v, q in zip(params, pacer)))


def nonlinear_chunk(params, h, periods_settle, periods_measure, pacer):
    """
    Return steady amplitudes of one flat chunk of a map (a diverging point is bisected out).

    A pure function of its inputs (it is what travels to a worker): ``params`` the chunk's
    flat batch, ``h`` the map's step, the period counts, and the map's :func:`pacer_params`.
    Returns ``(payload, absorber, settled, t_end)``. An error of the package at one point
    (not a divergence) is raised with ``exc.point``, the point's index in the chunk.
    """
    size = steady.batch_shape(params)[0]
    try:
        res = steady.steady_amplitudes(_joined(params, pacer), periods_settle=periods_settle,
                                       periods_measure=periods_measure, step=h)
        return res.payload[:size], res.absorber[:size], np.ones(size, dtype=bool), res.t_end
    except integrate.DivergenceError:
        if size == 1:
            return _diverged(1)
    except CraneAbsorberError as exc:
        if size == 1:
            exc.point = 0
            raise
    half = size // 2
    parts = []
    for offset, part in ((0, slice(0, half)), (half, slice(half, size))):
        try:
            parts.append(nonlinear_chunk(steady.take_params(params, part), h, periods_settle,
                                         periods_measure, pacer))
        except CraneAbsorberError as exc:
            exc.point = offset + getattr(exc, 'point', 0)
            raise
    t_end = np.nanmax([p[3] for p in parts]) if any(np.isfinite(p[3]) for p in parts) \
        else math.nan
    return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]), t_end)


def nonlinear_amplitudes(params, periods_settle=steady.DEFAULT_PERIODS_SETTLE,
                         periods_measure=steady.DEFAULT_PERIODS_MEASURE,
                         steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD,
                         chunk=DEFAULT_CHUNK, progress=None, executor=None, where=None):
    """
    Nonlinear steady amplitudes of any batch, in chunks through the batch integrator.

    The result does not depend on ``chunk`` nor on ``executor`` (bit for bit): every chunk
    takes the same step and simulates the same time (:func:`pacer_params`).

    Parameters
    ----------
    params : dynamics.Params
        Any batch shape; harmonic forcing, no hoisting.
    periods_settle, periods_measure : float
        As :func:`crane_absorber.studies.steady.steady_amplitudes`.
    steps_per_period : int
        Steps per shortest forcing period of the *whole* batch (one step for every chunk).
    chunk : int
        Points per call of the integrator (and per task on a cluster).
    progress : callable, optional
        ``progress(done, total)`` in points, as chunks complete.
    executor : optional
        Where the chunks run (:mod:`crane_absorber.execution`); default here.
    where : callable, optional
        ``where(index) -> str``: a flat point index in the caller's terms (for the message
        of a point that fails).

    Returns
    -------
    payload, absorber : ndarray
        rad, over the batch shape; NaN where the integration diverged.
    settled : ndarray of bool
        False where it diverged.
    step, t_end : float
        s (t_end: the simulated time, the same for every chunk).

    Raises
    ------
    crane_absorber.errors.ChunkError
        A point raised an error of the package (the message names it).

    """
    steps_per_period = int(check_positive('steps_per_period', steps_per_period))
    chunk = int(check_positive('chunk', chunk))
    flat, shape = steady.flat_params(params)
    size = flat.force_frequency.size
    freq = flat.force_frequency
    if not np.all(np.isfinite(freq) & (freq > 0.0)):
        raise ParameterError('force_frequency', float(freq[~(freq > 0)].flat[0]),
                             'a finite number > 0 rad/s for every point')
    h = float(np.min(2.0 * math.pi / freq)) / steps_per_period
    pacer = pacer_params(flat)
    parts = execution.split(size, chunk)
    chunks = [execution.Chunk((steady.take_params(flat, part), h, periods_settle,
                               periods_measure, pacer), part.stop - part.start, part.start)
              for part in parts]
    payload, absorber = np.empty(size), np.empty(size)
    settled = np.empty(size, dtype=bool)
    t_ends = [0.0]

    def store(index, result):
        part = parts[index]
        payload[part], absorber[part], settled[part], t = result
        if math.isfinite(t):
            t_ends.append(t)

    def name(index, chunk_, point):
        if point is None:
            return f'points {chunk_.start}..{chunk_.start + chunk_.size - 1}'
        flat_index = chunk_.start + int(point)
        return where(flat_index) if where is not None else f'point {flat_index}'

    execution.run(nonlinear_chunk, chunks, executor=executor, label='map', on_result=store,
                  progress=progress, where=name)
    return (payload.reshape(shape), absorber.reshape(shape), settled.reshape(shape), h,
            max(t_ends))


@dataclass(frozen=True)
class GridScan:
    """
    What the nonlinear map needs to know of a chunk's points before it integrates any.

    Attributes
    ----------
    valid : int
        Points the builder accepted.
    reason : str
        The first rejection text ('' if none).
    shortest : float
        Shortest forcing period of its valid points, s (inf if none).
    slowest : float
        Lowest forcing frequency of its valid points, rad/s (inf if none).
    slowest_index : int
        Flat index of the first valid point at that frequency (-1 if none).
    bad : tuple or None
        ``(index, frequency)`` of the first valid point without a positive finite frequency.

    """

    valid: int
    reason: str
    shortest: float
    slowest: float
    slowest_index: int
    bad: object = None


def scan_chunk(grid, start, stop):
    """Return the :class:`GridScan` of the points ``start .. stop - 1`` (a chunk function)."""
    valid, reasons, frequency, _, _ = build_points(grid, start, stop, params=False)
    index = start + np.flatnonzero(valid)
    good = np.isfinite(frequency) & (frequency > 0.0)
    bad = None if np.all(good) else (int(index[~good][0]), float(frequency[~good][0]))
    shortest, slowest, slowest_index = math.inf, math.inf, -1
    if np.any(good):
        shortest = float(np.min(2.0 * math.pi / frequency[good]))
        at = int(np.argmin(frequency[good]))
        slowest, slowest_index = float(frequency[good][at]), int(index[good][at])
    return GridScan(int(np.count_nonzero(valid)), next(iter(reasons), ''), shortest, slowest,
                    slowest_index, bad)


@dataclass(frozen=True)
class MapSettings:
    """How a chunk of a map computes its points (the same for every chunk)."""

    linear: bool
    nonlinear: bool
    step: float = math.nan
    periods_settle: float = math.nan
    periods_measure: float = math.nan
    pacer: object = None


@dataclass(frozen=True)
class MapPart:
    """
    The results of one chunk of a map: flat points ``start .. stop - 1`` (x fastest).

    The fields are those of :class:`MapResult`, 1-D over the chunk's points (None where not
    computed); ``reasons`` counts the chunk's rejections; ``t_end`` is its simulated time
    (NaN without a nonlinear point).
    """

    start: int
    stop: int
    valid: np.ndarray
    settled: np.ndarray
    frequency: np.ndarray
    linear_payload: object
    linear_absorber: object
    payload: object
    absorber: object
    baseline: object
    reasons: dict
    t_end: float = math.nan

    FIELDS = ('linear_payload', 'linear_absorber', 'payload', 'absorber', 'baseline')


def map_chunk(grid, settings, start, stop):
    """
    Build the points ``start .. stop - 1`` of a map and compute them: a :class:`MapPart`.

    A pure function of its inputs (a chunk function: it runs where the chunk is sent). Only
    the points the builder accepts are computed (the others are NaN and not valid); an
    error of the package at one of them is raised with ``exc.point``, its index in the chunk.
    """
    size = stop - start
    valid, reasons, _, params, base = build_points(grid, start, stop)

    def blank():
        return np.full(size, np.nan)

    out = dict.fromkeys(MapPart.FIELDS)
    frequency, settled, t_end = blank(), valid.copy(), math.nan
    if settings.linear:
        out.update(linear_payload=blank(), linear_absorber=blank())
    if grid.baseline:
        out['baseline'] = blank()
    if settings.nonlinear:
        out.update(payload=blank(), absorber=blank())
    if params is not None:
        frequency[valid] = params.force_frequency
        if settings.linear:
            out['linear_payload'][valid], out['linear_absorber'][valid] = \
                linear_amplitudes(params)
        if grid.baseline:
            out['baseline'][valid] = linear_amplitudes(base)[0]
        if settings.nonlinear:
            try:
                p, a, ok, t_end = nonlinear_chunk(params, settings.step,
                                                  settings.periods_settle,
                                                  settings.periods_measure, settings.pacer)
            except CraneAbsorberError as exc:
                if getattr(exc, 'point', None) is not None:
                    exc.point = int(np.flatnonzero(valid)[exc.point])
                raise
            out['payload'][valid], out['absorber'][valid] = p, a
            settled[valid] = ok
    return MapPart(start, stop, valid, settled, frequency, reasons=reasons, t_end=t_end,
                   **out)


class MapChunks(Sequence):
    """
    The chunks of a map, made when indexed (nothing held per chunk).

    Chunk ``i`` holds the points ``i * size .. (i + 1) * size - 1`` (the last one fewer);
    its arguments are ``(start, stop)``, after the grid and the settings (``shared`` of
    :func:`execution.run`: sent to each worker once, not with every chunk).
    """

    def __init__(self, grid, size):
        self.grid, self.size = grid, int(size)

    def __len__(self):
        return -(-self.grid.size // self.size)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        if not 0 <= index < len(self):
            raise IndexError(index)
        start = index * self.size
        stop = min(self.grid.size, start + self.size)
        return execution.Chunk((start, stop), stop - start, start)
