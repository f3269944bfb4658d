"""
2-D maps of the steady swing amplitudes of the payload and the absorber over two groups.

A map varies two of the paper's nondimensional groups (:data:`AXES`: mu, eta, gamma, n, d1,
d2 and the forcing f1 or lam) of one absorber kind (:data:`crane_absorber.cases.KINDS`: the
payload alone, Case I, II or III) and holds the others; for each point it gives

- the *linear* steady amplitudes: moduli of the linearised model's harmonic response
  (:func:`linear_amplitudes`, vectorised over the whole grid, exact for the linear model);
- the *nonlinear* steady amplitudes: max |angle| over the last forcing periods of the full
  model, the points of a chunk integrated at once by the batch kernel
  (:func:`crane_absorber.studies.steady.steady_amplitudes`, started from the linear steady
  state; every chunk with the same step and simulated time, :func:`pacer_params`);
- the linear amplitude of the payload alone under the same force (``baseline``), for the
  reduction.

A map runs in chunks of points (:func:`stream_map`, through :mod:`crane_absorber.execution`,
here or on a Dask cluster): each chunk builds its own points from the two axes
and computes them, and the chunks' results are handed on in order as they arrive, so that a
caller can write them to a file and hold no whole map; :func:`steady_map` fills them into
the arrays of a :class:`MapResult`.

Any builder ``builder(**groups) -> (crane, force)`` works (see
:func:`crane_absorber.cases.groups_builder` for the paper's cases; the ``map`` command also
builds physical cranes), so an axis may as well be a physical quantity. Points whose builder
rejects the values (e.g. gamma <= 1, or a tuning rule without a real root) are NaN in every
field and False in ``valid``; points whose nonlinear integration diverges (an absorber that
flips over) are NaN in the nonlinear fields and False in ``settled``.

Angles are absolute swing angles from the downward vertical (rad); the payload is the hub
(th1) in Cases II and III and the baseline, body 2 (th2) in Case I. No matplotlib, no rclpy.

This module runs a map (:func:`stream_map`, :func:`steady_map`, :class:`MapInfo`) and
re-exports the names of its parts: :mod:`~crane_absorber.studies.map_grid` (the grid and the
rejection of its points), :mod:`~crane_absorber.studies.map_build` (the build of the points,
the rules of ``fixed``), :mod:`~crane_absorber.studies.map_chunks` (the amplitudes, the chunk
functions a cluster's workers run, the cut into chunks) and
:mod:`~crane_absorber.studies.map_summary` (:class:`MapResult` and the ``on_part`` sinks).
"""

from dataclasses import dataclass, field
import math
import time

from crane_absorber import cases, dynamics  # noqa: F401 (maps.cases, as callers use it)
from crane_absorber import execution
from crane_absorber.errors import check_choice, check_positive, ParameterError
from crane_absorber.studies import steady
from crane_absorber.studies.map_build import _batch, build_points, gamma_rule, with_fixed
from crane_absorber.studies.map_chunks import DEFAULT_CHUNK, GridScan, linear_amplitudes
from crane_absorber.studies.map_chunks import map_chunk, MapChunks, MapPart, MapSettings
from crane_absorber.studies.map_chunks import nonlinear_amplitudes, nonlinear_chunk
from crane_absorber.studies.map_chunks import pacer_params, scan_chunk
from crane_absorber.studies.map_grid import _count, _describe, map_grid, MapGrid
from crane_absorber.studies.map_grid import OTHER_REASONS, REASONS_KEPT, REJECTED
from crane_absorber.studies.map_summary import COLUMN_LABELS, MapArrays, MapPreview
from crane_absorber.studies.map_summary import MapResult, MapStats, part_columns
import numpy as np

AXES = ('mu', 'eta', 'gamma', 'n', 'd1', 'd2', 'f1', 'lam')
"""Group names a map axis may take (which ones apply depends on the kind: cases.GROUPS)."""

METHODS = ('linear', 'nonlinear', 'both')
"""What :func:`steady_map` computes."""


@dataclass(frozen=True)
class MapInfo:
    """
    Everything of a map but its arrays (what :func:`stream_map` returns).

    Attributes are those of :class:`MapResult` of the same names; ``points`` and
    ``valid_points`` count the grid's points and the accepted ones.
    """

    case: str
    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    fixed: dict
    method: str
    baseline: bool
    reasons: dict
    points: int
    valid_points: int
    step: float = math.nan
    t_end: float = math.nan
    periods_settle: float = math.nan
    periods_measure: float = math.nan
    elapsed: dict = field(default_factory=dict)

    @property
    def shape(self):
        """(len(y), len(x))."""
        return (self.y.size, self.x.size)


