"""
Steady-state amplitude map: one batch RK4 over the grid vs a loop of solve_ivp calls.

The paper's Case III map at resonance: a grid of eta x mu (n = 1, d1 = 0.05, d2 = 0.04,
f1 = 0.002, gamma from the corrected Den Hartog rule when crane_absorber.tuning provides it,
else gamma = 1.39), steady payload and absorber amplitudes by
:func:`crane_absorber.studies.steady.steady_amplitudes` (linear steady state as the start,
``--settle`` + ``--measure`` forcing periods). The loop does the same job point by point
with scipy's ``solve_ivp`` (same start, same simulated time, max |angle| over the same
window from the dense output) on a random subset; its full-grid time is *extrapolated* from
the subset. The loop runs at **matched accuracy**: its tolerance is the loosest ``rtol`` of
1e-3, 3e-4, 1e-4, ... (``atol = rtol * 1e-3``) whose payload-amplitude error against DOP853
at rtol 1e-11 is no larger than the batch's (both errors printed). The batch is also compared in
trajectory-steps per second with a naive numpy RK4 of the same equations and with a C RK4
built here by the system compiler (``bench/reference_rk4.py``: the issue's flags
``-O3 -march=native -fopenmp``, and the same plus the flags under which gcc vectorises the
sin/cos), on one core and on all. All timings are measured in this one run.

Run::

    PYTHONPATH=. python3 bench/bench_batch.py            # 100 x 100 grid
    PYTHONPATH=. python3 bench/bench_batch.py --quick    # CI size: 20 x 20, 8 loop points
"""

import argparse
import math
import os
import sys
import time

from bench_common import matched_rtol, references, timed
from crane_absorber import dynamics, kernels
from crane_absorber.studies import steady
import numpy as np
from scipy.integrate import solve_ivp

ETA_RANGE = (6.0, 30.0)     # above the corrected rule's limit 2 (1 + sqrt(3 (1 - mu))) <= 5.47
MU_RANGE = (0.005, 0.3)
FIXED = {'n': 1.0, 'f1': 0.002, 'd1': 0.05, 'd2': 0.04, 'length': 20.0}
FALLBACK_GAMMA = 1.39


def gamma_rule():
    """(callable of the point's groups -> gamma, description)."""
    try:
        from crane_absorber import tuning
        tuning.gamma_roots('corrected', 0.05, 10.0)
    except Exception as error:  # optional dependency: any failure means the fallback
        return (lambda g: FALLBACK_GAMMA), f'fixed {FALLBACK_GAMMA} (tuning unavailable: ' \
            f'{type(error).__name__})'

    def rule(g):
        roots = tuning.gamma_roots('corrected', g['mu'], g['eta'])
        return roots[0] if roots else FALLBACK_GAMMA
    return rule, 'corrected Den Hartog (tuning.gamma_roots, smaller root)'


def grid(size, gamma):
    etas = np.linspace(*ETA_RANGE, size)
    mus = np.linspace(*MU_RANGE, size)
    params, _, _ = steady.case3_grid(('eta', etas), ('mu', mus), gamma=gamma, **FIXED)
    return params, etas, mus


def point(params, index):
    """Scalar Params of one grid point."""
    return dynamics.Params(*(float(np.broadcast_to(v, params.hub_mass.shape)[index])
                             for v in params))


def loop_point(p, x0, t_end, period, measure, rtol, atol, samples_per_period=2000):
    """Do the same job with solve_ivp: same start, span, max |payload angle| in the window."""
    sol = solve_ivp(lambda t, x: dynamics.dynamics(t, x, p), (0.0, t_end), x0,
                    method='DOP853', rtol=rtol, atol=atol, dense_output=True)
    if not sol.success:
        raise RuntimeError(sol.message)
    window = np.linspace(t_end - measure * period, t_end,
                         int(samples_per_period * measure) + 1)
    angles = sol.sol(window)
    return float(np.max(np.abs(angles[0]))), float(np.max(np.abs(angles[1]))), sol.nfev


def scaling(sizes, gamma, settle, measure, log, known=None):
    """Batch cost for 10^2, 10^3, 10^4 points (square grids of about those sizes)."""
    out = []
    for count in sizes:
        side = int(round(math.sqrt(count)))
        if known and side * side in known:
            wall = known[side * side]
        else:
            params, _, _ = grid(side, gamma)
            begin = time.perf_counter()
            steady.steady_amplitudes(params, periods_settle=settle, periods_measure=measure)
            wall = time.perf_counter() - begin
        out.append((side * side, wall))
        log(f'  batch of {side * side:6d} points: {wall:8.2f} s  '
            f'({wall / (side * side) * 1e3:.3f} ms per point)')
    return out


