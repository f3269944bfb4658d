"""
Spatial vs planar model: live stepping and batch RK4 throughput, measured in one run.

The same cranes run through the planar integrators (:mod:`crane_absorber.integrate`) and the
spatial ones (:mod:`crane_absorber.spatial.integrate`), from the same in-plane start with a
small out-of-plane swing added for the spatial run:

- live: one ``Stepper`` each, the paper's Case III at resonance (mu 0.05, gamma 1.39, eta 10,
  f1 0.002, d1 0.05, d2 0.04, l1 20 m) and Case II (mu 0.05, eta 1), at the live default step,
  over ``--duration`` simulated seconds: steps/s and the real-time factor;
- live sub-step: what the live loop calls once a sub-step, in µs a call, on the same cranes:
  the parts of the live line (making a ``Stepper``; ``advance`` a sub-step, the steps alone),
  ``Stepper.step_once`` and the rig's sub-step (``CraneRig.step`` / ``SpatialRig.step``: the
  crane, its payload-alone baseline and the rig's own work), with the hoist still and with
  the hoist moving (new parameters, packed again, every sub-step);
- batch: ``integrate_batch`` over ``--cranes`` cranes of each kind (mu swept over 0.01...0.3),
  ``--batch-duration`` simulated seconds at the live step: crane-steps/s (the planar numpy
  batch; the spatial one in numpy and compiled);
- steady: the steady engines, :func:`crane_absorber.studies.steady.steady_amplitudes` and
  :func:`crane_absorber.spatial.steady.steady_amplitudes`, on the same ``--cranes`` cranes
  (their defaults: 40 steps per period, ``--settle`` + 3 periods): grid points/s (the spatial
  one with its numpy tracker and compiled: the vectorised kernel of
  :mod:`crane_absorber.spatial.vector`);
- the spatial kernel against the spatial C reference (``bench/reference_spatial_rk4.py``: C
  emitted from the kernel's own generated RK4 lines, OpenMP over blocks, ``omp simd`` over the
  cranes, compiled here by the system compiler; skipped with a note without one): the same
  cranes, start and steps as the steady engine, crane-steps/s on all threads, the kernel with
  its measurement and checks, the C with neither.

Every figure is a best of ``--runs`` wall times from this run; the ratios are spatial / planar.
The spatial model also integrates the out-of-plane axis (8 states instead of 4).

Run::

    PYTHONPATH=. python3 bench/bench_spatial.py
    PYTHONPATH=. python3 bench/bench_spatial.py --quick
"""

import argparse
import sys
import time

from crane_absorber import dynamics, integrate, kernels, model
from crane_absorber.live.hoist import HoistController
from crane_absorber.live.rig import CraneRig
from crane_absorber.live.spatial_rig import SpatialRig
from crane_absorber.spatial import integrate as spatial_integrate
from crane_absorber.spatial import model as spatial_model
from crane_absorber.spatial import steady as spatial_steady
from crane_absorber.spatial import vector
from crane_absorber.studies import steady
import numpy as np
import reference_spatial_rk4

STEP = integrate.DEFAULT_STEP


def crane_of(kind, mu):
    if kind == 'case3':
        return model.case3_from_groups(mu, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05, d2=0.04,
                                       length=20.0)
    return model.case2_from_groups(mu, 1.0, lam=0.002, n=1.0, d1=0.05, d2=0.04, length=20.0)


PLANAR_X0 = (0.02, 0.05, 0.0, 0.0)
SPATIAL_X0 = (0.02, 0.01, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0)


def best_of(runs, func):
    """Smallest wall time of ``runs`` calls of ``func``."""
    best = float('inf')
    for _ in range(runs):
        begin = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - begin)
    return best