def _where(grid):
    """Return the ``where`` of :func:`execution.run` that names a map's failed point."""
    def where(index, chunk, point):
        if point is None:
            return f'points {chunk.start}..{chunk.start + chunk.size - 1}'
        return grid.describe(chunk.start + int(point))
    return where


def _no_valid_point(grid, reason):
    return ParameterError(f'{grid.x_name} x {grid.y_name}', 'grid',
                          f'at least one point the case accepts (every point was rejected, '
                          f'e.g. {reason or "no points"})')


def _scan(grid, chunk, steps_per_period, executor):
    """Return the map's step and pacer from a scan of its chunks (the builder only)."""
    shortest, index = scan_grid(grid, chunk, executor)
    crane, force = grid.build(index)
    pacer = pacer_params(dynamics.stack_params([dynamics.make_params(crane.reduce(), force)]))
    return shortest / steps_per_period, pacer


def scan_grid(grid, chunk, executor):
    """
    Return the shortest forcing period of a map's valid points, s, and its slowest point.

    A scan of its chunks (the builder only); the slowest point is the flat index of the
    first valid point at the lowest forcing frequency, whose time every chunk simulates.
    """
    seen = {'valid': 0, 'reason': '', 'bad': None, 'shortest': math.inf,
            'slowest': (math.inf, -1)}

    def take(index, scan):          # in chunk order: the first of a tie wins
        seen['valid'] += scan.valid
        seen['reason'] = seen['reason'] or scan.reason
        seen['bad'] = seen['bad'] or scan.bad
        seen['shortest'] = min(seen['shortest'], scan.shortest)
        if scan.valid and scan.slowest < seen['slowest'][0]:
            seen['slowest'] = (scan.slowest, scan.slowest_index)

    # A builder that builds many points at once scans a chunk in a few ms: less than a
    # round trip to a cluster and back, so it scans here (and the map's chunks start after).
    here = _batch(grid, 0, 1) is not None
    execution.run(scan_chunk, MapChunks(grid, chunk), executor=None if here else executor,
                  label='map grid', on_result=take, ordered=True, where=_where(grid),
                  shared=(grid,))
    if not seen['valid']:
        raise _no_valid_point(grid, seen['reason'])
    if seen['bad'] is not None:
        index, value = seen['bad']
        raise ParameterError('force_frequency', value, f'a finite number > 0 rad/s for '
                             f'every point (at {grid.describe(index)})')
    return seen['shortest'], seen['slowest'][1]


def stream_map(builder, x, y, fixed=None, *, on_part, method='both', baseline=True,
               periods_settle=steady.DEFAULT_PERIODS_SETTLE,
               periods_measure=steady.DEFAULT_PERIODS_MEASURE,
               steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD, chunk=DEFAULT_CHUNK,
               progress=None, executor=None):
    """
    Compute a map chunk by chunk and hand each chunk's :class:`MapPart` on, in order.

    Nothing of the size of the map is held here: each chunk builds its own points from the
    axes (on the worker that runs it), and its results are handed to ``on_part`` in chunk
    order as they arrive and then dropped, so memory is bounded by the chunk size times the
    chunks in flight. A nonlinear map first scans its points (each chunk runs the builder
    only) for the step and the pacer (:func:`pacer_params`) that every chunk shares: the
    builder runs twice for each point, the price of not holding the grid. A builder that
    builds many points at once (``batch``: the paper's cases) scans in this process, a few
    ms a chunk; any other scans in chunks where the map runs.

    Parameters are those of :func:`steady_map`, and ``on_part(part)``.

    Returns
    -------
    MapInfo

    """
    check_choice('method', method, METHODS)
    steps_per_period = int(check_positive('steps_per_period', steps_per_period))
    chunk = int(check_positive('chunk', chunk))
    grid = map_grid(builder, x, y, fixed, baseline)
    nonlinear = method in ('nonlinear', 'both')
    elapsed = {}
    settings = MapSettings(linear=method in ('linear', 'both'), nonlinear=nonlinear)
    if nonlinear:
        begin = time.perf_counter()
        step, pacer = _scan(grid, chunk, steps_per_period, executor)
        settings = MapSettings(method == 'both', True, step,
                               periods_settle, periods_measure, pacer)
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
    execution.run(map_chunk, MapChunks(grid, chunk), executor=executor, label='map',
                  on_result=store, progress=progress, ordered=True, where=_where(grid),
                  shared=(grid, settings))
    elapsed['chunks'] = time.perf_counter() - begin
    if not counts['valid']:
        raise _no_valid_point(grid, next(iter(reasons), ''))
    shown = {k: _describe(v) for k, v in grid.fixed.items()}
    return MapInfo(case=getattr(grid.builder, 'case', ''), x_name=grid.x_name,
                   y_name=grid.y_name, x=grid.x, y=grid.y, fixed=shown, method=method,
                   baseline=grid.baseline, reasons=reasons, points=grid.size,
                   valid_points=counts['valid'],
                   step=settings.step if nonlinear else math.nan,
                   t_end=counts['t_end'] if nonlinear else math.nan,
                   periods_settle=float(periods_settle),
                   periods_measure=float(periods_measure), elapsed=elapsed)