def parse_args(argv=None):
    """Return the parsed options, or None (after an error message) if they are unusable."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--size', type=int, default=100, help='grid side (size x size)')
    parser.add_argument('--subset', type=int, default=30, help='points run with solve_ivp')
    parser.add_argument('--settle', type=float, default=steady.DEFAULT_PERIODS_SETTLE)
    parser.add_argument('--measure', type=float, default=steady.DEFAULT_PERIODS_MEASURE)
    parser.add_argument('--errors', type=int, default=8,
                        help='points of the subset whose errors are measured (tight DOP853)')
    parser.add_argument('--quick', action='store_true', help='20 x 20 grid, 8 loop points')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--runs', type=int, default=3,
                        help='compiled runs and C runs: the best wall time counts')
    args = parser.parse_args(argv)
    if args.quick:
        args.size, args.subset, args.errors = 20, 8, 4
    args.errors = min(args.errors, args.subset)
    if args.size < 2 or args.subset < 1 or args.subset > args.size ** 2 or args.errors < 1:
        print(f'ERROR: --size {args.size} must be >= 2 and --subset {args.subset} in '
              f'[1, size^2]', file=sys.stderr)
        return None
    return args


def subset_points(params, result, picks):
    """(index, scalar Params, start state, period) of the picked grid points."""
    x0 = steady.linear_steady_state(params)
    out = []
    for flat in picks:
        index = np.unravel_index(flat, params.hub_mass.shape)
        out.append((index, point(params, index), x0[index], float(result.period[index])))
    return out


def matched_loop(result, points, args, log):
    """
    Choose the loop tolerance at the batch's accuracy; return (rtol, batch error, loop error).

    Errors: max relative error of the payload amplitude against DOP853 at rtol 1e-11 over
    the first ``args.errors`` points of the subset.
    """
    measured = points[:args.errors]
    refs = [loop_point(p, x, result.t_end, period, args.measure, 1e-11, 1e-13)[0]
            for _, p, x, period in measured]
    batch_error = max(abs(result.payload[index] - ref) / ref
                      for (index, _, _, _), ref in zip(measured, refs))

    def error(rtol):
        return max(abs(loop_point(p, x, result.t_end, period, args.measure, rtol,
                                  rtol * 1e-3)[0] - ref) / ref
                   for (_, p, x, period), ref in zip(measured, refs))

    rtol, loop_error = matched_rtol(error, batch_error, log)
    return rtol, batch_error, loop_error


def loop_subset(result, points, rtol, log):
    """Time the loop on the subset at ``rtol``; log its agreement; return s per point."""
    diffs, nfev = [], []
    begin = time.perf_counter()
    for index, p, x, period in points:
        payload, _, calls = loop_point(p, x, result.t_end, period, DEFAULT_MEASURE[0], rtol,
                                       rtol * 1e-3)
        diffs.append(abs(result.payload[index] - payload) / payload)
        nfev.append(calls)
    loop = time.perf_counter() - begin
    log(f'solve_ivp loop (DOP853, rtol {rtol:g}, atol {rtol * 1e-3:g}): {len(points)} points in '
        f'{loop:.2f} s ({loop / len(points) * 1e3:.1f} ms per point, median '
        f'{int(np.median(nfev))} evaluations); payload amplitude, batch vs loop: max relative '
        f'difference {max(diffs):.2e}; limit 5e-3: ' + ('PASS' if max(diffs) < 5e-3 else 'FAIL'))
    return loop / len(points)


DEFAULT_MEASURE = [steady.DEFAULT_PERIODS_MEASURE]


def settling_check(params, result, picks, args, log):
    """Log how much twice the settling periods change the subset's amplitudes."""
    sub = dynamics.Params(*(np.broadcast_to(v, params.hub_mass.shape).ravel()[picks]
                            for v in params))
    longer = steady.steady_amplitudes(sub, periods_settle=2 * args.settle,
                                      periods_measure=args.measure)
    settle_diff = np.max(np.abs(longer.payload - result.payload.ravel()[picks])
                         / longer.payload)
    log(f'settling check: {2 * args.settle:g} instead of {args.settle:g} settling periods '
        f"changes the subset's payload amplitudes by at most {settle_diff:.1e} (relative)")


