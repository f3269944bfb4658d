"""
Nonlinear steady-amplitude map (the ``map`` command's library) against per-point solve_ivp.

The paper's Case III map at resonance: eta x mu (n = 1, d1 = 0.05, d2 = 0.04, f1 = 0.002,
gamma from the corrected Den Hartog rule at every point), computed by
:func:`crane_absorber.studies.maps.steady_map` (all points in one batch RK4 run, in chunks, linear
steady state as the start). A random subset is redone point by point with scipy's
``solve_ivp`` (DOP853): same start, same simulated time, max |angle| over the same window
sampled densely from the dense output. The amplitudes must agree to 0.5 % (payload and
absorber). The loop runs at **matched accuracy**: the loosest ``rtol`` of 1e-3, 3e-4, 1e-4,
... (``atol = rtol * 1e-3``) whose payload-amplitude error against DOP853 at rtol 1e-11 is no
larger than the map's (both errors printed). The loop's full-grid time is **extrapolated**
from the subset (labelled so); the batch time is measured. The map's integration is compared
in trajectory-steps per second with a naive numpy RK4 and with a C RK4 of the same equations
built here by the system compiler (``bench/reference_rk4.py``), on one core and on all; the
nonlinear map's chunks (each builds its points, at once for the paper's cases, then integrates
them in the batch kernel: the map command's path since the maps are streamed) and the C are
each timed ``--runs`` times and the best counts. Then that cost is measured at about 10^2,
10^3 and 10^4 points.

Run::

    PYTHONPATH=. python3 bench/bench_map.py            # 100 x 100 map, 30 loop points
    PYTHONPATH=. python3 bench/bench_map.py --quick    # 20 x 20 map, 8 loop points, 10^2..
"""

import argparse
import math
import sys
import time

from bench_common import matched_rtol, references
from crane_absorber import cases, dynamics, kernels
from crane_absorber.studies import maps
from crane_absorber.studies import steady
import numpy as np
from scipy.integrate import solve_ivp

ETA_RANGE = (6.0, 30.0)     # above the corrected eta_lim (<= 5.47) for every mu below
MU_RANGE = (0.005, 0.3)
FIXED = {'n': 1.0, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002}
LIMIT = 5e-3


def grid(side):
    """(x axis, y axis, fixed) of a side x side map."""
    fixed = dict(FIXED, gamma=maps.gamma_rule('corrected'))
    return (('eta', np.linspace(*ETA_RANGE, side)), ('mu', np.linspace(*MU_RANGE, side)),
            fixed)


def loop_point(p, x0, t_end, period, measure, rtol, atol):
    """One point with solve_ivp: payload and absorber max |angle| over the last periods."""
    sol = solve_ivp(lambda t, x: dynamics.dynamics(t, x, p), (0.0, t_end), x0,
                    method='DOP853', rtol=rtol, atol=atol, dense_output=True)
    if not sol.success:
        raise RuntimeError(sol.message)
    window = np.linspace(t_end - measure * period, t_end, int(2000 * measure) + 1)
    angles = sol.sol(window)
    return float(np.max(np.abs(angles[0]))), float(np.max(np.abs(angles[1]))), sol.nfev


def batch_time(side, settle, measure):
    """
    Time of the nonlinear map's chunks (``elapsed['chunks']``), s.

    Each chunk builds its own points from the axes (at once: cases.batch_from_groups) and then
    integrates them in the batch kernel: the time includes that build, which the references do
    not do.
    """
    x, y, fixed = grid(side)
    result = maps.steady_map('tri_pendulum', x, y, fixed, method='nonlinear', baseline=False,
                             periods_settle=settle, periods_measure=measure)
    return result.elapsed['chunks']