def steady_map(builder, x, y, fixed=None, *, method='both', baseline=True,
               periods_settle=steady.DEFAULT_PERIODS_SETTLE,
               periods_measure=steady.DEFAULT_PERIODS_MEASURE,
               steps_per_period=steady.DEFAULT_STEPS_PER_PERIOD, chunk=DEFAULT_CHUNK,
               progress=None, executor=None):
    """
    Steady swing amplitudes of the payload and the absorber over a grid of two inputs.

    :func:`stream_map` into arrays (:class:`MapArrays`).

    Parameters
    ----------
    builder : callable or str
        ``builder(**inputs) -> (crane, force)``, or a kind (or one of the paper's case
        numbers) for :func:`crane_absorber.cases.groups_builder`. With a cluster it
        travels to the workers (pickled), with the axes and ``fixed``.
    x, y : (str, array_like)
        Name and values along the columns and the rows (e.g. ``('eta', etas)``).
    fixed : dict, optional
        The other inputs (callables: functions of the point's x and y values).
    method : {'linear', 'nonlinear', 'both'}
        Which amplitudes to compute (:data:`METHODS`).
    baseline : bool
        Also compute the linear amplitude of the payload alone.
    periods_settle, periods_measure, steps_per_period, chunk :
        Of the nonlinear map, see :func:`nonlinear_amplitudes`; ``chunk`` points are built
        and computed per task.
    progress : callable, optional
        ``progress(done, total)``, points of the map, as chunks complete.
    executor : optional
        Where the chunks run (:mod:`crane_absorber.execution`: in this process by
        default, or a Dask cluster); the result is the same bit for bit, whatever ``chunk``.

    Returns
    -------
    MapResult

    Raises
    ------
    crane_absorber.errors.ParameterError
        Bad method, axes, or a grid without any valid point.

    Example
    -------
    The paper's Fig 8a/b (Case II at resonance)::

        steady_map('below', ('eta', np.linspace(0.5, 2, 40)),
                   ('mu', np.linspace(0.01, 0.3, 30)),
                   {'n': 1.0, 'd1': 0.0, 'd2': 0.1, 'lam': 0.05})

    """
    check_choice('method', method, METHODS)
    grid = map_grid(builder, x, y, fixed, baseline)
    sink = MapArrays(grid.shape)
    info = stream_map(grid.builder, (grid.x_name, grid.x), (grid.y_name, grid.y), grid.fixed,
                      on_part=sink, method=method, baseline=baseline,
                      periods_settle=periods_settle, periods_measure=periods_measure,
                      steps_per_period=steps_per_period, chunk=chunk, progress=progress,
                      executor=executor)
    return sink.result(info)


__all__ = ['AXES', 'COLUMN_LABELS', 'DEFAULT_CHUNK', 'GridScan', 'METHODS', 'MapArrays',
           'MapChunks', 'MapGrid', 'MapInfo', 'MapPart', 'MapPreview', 'MapResult',
           'MapSettings', 'MapStats', 'OTHER_REASONS', 'REASONS_KEPT', 'REJECTED', 'build_points',
           'gamma_rule', 'linear_amplitudes', 'map_chunk', 'map_grid', 'nonlinear_amplitudes',
           'nonlinear_chunk', 'pacer_params', 'part_columns', 'scan_chunk', 'scan_grid',
           'steady_map', 'stream_map', 'with_fixed']
