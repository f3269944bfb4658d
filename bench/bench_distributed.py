"""
The studies on a Dask LocalCluster against one process: speed-up, chunk overhead, growth.

Three measurements, every ratio taken in this one run:

1. **Speed-up** of 2 local worker processes over the in-process default on a side x side
   nonlinear map (default 200 x 200, the paper's Case III at resonance, eta x mu, gamma from
   the corrected Den Hartog rule, as bench_map.py): the same
   :func:`crane_absorber.studies.maps.nonlinear_amplitudes` call, chunk 2500, first in
   this process, then on the cluster (its start-up timed apart). The two maps must be
   identical bit for bit (checked; the benchmark fails otherwise).
2. **Overhead per chunk**: 200 chunks that do nothing but carry one map chunk's parameter
   arrays (2500 points) to a worker and a result back, on the running cluster, against
   the same loop in this process.
3. **Cost growth** 1e4 -> 1e5 -> 1e6 points on 2 workers, each size in a fresh process:
   a 100 x 100 grid built once and tiled to the size (the grid build itself is the
   builder's per-point Python loop, about 2 s per 1e4 points, and not what is measured),
   integrated with 1 settling and 1 measured period (a cheap setting, the same for every
   size). Reported: the wall time per point, the peak RSS of the client process, and the
   peak RSS and the RSS after the run of the largest worker. The client holds the input and
   output arrays (linear in the size); a worker holds a few chunks at a time.

Run::

    PYTHONPATH=. .venv/bin/python bench/bench_distributed.py            # the full figures
    PYTHONPATH=. .venv/bin/python bench/bench_distributed.py --quick    # 60 x 60, 1e3..1e5
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import time

from crane_absorber import cases
from crane_absorber.studies import execution, maps, steady
import numpy as np

ETA_RANGE = (6.0, 30.0)
MU_RANGE = (0.005, 0.3)
FIXED = {'n': 1.0, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002}
CHUNK = 2500


def grid(side):
    """Return the Case III map's parameter batch over eta x mu, shape (side, side)."""
    fixed = dict(FIXED, gamma=maps.gamma_rule('corrected'))
    built = steady.grid_params(cases.groups_builder('tri_pendulum'),
                               ('eta', np.linspace(*ETA_RANGE, side)),
                               ('mu', np.linspace(*MU_RANGE, side)), fixed, skip_invalid=True)
    return built.params


def peak_rss_mb():
    """Return the peak resident set size of this process, MB (Linux: ru_maxrss is in kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def carry(params):
    """Do nothing with a chunk's arrays but return one number per point (a chunk function)."""
    return np.zeros(np.shape(params.force_frequency))


def speedup(side, workers):
    """Return the figures of the speed-up of ``workers`` local workers over this process."""
    begin = time.perf_counter()
    params = grid(side)
    build = time.perf_counter() - begin
    begin = time.perf_counter()
    serial = maps.nonlinear_amplitudes(params, chunk=CHUNK)
    t_serial = time.perf_counter() - begin
    begin = time.perf_counter()
    runner = execution.DaskExecutor.local(workers)
    startup = time.perf_counter() - begin
    try:
        begin = time.perf_counter()
        cluster = maps.nonlinear_amplitudes(params, chunk=CHUNK, executor=runner)
        t_cluster = time.perf_counter() - begin
        overhead = chunk_overhead(runner, params)
    finally:
        runner.close()
    same = all(np.array_equal(a, b, equal_nan=True) for a, b in zip(serial, cluster))
    return {'side': side, 'points': side * side, 'workers': workers, 'build_s': build,
            'serial_s': t_serial, 'cluster_s': t_cluster, 'startup_s': startup,
            'speedup': t_serial / t_cluster,
            'speedup_with_startup': t_serial / (t_cluster + startup),
            'identical': bool(same), 'overhead': overhead}


def chunk_overhead(runner, params, count=200):
    """Return the wall time per chunk of ``carry`` on the cluster and in this process."""
    flat, _ = steady.flat_params(params)
    piece = steady.take_params(flat, slice(0, min(CHUNK, flat.force_frequency.size)))
    piece = type(piece)(*(np.array(v) for v in piece))
    chunks = [execution.Chunk((piece,), 1, i) for i in range(count)]
    begin = time.perf_counter()
    execution.run(carry, chunks)
    here = (time.perf_counter() - begin) / count
    begin = time.perf_counter()
    execution.run(carry, chunks, executor=runner)
    there = (time.perf_counter() - begin) / count
    size = sum(np.asarray(v).nbytes for v in piece)
    return {'chunks': count, 'bytes_per_chunk': size, 'cluster_ms': there * 1e3,
            'in_process_ms': here * 1e3}