def live(kind, duration, runs):
    crane, force = crane_of(kind, 0.05)
    planar_p = dynamics.make_params(crane.reduce(), force)
    spatial_p = spatial_model.make_params(crane, force)
    x0 = SPATIAL_X0 if kind == 'case3' else SPATIAL_X0[:3] + (0.01,) + SPATIAL_X0[4:]

    def planar():
        integrate.Stepper(planar_p, PLANAR_X0, STEP).advance(duration)

    def spatial():
        spatial_integrate.Stepper(spatial_p, x0, STEP).advance(duration)

    return best_of(runs, planar), best_of(runs, spatial)


def per_call(runs, calls, func):
    """Smallest wall time of ``calls`` calls of ``func`` (best of ``runs``), µs a call."""
    def many():
        for _ in range(calls):
            func()
    return best_of(runs, many) / calls * 1e6


def live_substep(kind, calls, runs):
    """
    µs a call of step_once and of the rig's sub-step, planar and spatial.

    Returns (planar, spatial) pairs: a Stepper made, advance a sub-step (the steps alone, an
    existing Stepper), step_once, the rig's sub-step with the hoist still and hoisting. The
    hoisting rigs go down and up between 15 and 25 m, a new target at each end.
    """
    crane, force = crane_of(kind, 0.05)
    x0 = SPATIAL_X0 if kind == 'case3' else SPATIAL_X0[:3] + (0.01,) + SPATIAL_X0[4:]
    planar_p = dynamics.make_params(crane.reduce(), force)
    spatial_p = spatial_model.make_params(crane, force)
    planar = integrate.Stepper(planar_p, PLANAR_X0, STEP)
    spatial = spatial_integrate.Stepper(spatial_p, x0, STEP)
    made = (per_call(runs, 20, lambda: integrate.Stepper(planar_p, PLANAR_X0, STEP)),
            per_call(runs, 20, lambda: spatial_integrate.Stepper(spatial_p, x0, STEP)))

    def advance(stepper, start):
        def run():
            stepper.reset(start, 0.0)
            stepper.advance(calls * STEP)
        return lambda: best_of(runs, run) / calls * 1e6

    alone = (advance(planar, PLANAR_X0)(), advance(spatial, x0)())
    once = (per_call(runs, calls, planar.step_once), per_call(runs, calls, spatial.step_once))

    def rig_step(rig, hoisting):
        hoist = rig.hoist
        if not hoisting:
            return rig.step

        def step():
            if not hoist.moving:
                hoist.target = 15.0 if hoist.length > 20.0 else 25.0
            rig.step()
        return step

    rigs = []
    for hoisting in (False, True):
        pair = (CraneRig(crane, force, HoistController(20.0, 0.5, 0.3), state=PLANAR_X0),
                SpatialRig(crane, force, HoistController(20.0, 0.5, 0.3), state=x0))
        rigs.append(tuple(per_call(runs, calls, rig_step(r, hoisting)) for r in pair))
    return made, alone, once, rigs[0], rigs[1]


def batch_params(kind, cranes):
    """Return the planar and the spatial Params of ``cranes`` cranes of ``kind`` (mu varies)."""
    built = [crane_of(kind, mu) for mu in np.linspace(0.01, 0.3, cranes)]
    return (dynamics.stack_params([dynamics.make_params(c.reduce(), f) for c, f in built]),
            spatial_model.stack_params([spatial_model.make_params(c, f) for c, f in built]))


def batch(kind, cranes, duration, runs):
    planar_p, spatial_p = batch_params(kind, cranes)

    def planar():
        integrate.integrate_batch(planar_p, PLANAR_X0, duration, STEP)

    def spatial_numpy():
        spatial_integrate.integrate_batch(spatial_p, SPATIAL_X0, duration, STEP, compiled=False)

    def spatial_compiled():
        spatial_integrate.integrate_batch(spatial_p, SPATIAL_X0, duration, STEP, compiled=True)

    spatial_integrate.integrate_batch(spatial_p, SPATIAL_X0, STEP, STEP,
                                      compiled=True)        # compiled (or loaded) first
    return (best_of(runs, planar), best_of(runs, spatial_numpy),
            best_of(runs, spatial_compiled))


