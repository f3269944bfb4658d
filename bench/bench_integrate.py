"""
Live stepper throughput vs scipy's solve_ivp over the same simulated time, same accuracy.

The paper's Case III at resonance (mu 0.05, gamma 1.39, eta 10, f1 0.002, d1 0.05, d2 0.04,
l1 20 m), started displaced, over ``--duration`` simulated seconds. The stepper's max angle
error against a tight DOP853 run (rtol 1e-12) is measured at the live default step and at a
coarse step; for each, the loosest ``solve_ivp`` tolerance (rtol 10^-k, atol = rtol * 1e-3
rad) whose max error is no larger is found and timed, so both sides are compared at the
same accuracy. Also timed: ``solve_ivp`` restarted every live tick (``--tick``), which is
what replacing the stepper in a live loop would cost. Then the live stepper's own cost: the
compiled kernel (numba) and the inlined Python RK4 it falls back to, in bulk (``advance``), one
call per sub-step (``step_once``, as the live rig calls it) and through the live rig
(``CraneRig.step``: crane and baseline, hoist planning, one 5 ms sub-step per call, a hoist
moving 20 -> 30 m), as multiples of real time; and the first-call delay of a new stepper
(compiled kernel: loaded from numba's cache or compiled). All ratios come from this one run.

Run::

    PYTHONPATH=. python3 bench/bench_integrate.py
    PYTHONPATH=. python3 bench/bench_integrate.py --quick
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

from crane_absorber import dynamics, integrate, kernels, model
import numpy as np
from scipy.integrate import solve_ivp

SAMPLE = 0.1        # s between error samples
X0 = (0.02, 0.05, 0.0, 0.0)


def system():
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04, length=20.0)
    return dynamics.make_params(crane.reduce(), force)


def best_of(runs, func):
    """Smallest wall time of ``runs`` calls of ``func`` and its last result."""
    best, out = float('inf'), None
    for _ in range(runs):
        begin = time.perf_counter()
        out = func()
        best = min(best, time.perf_counter() - begin)
    return best, out


def run_stepper(params, step, duration, compiled=None):
    stepper = integrate.Stepper(params, X0, step=step, compiled=compiled)
    out = [stepper.state]
    for _ in range(int(round(duration / SAMPLE))):
        stepper.advance(SAMPLE)
        out.append(stepper.state)
    return np.array(out)


def run_solve_ivp(params, times, method, rtol):
    sol = solve_ivp(lambda t, x: dynamics.dynamics(t, x, params), (times[0], times[-1]),
                    np.array(X0), method=method, t_eval=times, rtol=rtol, atol=rtol * 1e-3)
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol.y.T, sol.nfev


def run_ticks(params, tick, duration, method, rtol):
    """solve_ivp restarted every live tick, as a live loop without a stepper would."""
    x, t, nfev = np.array(X0), 0.0, 0
    f = (lambda t, x: dynamics.dynamics(t, x, params))
    for _ in range(int(round(duration / tick))):
        sol = solve_ivp(f, (t, t + tick), x, method=method, rtol=rtol, atol=rtol * 1e-3)
        x, t, nfev = sol.y[:, -1], t + tick, nfev + sol.nfev
    return x, nfev


def max_error(states, reference):
    return float(np.max(np.abs(states[:, :2] - reference[:, :2])))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--duration', type=float, default=200.0, help='simulated s')
    parser.add_argument('--coarse', type=float, default=0.05, help='coarse stepper step, s')
    parser.add_argument('--tick', type=float, default=0.02, help='live tick, s')
    parser.add_argument('--runs', type=int, default=3, help='best of this many timings')
    parser.add_argument('--quick', action='store_true', help='50 s, one timing run')
    args = parser.parse_args(argv)
    if args.quick:
        args.duration, args.runs = 50.0, 1
    if not (args.duration >= 10.0 and args.runs >= 1 and args.tick > 0 and args.coarse > 0):
        print('ERROR: need --duration >= 10, --runs >= 1, --tick > 0, --coarse > 0',
              file=sys.stderr)
        return 1
    params = system()
    times = np.arange(int(round(args.duration / SAMPLE)) + 1) * SAMPLE
    reference = integrate.integrate_reference(params, X0, times, rtol=1e-12, atol=1e-14)
    print(f'Case III at resonance, {args.duration:g} s simulated, errors vs DOP853 rtol 1e-12 '
          f'every {SAMPLE:g} s; wall times best of {args.runs}')
    print(f'{"integrator":44s} {"max error, rad":>14s} {"wall, s":>9s} {"steps/s":>9s} '
          f'{"sim s/wall s":>12s}')
    rows = []
    for step in (integrate.DEFAULT_STEP, args.coarse):
        wall, states = best_of(args.runs, lambda: run_stepper(params, step, args.duration))
        error = max_error(states, reference)
        steps = args.duration / step
        print(f'{"Stepper (RK4) h = %g s" % step:44s} {error:14.2e} {wall:9.3f} '
              f'{steps / wall:9.0f} {args.duration / wall:12.0f}')
        # The loosest solve_ivp tolerance that is at least as accurate.
        for method in ('DOP853', 'RK45', 'LSODA'):
            chosen = None
            for k in range(3, 14):
                rtol = 10.0 ** -k
                try:
                    out, nfev = run_solve_ivp(params, times, method, rtol)
                except RuntimeError:
                    continue
                if max_error(out, reference) <= error:
                    chosen = rtol
                    break
            if chosen is None:
                print(f'  solve_ivp {method}: no tolerance down to 1e-13 reaches {error:.1e}')
                continue
            ivp_wall, (out, nfev) = best_of(
                args.runs, lambda: run_solve_ivp(params, times, method, chosen))
            ivp_error = max_error(out, reference)
            print(f'  {"solve_ivp %s rtol %g (%d evaluations)" % (method, chosen, nfev):42s} '
                  f'{ivp_error:14.2e} {ivp_wall:9.3f} {"":9s} '
                  f'{args.duration / ivp_wall:12.0f}   throughput stepper / solve_ivp = '
                  f'{ivp_wall / wall:.2f}')
            rows.append((step, method, chosen, ivp_wall / wall))
    # Live use: one restart per tick.
    span = min(args.duration, 20.0)
    step = integrate.DEFAULT_STEP
    wall, _ = best_of(args.runs, lambda: run_stepper(params, step, span))
    tick_rtol = next((r[2] for r in rows if r[0] == step and r[1] == 'DOP853'), 1e-10)
    tick_wall, (_, nfev) = best_of(
        1, lambda: run_ticks(params, args.tick, span, 'DOP853', tick_rtol))
    print(f'live use over {span:g} s in ticks of {args.tick:g} s: Stepper {span / wall:.0f} '
          f'sim s/wall s; solve_ivp DOP853 rtol {tick_rtol:g} restarted per tick '
          f'{span / tick_wall:.0f} sim s/wall s ({nfev} evaluations): throughput stepper / '
          f'solve_ivp = {tick_wall / wall:.1f}')
    print(f'real-time budget at h = {step:g} s: one stepper uses '
          f'{100.0 * wall / span:.3f} % of a core')
    live_cost(params, args)
    return 0


FIRST_STEPPER = """
import time
from crane_absorber import dynamics, integrate, model
crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05, d2=0.04)
begin = time.perf_counter()
stepper = integrate.Stepper(dynamics.make_params(crane.reduce(), force), (0.02, 0.05, 0, 0))
ready = time.perf_counter()
stepper.step_once()
assert stepper.compiled
print(ready - begin, time.perf_counter() - ready)
"""


def first_stepper_delay():
    """Seconds to make the first Stepper of a fresh process: empty kernel cache, then warm."""
    out = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path), CRANE_ABSORBER_CACHE=cache)
        for _ in range(2):
            done = subprocess.run([sys.executable, '-c', FIRST_STEPPER], env=env,
                                  capture_output=True, text=True, check=True)
            out.append(float(done.stdout.split()[0]))
    return out


def live_cost(params, args):
    """Print the live stepper's cost per path and call pattern as multiples of real time."""
    from crane_absorber.live.hoist import HoistController
    from crane_absorber.live.rig import CraneRig

    h = integrate.DEFAULT_STEP
    span = min(args.duration, 50.0)
    n = int(round(span / h))
    paths = [('inlined Python RK4', False)]
    if kernels.available():
        cold, warm = first_stepper_delay()
        print(f'compiled stepper kernel (numba {kernels.numba_version()}), first Stepper of a '
              f'fresh process (numba import, kernel, before the first tick): {cold:.2f} s with an '
              f'empty kernel cache (compilation), {warm:.2f} s from the cache (every later '
              'process)')
        paths.insert(0, ('compiled kernel', True))
    else:
        print('compiled stepper: numba not available, only the Python path is timed')
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04, length=20.0)
    print(f'live stepper at h = {h:g} s over {span:g} s simulated (x real time = simulated s '
          'per wall s; best of the runs):')
    rates = {}
    for label, compiled in paths:
        def bulk():
            integrate.Stepper(params, X0, step=h, compiled=compiled).advance(span)

        def per_step():
            stepper = integrate.Stepper(params, X0, step=h, compiled=compiled)
            for _ in range(n):
                stepper.step_once()

        def rig():
            hoist = HoistController(20.0, 0.5, 0.3)
            hoist.target = 30.0
            held = os.environ.get(kernels.ENV_JIT)
            os.environ[kernels.ENV_JIT] = '1' if compiled else '0'
            try:
                engine = CraneRig(crane, force, hoist, step=h)
            finally:
                if held is None:
                    del os.environ[kernels.ENV_JIT]
                else:
                    os.environ[kernels.ENV_JIT] = held
            for _ in range(n):
                engine.step()

        for name, func in (('advance (bulk)', bulk), ('step_once per sub-step', per_step),
                           ('CraneRig.step (crane + baseline, hoisting)', rig)):
            wall, _ = best_of(args.runs, func)
            rates[(label, name)] = span / wall
            print(f'  {label:20s} {name:44s} {wall / n * 1e6:7.2f} us per sub-step = '
                  f'{span / wall:8.0f} x real time')
    best = max(v for (label, name), v in rates.items() if name.startswith('step_once'))
    print('goal >= 1000 x real time for one planar crane at 5 ms steps (step_once): '
          + ('PASS' if best >= 1000 else 'FAIL') + f' ({best:.0f}x)')


if __name__ == '__main__':
    sys.exit(main())
