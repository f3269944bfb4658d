"""
Shared pieces of the batch benchmarks: timing, matched solve_ivp tolerance, the references.

- :func:`timed`: best wall time of a few calls, with the CPU time of that call.
- :func:`matched_rtol`: the loosest solve_ivp tolerance whose error is no larger than the
  batch's (so that a speed ratio compares equal accuracy).
- :func:`references`: the naive numpy and the C RK4 of ``reference_rk4`` on the same batch,
  same steps, and the project's trajectory-steps/s divided by theirs.
"""

import time

from crane_absorber import integrate, kernels
from crane_absorber.studies import steady
import numpy as np
import reference_rk4


def matched_rtol(error, target, log):
    """
    Return ``(rtol, error(rtol))`` of the loosest rtol (1e-3, 3e-4, 1e-4, ...) at ``target``.

    ``error(rtol)`` is the loop's error at that tolerance (atol is the caller's choice); the
    search stops at the first tolerance whose error is <= ``target`` (or at 1e-11).
    """
    for k in range(6, 23):
        rtol = float(f'{10.0 ** (-k / 2):.0e}')      # 1e-3, 3e-4, 1e-4, 3e-5, ...
        value = error(rtol)
        log(f'  solve_ivp DOP853 rtol {rtol:.0e}: error {value:.2e}')
        if value <= target:
            break
    return rtol, value


def timed(func, runs=1):
    """(best wall time of ``runs`` calls, CPU time of that call, result)."""
    best = None
    for _ in range(runs):
        cpu, begin = time.process_time(), time.perf_counter()
        out = func()
        wall = time.perf_counter() - begin
        if best is None or wall < best[0]:
            best = (wall, time.process_time() - cpu, out)
    return best


def references(params, t_end, h, project, log, runs=2, goal=None):
    """
    Time the naive numpy and the C RK4 of the same equations on the same batch, same steps.

    ``project`` maps a label to the project's trajectory-steps/s; the ratios to the
    references are logged, and for the label ``goal`` the issue's goal (>= 0.5 x the
    vectorised C on all threads). The references integrate only: no peak measurement and
    no divergence checks, which the project's batch does on top. Returns {label: steps/s}
    of the references.
    """
    flat, _ = steady.flat_params(params)
    size = flat.hub_mass.shape[0]
    steps = int(round(t_end / h))
    work = size * steps
    reason = reference_rk4.fits(flat)
    out = {}
    if reason is not None:
        log(f'references skipped: the batch is not the system they integrate ({reason})')
        return out
    x0 = steady.linear_steady_state(flat)
    check = slice(0, min(size, 200))
    _, want = integrate.integrate_batch(steady.take_params(flat, check), x0[check],
                                        steps * h, h)
    wall, _, x = timed(lambda: reference_rk4.naive_numpy(flat, x0, steps, h))
    out['naive numpy'] = work / wall
    log(f'naive numpy RK4 of the same equations: {wall:.2f} s = {work / wall:.3g} '
        f"trajectory-steps/s (final states differ from the project's by at most "
        f'{np.max(np.abs(x[check] - want[-1])):.1e} rad)')
    threads = kernels.default_threads()
    for label, flags in (('C', reference_rk4.C_FLAGS), ('C SIMD', reference_rk4.SIMD_FLAGS)):
        lib, text = reference_rk4.build_c(flags)
        if lib is None:
            log(f'{label}: {text}')
            continue
        log(f'{label}: {text}')
        for n in sorted({1, threads}):
            wall, cpu, x = timed(lambda: reference_rk4.run_c(lib, flat, x0, steps, h, n), runs)
            out[f'{label} {n} thr'] = work / wall
            log(f'  {n} thread(s): {wall:.2f} s = {work / wall:.3g} trajectory-steps/s (CPU/wall '
                f'{cpu / wall:.2f}; {work / cpu:.3g} per CPU second); final states within '
                f"{np.max(np.abs(x[check] - want[-1])):.1e} rad of the project's")
    log('(the references integrate only; the project also tracks the peaks of the '
        'measurement window and checks for divergence every '
        f'{integrate.BATCH_CHECK_EVERY} steps)')
    for name, rate in project.items():
        log(f'{name}: ' + ', '.join(f'/ {ref} = {rate / value:.2f}'
                                    for ref, value in out.items()))
    simd = f'C SIMD {threads} thr'
    if goal in project and simd in out:
        ratio = project[goal] / out[simd]
        log(f'goal: {goal} / {simd} = {ratio:.2f} (>= 0.5: '
            + ('PASS' if ratio >= 0.5 else 'FAIL') + ')')
    return out