def parse_args(argv=None):
    """Return the parsed options, or None (after an error message) if they are unusable."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--size', type=int, default=100, help='map side (size x size)')
    parser.add_argument('--subset', type=int, default=30, help='points redone with solve_ivp')
    parser.add_argument('--settle', type=float, default=steady.DEFAULT_PERIODS_SETTLE)
    parser.add_argument('--measure', type=float, default=steady.DEFAULT_PERIODS_MEASURE)
    parser.add_argument('--errors', type=int, default=8,
                        help='points of the subset whose errors are measured (tight DOP853)')
    parser.add_argument('--seed', type=int, default=2)
    parser.add_argument('--runs', type=int, default=2,
                        help='runs of the nonlinear map and of the C: the best time counts')
    parser.add_argument('--quick', action='store_true',
                        help='20 x 20 map, 8 loop points, cost growth to 10^3 points')
    args = parser.parse_args(argv)
    if args.quick:
        args.size, args.subset, args.errors = 20, 8, 4
    args.errors = max(1, min(args.errors, args.subset))
    if args.size < 2 or not 1 <= args.subset <= args.size ** 2:
        print(f'ERROR: --size {args.size} must be >= 2 and --subset {args.subset} in '
              '[1, size^2]', file=sys.stderr)
        return None
    return args


def loop_check(result, params, args, log):
    """Redo a random subset with solve_ivp at matched accuracy; return (worst, s per point)."""
    total = args.size ** 2
    x0 = steady.linear_steady_state(params)
    shape = result.shape
    rng = np.random.default_rng(args.seed)
    points = []
    for flat in rng.choice(total, size=args.subset, replace=False):
        index = np.unravel_index(flat, shape)
        p = dynamics.Params(*(float(np.broadcast_to(v, shape)[index]) for v in params))
        points.append((index, p, x0[index], 2.0 * math.pi / p.force_frequency))
    measured = points[:args.errors]
    refs = [loop_point(p, x, result.t_end, period, args.measure, 1e-11, 1e-13)[:2]
            for _, p, x, period in measured]
    batch_error = max(abs(result.payload[index] - ref[0]) / ref[0]
                      for (index, _, _, _), ref in zip(measured, refs))
    absorber_error = max(abs(result.absorber[index] - ref[1]) / ref[1]
                         for (index, _, _, _), ref in zip(measured, refs))

    def error(rtol):
        return max(abs(loop_point(p, x, result.t_end, period, args.measure, rtol,
                                  rtol * 1e-3)[0] - ref[0]) / ref[0]
                   for (_, p, x, period), ref in zip(measured, refs))

    log(f'matched accuracy on {args.errors} points (payload amplitude vs DOP853 rtol 1e-11):')
    rtol, loop_error = matched_rtol(error, batch_error, log)
    log(f'map error {batch_error:.2e} (absorber {absorber_error:.2e}); loop at rtol {rtol:g}: '
        f'error {loop_error:.2e}')
    diffs, nfev = [], []
    begin = time.perf_counter()
    for index, p, x, period in points:
        payload, absorber, calls = loop_point(p, x, result.t_end, period, args.measure, rtol,
                                              rtol * 1e-3)
        diffs.append((abs(result.payload[index] - payload) / payload,
                      abs(result.absorber[index] - absorber) / absorber))
        nfev.append(calls)
    loop = time.perf_counter() - begin
    diffs = np.array(diffs)
    worst = float(diffs.max())
    per_loop = loop / args.subset
    log(f'solve_ivp loop (DOP853, rtol {rtol:g}, atol {rtol * 1e-3:g}) on {args.subset} '
        f'random points (measured): {loop:.2f} s = {per_loop * 1e3:.1f} ms per point, median '
        f'{int(np.median(nfev))} evaluations')
    log(f'amplitude check, batch vs loop: payload max relative difference '
        f'{diffs[:, 0].max():.2e}, absorber {diffs[:, 1].max():.2e}; limit {LIMIT:.1e}: '
        + ('PASS' if worst < LIMIT else 'FAIL'))
    return worst, per_loop


def growth(nonlinear, args, log):
    """Log the batch cost at about 10^2, 10^3 (and 10^4) points and its growth exponent."""
    sides = (10, 32) if args.quick else (10, 32, 100)
    log('cost growth of the nonlinear map chunks (build + integrate, measured):')
    rows = []
    for side in sides:
        wall = nonlinear if side == args.size else batch_time(side, args.settle, args.measure)
        rows.append((side * side, wall))
        log(f'  {side * side:6d} points: {wall:8.2f} s   {wall / side / side * 1e3:8.3f} ms per '
            'point')
    if len(rows) >= 2:
        (n0, t0), (n1, t1) = rows[0], rows[-1]
        log(f'  growth exponent from {n0} to {n1} points: '
            f'{math.log(t1 / t0) / math.log(n1 / n0):.2f} (1 = linear in the points; below 1 '
            'while the fixed per-step cost of numpy still dominates)')


def main(argv=None):
    """Run the benchmark; return the exit status (2: the amplitudes disagree)."""
    args = parse_args(argv)
    if args is None:
        return 1
    log = print
    total = args.size ** 2
    log(f'Case III map at n = 1: eta {ETA_RANGE} x mu {MU_RANGE}, {args.size} x {args.size} = '
        f'{total} points; gamma: corrected Den Hartog; {args.settle:g} settling + '
        f'{args.measure:g} measured periods, {steady.DEFAULT_STEPS_PER_PERIOD} RK4 steps per '
        'period; compiled kernels: '
        + (f'numba {kernels.numba_version()}, {kernels.default_threads()} thread(s)'
           if kernels.available() else 'not available (numpy path)'))
    x, y, fixed = grid(args.size)
    if kernels.available():
        begin = time.perf_counter()
        batch_time(2, 1, 1)
        log(f'kernel compile (or load from the numba cache) before timing: '
            f'{time.perf_counter() - begin:.2f} s')
    begin = time.perf_counter()
    result = maps.steady_map('tri_pendulum', x, y, fixed, method='both',
                             periods_settle=args.settle, periods_measure=args.measure)
    wall = time.perf_counter() - begin
    log(f'batch map, linear and nonlinear (measured): {wall:.2f} s in all (scan of the points '
        f'for the step {result.elapsed["scan"]:.2f} s, chunks {result.elapsed["chunks"]:.2f} s); '
        f'step {result.step:.4f} s, {result.t_end:.1f} s simulated; '
        f'{int(np.sum(~result.settled))} points diverged')
    times = [batch_time(args.size, args.settle, args.measure) for _ in range(args.runs)]
    nonlinear = min(times)
    log(f'nonlinear map chunks (each builds its points, then integrates them) in {args.runs} '
        f'run(s): ' + ', '.join(f'{t:.2f}' for t in times) + f' s; the best, {nonlinear:.2f} s '
        f'= {nonlinear / total * 1e3:.3f} ms per point, counts (it includes the build of the '
        f'points, which the references below do not do)')
    params = steady.grid_params(cases.groups_builder('tri_pendulum'), x, y, fixed).params
    worst, per_loop = loop_check(result, params, args, log)
    extrapolated = per_loop * total
    log(f'full map with the loop: {extrapolated:.0f} s EXTRAPOLATED from {args.subset} points '
        f'(not run); batch {nonlinear:.1f} s measured; per-point ratio loop / batch at matched '
        f'accuracy {per_loop / (nonlinear / total):.0f}x')
    log(f'nonlinear / linear payload amplitude over the map: '
        f'{np.nanmin(result.payload / result.linear_payload):.4f} .. '
        f'{np.nanmax(result.payload / result.linear_payload):.4f}; absorber '
        f'{np.nanmin(result.absorber / result.linear_absorber):.4f} .. '
        f'{np.nanmax(result.absorber / result.linear_absorber):.4f}')
    steps = int(round(result.t_end / result.step))
    references(params, result.t_end, result.step,
               {'map chunks (build + integrate)': total * steps / nonlinear}, log,
               max(1, args.runs), goal='map chunks (build + integrate)')
    growth(nonlinear, args, log)
    return 0 if worst < LIMIT else 2


if __name__ == '__main__':
    sys.exit(main())
