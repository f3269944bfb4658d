"""
Identify one hour of 100 Hz sway (360,000 samples) and time it against the 5 s goal.

The record: the payload angle of a hanging-absorber crane (Case II, 20 m cable, 10 % absorber)
driven by white side force, output only, with 5 % measurement noise. Printed beside it, as a
baseline measured in the same run on the same machine: one FFT of the record
(``numpy.fft.rfft`` of 360,000 samples) and one ``scipy.signal.welch`` of it.

Run: ``PYTHONPATH=. python bench/bench_identify.py``
"""

import math
import time

from crane_absorber import linear, model
from crane_absorber.identification import identify, Record
import numpy as np
import scipy.signal

GOAL = 5.0
RATE = 100.0
HOURS = 1.0


def record(seed=0):
    """Return an hour of the payload angle at 100 Hz (the linear model, white side force)."""
    lin = linear.linearize(model.case2_from_groups(0.1, 0.8, d1=0.004, d2=0.05, length=20.0))
    minv = np.linalg.inv(lin.mass)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ lin.stiffness, -minv @ lin.damping]])
    b = np.concatenate([np.zeros(2), minv @ lin.force_input])[:, None]
    c = np.array([[1.0, 0.0, 0.0, 0.0]])
    sys_d = scipy.signal.cont2discrete((a, b, c, np.zeros((1, 1))), 1 / RATE)
    n = int(HOURS * 3600 * RATE)
    rng = np.random.default_rng(seed)
    _, y, _ = scipy.signal.dlsim(sys_d[:4] + (1 / RATE,), 100.0 * rng.standard_normal(n))
    y = y[:, 0]
    return np.arange(n) / RATE, y + 0.05 * y.std() * rng.standard_normal(n), lin


def best_of(call, repeat=3):
    """Least wall time of ``repeat`` calls (the first pays for imports), s, and the result."""
    best, out = math.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = call()
        best = min(best, time.perf_counter() - start)
    return best, out


def main():
    """Print the times and PASS/FAIL against the goal."""
    t, y, lin = record()
    fft, _ = best_of(lambda: np.fft.rfft(y))
    welch, _ = best_of(lambda: scipy.signal.welch(y, RATE, nperseg=len(y) // 4))
    took, result = best_of(lambda: identify(Record(t, y, 'payload_swing')))
    lam = lin.damped_modes()
    print(f'record: {len(y)} samples ({HOURS:g} h at {RATE:g} Hz), method {result.method}')
    for mode in result.modes:
        print(f'  mode {mode.frequency:.5f} Hz  damping {mode.damping_ratio:.4f}')
    print('  true ' + ', '.join(f'{abs(v) / (2 * math.pi):.5f} Hz / {-v.real / abs(v):.4f}'
                                for v in lam))
    print(f'baseline: one rfft of the record {fft * 1e3:.1f} ms, one welch {welch * 1e3:.1f} ms')
    print(f'identify: {took:.3f} s ({took / fft:.0f} x the rfft), goal {GOAL:g} s: '
          + ('PASS' if took <= GOAL else 'FAIL'))


if __name__ == '__main__':
    main()
