"""
Benchmark of the retune worker's child process (issue 9 item 2): the live loop's wake-up lag.

A 10 ms loop in the main thread (a sleep to the next period, a little numpy work, as a tick)
runs beside a :class:`~crane_absorber.live.retune.RetuneWorker` that retunes 'optimal' over a
grid of cable lengths without pause, once with the search in the worker's thread
(``processes=False``, the GIL shared with the loop) and once in its child process (the
default), once in the thread as the worker's last resort after its child kept dying (the
search sleeping ``THREAD_PAUSE`` before each frequency response), and idle as the reference;
all four in this one run. Printed: p50 / p99 / max of how late the loop woke, ms, and the
ratios thread / child and paced thread / child of the p99.

Usage::

    PYTHONPATH=. python3 bench/bench_retune_child.py [--ticks 600]
"""

import argparse
import sys
import time

from crane_absorber.live import retune
from crane_absorber.live import settings as live_settings
from crane_absorber.live.retune import default_retune, RetuneWorker
import numpy as np


def loop_lag(ticks, period=0.01):
    """Run ``ticks`` periods of a sleeping loop; return how late each wake-up was, s."""
    lags = []
    due = time.monotonic() + period
    for _ in range(ticks):
        while True:
            now = time.monotonic()
            if now >= due:
                break
            time.sleep(min(0.002, due - now))
        lags.append(time.monotonic() - due)
        np.sin(np.arange(100.0)).sum()
        due += period
    return np.array(lags)


def measure(processes, ticks):
    """Return the loop's lags with a busy worker (None: no worker), and whether it stayed busy."""
    if processes is None:
        return loop_lag(ticks), True
    crane = live_settings.build_crane(live_settings.default_settings())[0]
    worker = RetuneWorker(processes=bool(processes))
    if processes == 'paced':                # as after THREAD_AFTER deaths, with no new child
        worker.deaths_in_a_row = retune.THREAD_AFTER
        worker._next_start = float('inf')
    stop = []

    def job(length):
        def run():
            if not stop:
                worker.run(default_retune, crane, 'optimal', length, None)
        return run
    for k in range(400):
        worker.submit(job(20.0 + 0.05 * k))
    time.sleep(2.0)                         # the child started, the search under way
    lags = loop_lag(ticks)
    busy = worker.busy
    stop.append(True)
    worker.close()
    return lags, busy


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--ticks', type=int, default=600)
    args = parser.parse_args(argv)
    p99 = {}
    for label, processes in (('idle (no retune)', None), ('search in the thread', False),
                             ('search in the child process', True),
                             ('search in the paced thread', 'paced')):
        lags, busy = measure(processes, args.ticks)
        ms = lags * 1e3
        p99[processes] = float(np.percentile(ms, 99))
        print(f'{label:28s}: wake-up lag p50 {np.percentile(ms, 50):.3f} ms, p99 '
              f'{p99[processes]:.3f} ms, max {ms.max():.2f} ms'
              f'{"" if busy else " (the worker ran out of work: figures too low)"}',
              flush=True)
    print(f'p99 thread / child: {p99[False] / p99[True]:.1f}x, paced thread / child: '
          f"{p99['paced'] / p99[True]:.1f}x")
    return 0


if __name__ == '__main__':
    sys.exit(main())