def steady_engines(kind, cranes, settle, runs):
    planar_p, spatial_p = batch_params(kind, cranes)

    def planar():
        steady.steady_amplitudes(planar_p, periods_settle=settle)

    def spatial(compiled):
        return lambda: spatial_steady.steady_amplitudes(spatial_p, periods_settle=settle,
                                                        compiled=compiled)

    spatial(True)()                         # the kernels compiled (or loaded) first
    return best_of(runs, planar), best_of(runs, spatial(False)), best_of(runs, spatial(True))


def kernel_and_c(kind, cranes, settle, runs):
    """
    Time the spatial steady kernel and the C reference on the steady engine's run.

    Returns ``(steps, kernel wall, [(label, wall or None, text, max |x_C - x_kernel|)])``.
    """
    _, params = batch_params(kind, cranes)
    out = spatial_steady.steady_amplitudes(params, periods_settle=settle, periods_measure=3)
    steps = int(round(out.t_end / out.step))
    h = out.step
    spec = vector.spec_of(params)
    x0 = np.ascontiguousarray(spatial_steady.linear_steady_state(params, 0.0))
    fields = np.array([np.broadcast_to(np.asarray(getattr(params, f), dtype=float), (cranes,))
                       for f in spec.variables])
    start = out.t_end - 3.0 * out.period
    first = max(0, int(np.floor(float(np.min(start)) / h)) - 1)
    threads = kernels.default_threads()
    state = []

    def kernel():
        state[:] = [vector.steady_batch(spec, x0, fields, start, first, steps, h,
                                        integrate.BATCH_CHECK_EVERY, integrate.MAX_ANGLE_RATE,
                                        threads)[1]]

    kernel()
    wk = best_of(runs, kernel)
    rows = []
    for label, flags in (('C', reference_spatial_rk4.C_FLAGS),
                         ('C SIMD', reference_spatial_rk4.SIMD_FLAGS)):
        lib, text = reference_spatial_rk4.build(spec, flags)
        if lib is None:
            rows.append((label, None, text, None))
            continue
        final = reference_spatial_rk4.run(lib, spec, params, x0, steps, h, threads)
        wall = best_of(runs, lambda: reference_spatial_rk4.run(lib, spec, params, x0, steps, h,
                                                               threads))
        rows.append((label, wall, text, float(np.max(np.abs(final - state[0])))))
    return steps, wk, rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--duration', type=float, default=20.0, help='live, simulated s')
    parser.add_argument('--cranes', type=int, default=2000, help='cranes per batch')
    parser.add_argument('--batch-duration', type=float, default=5.0, help='batch, simulated s')
    parser.add_argument('--settle', type=float, default=10.0, help='steady: settling periods')
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('--quick', action='store_true', help='CI size')
    args = parser.parse_args(argv)
    if args.quick:
        args.duration, args.cranes, args.batch_duration, args.runs = 4.0, 200, 1.0, 1
        args.settle = 2.0
    if (args.duration <= 0 or args.cranes < 1 or args.batch_duration <= 0 or args.runs < 1
            or args.settle < 0):
        print('ERROR: need --duration > 0, --cranes >= 1, --batch-duration > 0, --runs >= 1, '
              '--settle >= 0', file=sys.stderr)
        return 1
    steps = int(round(args.duration / STEP))
    print(f'live Stepper, h = {STEP:g} s, {args.duration:g} s simulated ({steps} steps), '
          f'best of {args.runs}')
    print(f'{"system":10s} {"planar steps/s":>15s} {"x real time":>11s} '
          f'{"spatial steps/s":>16s} {"x real time":>11s} {"spatial/planar":>15s}')
    for kind in ('case3', 'case2'):
        wp, ws = live(kind, args.duration, args.runs)
        print(f'{kind:10s} {steps / wp:15.0f} {args.duration / wp:11.0f} {steps / ws:16.0f} '
              f'{args.duration / ws:11.0f} {wp / ws:15.3f}')
    print(f'\nlive sub-step, one call a sub-step, µs a call ({steps} calls), best of '
          f'{args.runs}; the ratio is planar / spatial time (speed spatial/planar)')
    print(f'{"system":10s} {"call":22s} {"planar":>8s} {"spatial":>8s} {"spatial/planar":>15s}')
    for kind in ('case3', 'case2'):
        rows = live_substep(kind, steps, args.runs)
        for label, (tp, ts) in zip(('Stepper made', 'advance, a sub-step', 'Stepper.step_once',
                                    'rig step, hoist still', 'rig step, hoisting'), rows):
            print(f'{kind:10s} {label:22s} {tp:8.2f} {ts:8.2f} {tp / ts:15.3f}')
    bsteps = int(round(args.batch_duration / STEP))
    print(f'\nbatch integrate_batch, {args.cranes} cranes x {bsteps} steps, best of '
          f'{args.runs}')
    print('crane-steps/s: planar numpy (specialised RHS), spatial numpy, spatial compiled '
          '(spatial.kernels, all threads)')
    print(f'{"system":10s} {"planar":>11s} {"spatial":>11s} {"compiled":>11s} '
          f'{"spatial/planar":>15s} {"compiled/planar":>16s} {"compiled/numpy":>15s}')
    for kind in ('case3', 'case2'):
        wp, ws, wc = batch(kind, args.cranes, args.batch_duration, args.runs)
        work = args.cranes * bsteps
        print(f'{kind:10s} {work / wp:11.3e} {work / ws:11.3e} {work / wc:11.3e} '
              f'{wp / ws:15.3f} {wp / wc:16.3f} {ws / wc:15.1f}')
    print(f'\nsteady engines, {args.cranes} cranes, {args.settle:g} + 3 periods, best of '
          f'{args.runs}')
    print('points/s: planar (compiled kernel), spatial with the numpy tracker, spatial '
          'compiled (spatial.vector kernel), all threads')
    print(f'{"system":10s} {"planar":>11s} {"spatial":>11s} {"compiled":>11s} '
          f'{"spatial/planar":>15s} {"compiled/planar":>16s} {"compiled/numpy":>15s}')
    for kind in ('case3', 'case2'):
        wp, ws, wc = steady_engines(kind, args.cranes, args.settle, args.runs)
        n = args.cranes
        print(f'{kind:10s} {n / wp:11.1f} {n / ws:11.1f} {n / wc:11.1f} {wp / ws:15.3f} '
              f'{wp / wc:16.3f} {ws / wc:15.1f}')
    threads = kernels.default_threads()
    print(f'\nspatial kernel vs spatial C reference, {args.cranes} cranes, the steady run '
          f'({args.settle:g} + 3 periods), {threads} threads, best of {args.runs}')
    print('crane-steps/s: the kernel (RK4, measurement, checks), the C RK4 of the same '
          'generated lines (no measurement, no checks)')
    notes = []
    for kind in ('case3', 'case2'):
        steps, wk, rows = kernel_and_c(kind, args.cranes, args.settle, args.runs)
        work = args.cranes * steps
        parts = [f'{kind:10s} kernel {work / wk:11.3e}']
        for label, wall, text, diff in rows:
            if wall is None:
                parts.append(f'{label}: skipped')
            else:
                parts.append(f'{label} {work / wall:11.3e} kernel/{label} {wall / wk:6.2f}')
                notes.append(f'{kind} {label}: {text}; final states within {diff:.1e} of '
                             'those of the kernel')
            if wall is None and text not in notes:
                notes.append(text)
        print('  '.join(parts))
    for note in notes:
        print(f'  {note}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
