"""
Cost of the 'optimal' retune per grid length: the global search vs the warm-started one.

The live engine retunes on a grid of cable lengths (``tuning.length_step``, default 0.5 m)
while the cable pays out; in 'optimal' mode each grid length is an H-infinity optimum
(:func:`crane_absorber.tuning.hinf_optimum`). Cold: the global search at every length.
Warm: the first length cold, then each one started from the previous length's optimum, as
the live engine does (:meth:`crane_absorber.live.retune.RetuneGrid.at`). Printed per call:
median and worst wall time, payload FRFs built (the structural cost, independent of the
machine's load), how many warm calls stayed local, and the largest relative difference of
the warm peak from the cold one. The ratio cold / warm of the median times and of the mean
FRF counts comes from this one run.

Also measured: the worst wall time of one live sub-step of a LiveSim in 'optimal' mode
hoisting over the same lengths, after its first (cold) retune.

Run::

    PYTHONPATH=. python3 bench/bench_retune.py
    PYTHONPATH=. python3 bench/bench_retune.py --quick
"""

import argparse
import statistics
import sys
import time

from crane_absorber import model, tuning
from crane_absorber.live import settings as live_settings
from crane_absorber.live.engine import LiveSim

import numpy as np


def cranes():
    """(label, crane): the live defaults' Case III and a Case II from the paper's groups."""
    case3 = live_settings.build_crane(live_settings.complete_settings({}))[0]
    case2, _ = model.case2_from_groups(0.05, 1.0, d1=0.05, d2=0.1, length=20.0,
                                       damping_mode='relative')
    return [('Case III, live defaults (relative damping)', case3),
            ('Case II, mu 0.05, d1 0.05 (relative damping)', case2)]


def timed(func):
    begin = time.perf_counter()
    out = func()
    return time.perf_counter() - begin, out


def compare(crane, lengths):
    """Cold and warm-chained optima over ``lengths``: times, FRF counts, worst peak error."""
    cold_t, cold_n, cold = [], [], []
    for length in lengths:
        dt, out = timed(lambda: tuning.hinf_optimum(crane.with_payload(cable_length=length)))
        cold_t.append(dt)
        cold_n.append(out.evaluations)
        cold.append(out)
    warm_t, warm_n, local, worst = [], [], 0, 0.0
    previous = cold[0]
    for length, reference in zip(lengths[1:], cold[1:]):
        target = crane.with_payload(cable_length=length)
        dt, out = timed(lambda: tuning.hinf_optimum(target, start=previous.crane))
        warm_t.append(dt)
        warm_n.append(out.evaluations)
        local += out.search == 'local'
        worst = max(worst, abs(out.objective - reference.objective) / reference.objective)
        previous = out
    return cold_t[1:], cold_n[1:], warm_t, warm_n, local, worst


def live_stall(crane, lengths, step):
    """
    Return the worst wall time of one LiveSim sub-step hoisting over ``lengths`` (optimal).

    The sub-steps up to the first retune are left out. Also returns the retunes counted.
    """
    settings = {'tuning.mode': 'optimal', 'tuning.length_step': step,
                'hoist.min_length': float(min(lengths)) - step,
                'payload.cable_length': float(lengths[0]),
                'hoist.target_length': float(lengths[-1]), 'hoist.max_speed': 1.0,
                'tuning.mass_speed': 1.0}
    if crane.kind == 'below':
        settings.update({'absorber.kind': 'below', 'payload.mass': crane.payload.mass,
                         'payload.damping': crane.payload.damping,
                         'absorber.mass': crane.absorber.mass,
                         'absorber.length': crane.absorber.length,
                         'absorber.damping': crane.absorber.damping,
                         'absorber.damping_mode': crane.absorber.damping_mode})
    sim = LiveSim(settings)
    sub_step = sim.settings['step']
    # Hoisting at 1 m/s with the default acceleration limit, then a short hold.
    steps = int(((lengths[-1] - lengths[0]) / 1.0 + 5.0) / sub_step)
    worst = 0.0
    retunes = sim.retunes
    for _ in range(steps):
        dt, _ = timed(lambda: sim.run(1))
        worst = max(worst, dt)
    return worst, sim.retunes - retunes


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='fewer lengths')
    parser.add_argument('--step', type=float, default=0.5, help='grid step, m (0.5)')
    args = parser.parse_args(argv)
    span = (16.0, 21.0) if args.quick else (12.0, 32.0)
    lengths = np.arange(span[0], span[1] + 1e-9, args.step)
    print(f'{len(lengths)} grid lengths {span[0]:g}-{span[1]:g} m, step {args.step:g} m')
    for label, crane in cranes():
        cold_t, cold_n, warm_t, warm_n, local, worst = compare(crane, lengths)
        cold_med, warm_med = statistics.median(cold_t), statistics.median(warm_t)
        print(f'\n{label}')
        print(f'  cold: median {cold_med * 1e3:7.2f} ms, worst {max(cold_t) * 1e3:7.2f} ms, '
              f'{np.mean(cold_n):6.1f} FRFs a call')
        print(f'  warm: median {warm_med * 1e3:7.2f} ms, worst {max(warm_t) * 1e3:7.2f} ms, '
              f'{np.mean(warm_n):6.1f} FRFs a call, {local}/{len(warm_t)} local')
        print(f'  ratio cold/warm: time {cold_med / warm_med:5.1f}x, '
              f'FRFs {np.mean(cold_n) / np.mean(warm_n):5.1f}x; '
              f'largest |warm - cold| / cold peak {worst:.1e}')
        stall, retunes = live_stall(crane, lengths, args.step)
        print(f'  LiveSim hoisting in optimal mode: worst sub-step {stall * 1e3:.2f} ms over '
              f'{retunes} warm retunes')
    return 0


if __name__ == '__main__':
    sys.exit(main())
