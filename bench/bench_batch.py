"""
Steady-state amplitude map: one batch RK4 over the grid vs a loop of solve_ivp calls.

The paper's Case III map at resonance: a grid of eta x mu (n = 1, d1 = 0.05, d2 = 0.04,
f1 = 0.002, gamma from the corrected Den Hartog rule when crane_absorber.tuning provides it,
else gamma = 1.39), steady payload and absorber amplitudes by
:func:`crane_absorber.studies.steady.steady_amplitudes` (linear steady state as the start,
``--settle`` + ``--measure`` forcing periods). The loop does the same job point by point
with scipy's ``solve_ivp`` (same start, same simulated time, max |angle| over the same
window from the dense output) on a random subset; its full-grid time is *extrapolated* from
the subset. All timings are measured in this one run.

Run::

    PYTHONPATH=. python3 bench/bench_batch.py            # 100 x 100 grid
    PYTHONPATH=. python3 bench/bench_batch.py --quick    # CI size: 20 x 20, 8 loop points
"""

import argparse
import math
import sys
import time

from crane_absorber import dynamics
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
    parser.add_argument('--rtol', type=float, default=1e-6, help='solve_ivp rtol')
    parser.add_argument('--atol', type=float, default=1e-9, help='solve_ivp atol')
    parser.add_argument('--quick', action='store_true', help='20 x 20 grid, 8 loop points')
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args(argv)
    if args.quick:
        args.size, args.subset = 20, 8
    if args.size < 2 or args.subset < 1 or args.subset > args.size ** 2:
        print(f'ERROR: --size {args.size} must be >= 2 and --subset {args.subset} in '
              f'[1, size^2]', file=sys.stderr)
        return None
    return args


def loop_subset(params, result, picks, args, log):
    """Run the subset with solve_ivp; log the agreement; return (loop s, x0)."""
    x0 = steady.linear_steady_state(params)
    diffs, abs_diffs, nfev = [], [], []
    begin = time.perf_counter()
    for flat in picks:
        index = np.unravel_index(flat, params.hub_mass.shape)
        p = point(params, index)
        payload, _, calls = loop_point(p, x0[index], result.t_end, float(result.period[index]),
                                       args.measure, args.rtol, args.atol)
        diffs.append(abs(result.payload[index] - payload) / payload)
        abs_diffs.append(abs(result.payload[index] - payload))
        nfev.append(calls)
    loop = time.perf_counter() - begin
    log(f'solve_ivp loop (DOP853, rtol {args.rtol:g}, atol {args.atol:g}): {args.subset} points '
        f'in {loop:.2f} s ({loop / args.subset * 1e3:.1f} ms per point, median '
        f'{int(np.median(nfev))} evaluations)')
    log(f'payload amplitude, batch vs loop on the subset: max relative difference '
        f'{max(diffs):.2e} (max absolute {max(abs_diffs):.2e} rad); limit 5e-3: '
        + ('PASS' if max(diffs) < 5e-3 else 'FAIL'))
    return loop, x0


def check_loop_and_settling(params, result, picks, x0, args, log):
    """Log the batch's and the loop's errors at tight tolerances, and the settling check."""
    tight = []
    for flat in picks[:min(5, args.subset)]:
        index = np.unravel_index(flat, params.hub_mass.shape)
        p = point(params, index)
        ref, _, _ = loop_point(p, x0[index], result.t_end, float(result.period[index]),
                               args.measure, 1e-11, 1e-13)
        loose, _, _ = loop_point(p, x0[index], result.t_end, float(result.period[index]),
                                 args.measure, args.rtol, args.atol)
        tight.append((abs(result.payload[index] - ref) / ref, abs(loose - ref) / ref))
    log(f'against DOP853 at rtol 1e-11 on {len(tight)} of them: batch max relative error '
        f'{max(t[0] for t in tight):.1e}, loop {max(t[1] for t in tight):.1e}')
    # Settling: the same subset with twice the settling periods, in one small batch.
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
    log = print
    gamma, gamma_text = gamma_rule()
    log(f'Case III map at n = 1: eta in {ETA_RANGE}, mu in {MU_RANGE}, gamma: {gamma_text}')
    log(f'steady_amplitudes: {args.settle:g} settling + {args.measure:g} measured periods, '
        f'{steady.DEFAULT_STEPS_PER_PERIOD} steps per period, linear steady-state start')
    begin = time.perf_counter()
    params, etas, mus = grid(args.size, gamma)
    build = time.perf_counter() - begin
    begin = time.perf_counter()
    result = steady.steady_amplitudes(params, periods_settle=args.settle,
                                      periods_measure=args.measure)
    batch = time.perf_counter() - begin
    total = args.size ** 2
    log(f'batch: {total} points in {batch:.2f} s ({batch / total * 1e3:.3f} ms per point; '
        f'grid built in {build:.2f} s), step {result.step:.4f} s, '
        f'{result.t_end:.1f} s simulated')
    picks = np.random.default_rng(args.seed).choice(total, size=args.subset, replace=False)
    loop, x0 = loop_subset(params, result, picks, args, log)
    check_loop_and_settling(params, result, picks, x0, args, log)
    per_point_loop = loop / args.subset
    ratio = per_point_loop / (batch / total)
    log(f'per-point cost ratio loop / batch: {ratio:.0f}x (goal >= 50x: '
        + ('PASS' if ratio >= 50 else 'FAIL') + ')')
    log(f'full grid: batch {batch:.1f} s measured (goal < 60 s: '
        + ('PASS' if batch < 60 else 'FAIL') + f'); loop {per_point_loop * total:.0f} s '
        f'EXTRAPOLATED from {args.subset} points')
    log(f'map: payload amplitude {np.degrees(result.payload.min()):.3f} .. '
        f'{np.degrees(result.payload.max()):.3f} deg, absorber '
        f'{np.degrees(result.absorber.min()):.2f} .. {np.degrees(result.absorber.max()):.2f} '
        'deg')
    sizes = (100, 1000) if args.quick else (100, 1000, 10000)
    log('batch cost vs number of points:')
    scaling(sizes, gamma, args.settle, args.measure, log, known={total: batch})
    return 0


if __name__ == '__main__':
    sys.exit(main())