def growth_point(points, workers):
    """Run one size of the growth measurement in this process; return its figures."""
    base, _ = steady.flat_params(grid(100))
    reps = -(-points // base.force_frequency.size)
    params = type(base)(*(np.tile(np.asarray(v, dtype=float), reps)[:points] for v in base))
    rss_before = peak_rss_mb()
    with execution.DaskExecutor.local(workers) as runner:
        begin = time.perf_counter()
        payload, _, settled, _, _ = maps.nonlinear_amplitudes(
            params, periods_settle=1, periods_measure=1, chunk=CHUNK, executor=runner)
        wall = time.perf_counter() - begin
        worker_rss = runner.client.run(worker_memory)
    return {'points': points, 'wall_s': wall, 'per_point_us': wall / points * 1e6,
            'settled': int(np.sum(settled)), 'client_rss_before_mb': rss_before,
            'client_peak_rss_mb': peak_rss_mb(),
            'worker_peak_rss_mb': max(peak for peak, _ in worker_rss.values()),
            'worker_rss_after_mb': max(now for _, now in worker_rss.values())}


def worker_memory():
    """Return (peak RSS, RSS now) of this worker process, MB (run on each worker)."""
    import psutil   # a dependency of distributed

    return (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            psutil.Process().memory_info().rss / 2.0 ** 20)


def growth(sizes, workers):
    """Run every size of the growth measurement in a fresh process; return the figures."""
    rows = []
    for points in sizes:
        out = subprocess.run([sys.executable, os.path.abspath(__file__), '--growth-point',
                              str(points), '--workers', str(workers)], check=True,
                             capture_output=True, text=True)
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return rows


def main(argv=None):
    """Print the three measurements (and a JSON line with --json)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='60 x 60 map, 1e3 .. 1e5 points')
    parser.add_argument('--side', type=int, default=None, help='map side (default 200)')
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--json', action='store_true', help='also print the figures as JSON')
    parser.add_argument('--growth-point', type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.growth_point:
        print(json.dumps(growth_point(args.growth_point, args.workers)))
        return 0
    side = args.side or (60 if args.quick else 200)
    sizes = (10 ** 3, 10 ** 4, 10 ** 5) if args.quick else (10 ** 4, 10 ** 5, 10 ** 6)
    print(f'{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start')
    s = speedup(side, args.workers)
    print(f'1. {side} x {side} nonlinear map ({s["points"]} points, chunk {CHUNK}): this '
          f'process {s["serial_s"]:.2f} s, {args.workers} local workers {s["cluster_s"]:.2f} s '
          f'-> speed-up {s["speedup"]:.2f}x (goal >= 1.7x); cluster start-up '
          f'{s["startup_s"]:.2f} s ({s["speedup_with_startup"]:.2f}x with it); maps '
          f'identical: {s["identical"]} (grid build {s["build_s"]:.1f} s, not counted)')
    o = s['overhead']
    print(f'2. overhead per chunk ({o["chunks"]} chunks carrying {o["bytes_per_chunk"] / 1e3:.0f}'
          f' kB of parameters there and a result back): {o["cluster_ms"]:.2f} ms on the '
          f'cluster, {o["in_process_ms"]:.3f} ms in this process')
    rows = growth(sizes, args.workers)
    first = rows[0]
    print(f'3. growth on {args.workers} workers (1 + 1 periods, chunk {CHUNK}, each size in a '
          'fresh process):')
    for r in rows:
        print(f'   {r["points"]:>8d} points: {r["wall_s"]:7.2f} s = {r["per_point_us"]:6.1f} us a '
              f'point ({r["wall_s"] / first["wall_s"]:6.1f}x the first for '
              f'{r["points"] / first["points"]:.0f}x the points); peak RSS client '
              f'{r["client_peak_rss_mb"]:.0f} MB (before the run '
              f'{r["client_rss_before_mb"]:.0f} MB), largest worker '
              f'{r["worker_peak_rss_mb"]:.0f} MB (after the run '
              f'{r["worker_rss_after_mb"]:.0f} MB)')
    if args.json:
        print(json.dumps({'speedup': s, 'growth': rows}))
    return 0 if s['identical'] else 1


if __name__ == '__main__':
    sys.exit(main())