def main(argv=None):
    """Run the benchmark; return the exit status."""
    args = parse_args(argv)
    if args is None:
        return 1
    DEFAULT_MEASURE[0] = args.measure
    log = print
    gamma, gamma_text = gamma_rule()
    threads = kernels.default_threads()
    log(f'Case III map at n = 1: eta in {ETA_RANGE}, mu in {MU_RANGE}, gamma: {gamma_text}')
    log(f'steady_amplitudes: {args.settle:g} settling + {args.measure:g} measured periods, '
        f'{steady.DEFAULT_STEPS_PER_PERIOD} steps per period, linear steady-state start; '
        f'{os.cpu_count()} CPUs, compiled kernels: '
        + (f'numba {kernels.numba_version()}, {threads} thread(s)' if kernels.available()
           else 'not available (numpy path)'))
    begin = time.perf_counter()
    params, etas, mus = grid(args.size, gamma)
    build = time.perf_counter() - begin
    total = args.size ** 2
    if kernels.available():
        tiny = steady.take_params(params, (slice(0, 1), slice(0, 2)))
        wall, _, _ = timed(lambda: steady.steady_amplitudes(tiny, periods_settle=1,
                                                            periods_measure=1))
        log(f'kernel compile (or load from the numba cache) before timing: {wall:.2f} s')
    runs = {}
    variants = [('numpy batch', {'compiled': False})]
    if kernels.available():
        variants += [('compiled 1 thread', {'threads': 1}),
                     (f'compiled {threads} threads', {'threads': threads})]
    for label, kw in variants:
        wall, cpu, result = timed(lambda: steady.steady_amplitudes(
            params, periods_settle=args.settle, periods_measure=args.measure, **kw),
            1 if label == 'numpy batch' else args.runs)
        steps = int(round(result.t_end / result.step))
        runs[label] = (wall, total * steps / wall, result)
        log(f'batch, {label}: {total} points in {wall:.2f} s ({wall / total * 1e3:.3f} ms per '
            f'point, {total * steps / wall:.3g} trajectory-steps/s, CPU/wall {cpu / wall:.2f}; '
            f'{total * steps / cpu:.3g} per CPU second)')
    label = list(runs)[-1]
    batch, _, result = runs[label]
    log(f'grid built in {build:.2f} s; step {result.step:.4f} s, {result.t_end:.1f} s simulated '
        f'({int(round(result.t_end / result.step))} steps); the batch below is "{label}"')
    numpy_result = runs['numpy batch'][2]
    log(f'compiled vs numpy amplitudes: max relative difference '
        f'{np.max(np.abs(result.payload - numpy_result.payload) / numpy_result.payload):.1e}')
    picks = np.random.default_rng(args.seed).choice(total, size=args.subset, replace=False)
    points = subset_points(params, result, picks)
    log(f'matched accuracy on {args.errors} points (payload amplitude vs DOP853 rtol 1e-11):')
    rtol, batch_error, loop_error = matched_loop(result, points, args, log)
    log(f'batch error {batch_error:.2e}; loop at rtol {rtol:g}: error {loop_error:.2e}')
    per_point_loop = loop_subset(result, points, rtol, log)
    settling_check(params, result, picks, args, log)
    for name, (wall, _, _) in runs.items():
        ratio = per_point_loop / (wall / total)
        log(f'per-point cost ratio loop / batch at matched accuracy, {name}: {ratio:.0f}x'
            + (' (goal >= 200x: ' + ('PASS' if ratio >= 200 else 'FAIL') + ')'
               if name == label else ''))
    log(f'full grid: batch {batch:.1f} s measured (goal < 60 s: '
        + ('PASS' if batch < 60 else 'FAIL') + f'); loop {per_point_loop * total:.0f} s '
        f'EXTRAPOLATED from {args.subset} points')
    log(f'map: payload amplitude {np.degrees(result.payload.min()):.3f} .. '
        f'{np.degrees(result.payload.max()):.3f} deg, absorber '
        f'{np.degrees(result.absorber.min()):.2f} .. {np.degrees(result.absorber.max()):.2f} '
        'deg')
    references(params, result.t_end, result.step,
               {name: rate for name, (_, rate, _) in runs.items()}, log, args.runs, goal=label)
    sizes = (100, 1000) if args.quick else (100, 1000, 10000)
    log('batch cost vs number of points:')
    scaling(sizes, gamma, args.settle, args.measure, log, known={total: batch})
    return 0


if __name__ == '__main__':
    sys.exit(main())
