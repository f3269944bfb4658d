"""
The studies on a Dask LocalCluster against one process: speed-up, chunk overhead, growth.

Three measurements, every ratio taken in this one run:

1. **Speed-up** on a side x side nonlinear map (default 200 x 200, the paper's Case III at
   resonance, eta x mu, gamma from the corrected Den Hartog rule, as bench_map.py), the
   whole :func:`crane_absorber.studies.maps.steady_map` (``method='nonlinear'``, the
   default chunk, as ``map --method nonlinear``: each chunk builds its own points, then
   integrates them), three ways:

   - *serial*: in this process, the compiled kernel on one thread
     (``CRANE_ABSORBER_THREADS=1``): one process on one core, the issue's reference;
   - *in-process, threaded*: in this process, the kernel on every core (the default
     without options; the grid build stays on one core, it is Python);
   - *2 local workers* (``--workers 2``): two worker processes of one thread each, each
     worker's kernel on one thread (the executor sets ``CRANE_ABSORBER_THREADS=1`` for
     them; checked on the workers, with the CPU time each used), timed without and with
     the cluster's start-up.

   The maps must be identical (checked; the benchmark fails otherwise and prints the
   largest difference). Also the *ceiling*: two independent processes, each running the whole
   serial map at the same moment, no scheduler at all: 2 x serial / their wall time is what
   this machine's two cores give on this work, the most two workers could reach. The
   serial map, the map on the workers and the ceiling run in turn, ``--rounds`` times
   (default 9): this VM's speed on this work drifts by tens of per cent from one minute to
   the next, so each round compares runs seconds apart, and the medians over
   the rounds are the figures. Also the CPU an idle cluster uses (its background work on
   the cores the chunks share), and the map on the workers at other chunk sizes (with each
   worker's idle time between its chunks).
2. **Overhead per chunk**: 200 chunks that do nothing but carry one map chunk's parameter
   arrays (the default chunk) to a worker and a result back, on the running cluster, against
   the same loop in this process.
3. **Cost growth** 1e4 -> 1e5 -> 1e6 points on 2 workers, each size in a fresh process: the
   ``map`` command's path (:func:`crane_absorber.tools.map.stream`, linear and nonlinear,
   1 settling and 1 measured period, the default chunk, no figure) over a square grid of
   the same map, each chunk building its points on a worker, the CSV written as chunks arrive.
   Reported: wall time per point (and its phases: the builder-only scan for the step and
   the pacer, then the chunks), the peak RSS of the client process (VmHWM; and before the
   run, after the imports, the cluster start-up and a first small map; the scheduler of a
   LocalCluster runs in the client process), the largest worker's peak RSS and RSS after
   the run.

Run::

    PYTHONPATH=. .venv/bin/python bench/bench_distributed.py            # the full figures
    PYTHONPATH=. .venv/bin/python bench/bench_distributed.py --quick    # 60 x 60, 1e3..1e5
"""

import argparse
import contextlib
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

from crane_absorber import kernels
from crane_absorber.studies import execution, maps, steady
from crane_absorber.tools import _common, map as map_tool
import numpy as np

ETA_RANGE = (6.0, 30.0)
MU_RANGE = (0.005, 0.3)
FIXED = {'n': 1.0, 'd1': 0.05, 'd2': 0.04, 'f1': 0.002}
CHUNK = maps.DEFAULT_CHUNK
ROUNDS = 9
"""Rounds of serial, workers and ceiling (the medians are the figures)."""
IDLE_S = 5.0
"""Seconds over which the idle cluster's CPU is measured."""
CHUNK_SIZES = ((625, None), (625, execution.IN_FLIGHT_PER_THREAD), (2500, None), (5000, None),
               (10000, None))
"""Chunk sizes of the map on the workers (after the rounds, once each), and the ordered
window (chunks per thread ahead of the next to hand on; None: AHEAD_PER_THREAD)."""
FIELDS = ('payload', 'absorber', 'baseline', 'frequency', 'valid', 'settled')


def axes(side):
    """Return the map's axes over eta x mu, side values each."""
    return ('eta', np.linspace(*ETA_RANGE, side)), ('mu', np.linspace(*MU_RANGE, side))


def fixed():
    """Return the held inputs (gamma from the corrected rule)."""
    return dict(FIXED, gamma=maps.gamma_rule('corrected'))


def peak_rss_mb():
    """
    Return the peak resident set size of this process, MB.

    Linux's VmHWM, the high-water mark of this program's memory. Not ``ru_maxrss``: across
    an exec that keeps the peak of the process that forked it (the benchmark forks each
    growth size, and Dask its workers), which is not this program's.
    """
    try:
        with open('/proc/self/status', encoding='ascii') as status:
            for line in status:
                if line.startswith('VmHWM:'):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


@contextlib.contextmanager
def kernel_threads(value):
    """Set ``CRANE_ABSORBER_THREADS`` for the block (None: unset), then restore it."""
    name = kernels.ENV_THREADS
    before = os.environ.get(name)
    if value is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = str(value)
    try:
        yield kernels.default_threads()
    finally:
        if before is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = before


def cpu_s():
    """Return the CPU time, user + system, of this process so far, s (every thread)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def nonlinear_map(side, executor=None):
    """Return (wall s, MapResult, CPU s of this process) of the side x side nonlinear map."""
    x, y = axes(side)
    cpu = cpu_s()
    begin = time.perf_counter()
    result = maps.steady_map('tri_pendulum', x, y, fixed(), method='nonlinear', chunk=CHUNK,
                             executor=executor)
    return time.perf_counter() - begin, result, cpu_s() - cpu


def difference(a, b):
    """Return (identical, largest absolute difference) of two maps' fields."""
    same, largest = True, 0.0
    for name in FIELDS:
        u, v = np.asarray(getattr(a, name), float), np.asarray(getattr(b, name), float)
        same = same and np.array_equal(u, v, equal_nan=True)
        both = np.isfinite(u) & np.isfinite(v)
        if np.any(both):
            largest = max(largest, float(np.max(np.abs(u[both] - v[both]))))
        if not np.array_equal(np.isnan(u), np.isnan(v)):
            largest = float('inf')
    same = same and (a.step, a.t_end) == (b.step, b.t_end)
    return bool(same), largest


def worker_cpu():
    """Return (user + system CPU s, threads) of this worker process (run on each worker)."""
    import psutil   # a dependency of distributed

    process = psutil.Process()
    times = process.cpu_times()
    return times.user + times.system, process.num_threads()


def speedup(side, workers, rounds=ROUNDS):
    """
    Return the figures of serial, threaded and ``workers`` local workers on one map.

    The serial map, the map on the workers and the ceiling run one after another in each of
    ``rounds`` rounds: this machine's speed drifts by tens of per cent from one minute to the
    next, so each round's ratios compare runs seconds
    apart and the medians over the rounds are the figures.
    """
    nonlinear_map(6)                         # load the kernel here before timing
    with kernel_threads(None) as threads:
        t_threaded, threaded, cpu_threaded = nonlinear_map(side)
    out = {'side': side, 'points': side * side, 'workers': workers, 'rounds': rounds,
           'threaded_s': t_threaded, 'threaded_threads': threads,
           'threaded_elapsed': threaded.elapsed, 'threaded_cpu_s': cpu_threaded}
    begin = time.perf_counter()
    runner = execution.DaskExecutor.local(workers)
    startup = time.perf_counter() - begin
    rows, identical, largest = [], True, 0.0
    try:
        client = runner.client
        worker_threads = sorted(client.run(kernels.default_threads).values())
        client.run(nonlinear_map, 6)         # each worker loads the kernel (not timed)
        maps.steady_map('tri_pendulum', *axes(4), fixed(), method='nonlinear', chunk=2,
                        executor=runner)
        idle = idle_cpu(set(client.run(os.getpid).values()))
        with SerialCopies(side, workers) as copies:
            for _ in range(rounds):
                with kernel_threads(1) as serial_threads:
                    t_serial, serial, cpu_serial = nonlinear_map(side)
                cpu_before = client.run(worker_cpu)
                t_cluster, cluster, cpu_client = nonlinear_map(side, runner)
                cpu_after = client.run(worker_cpu)
                seconds = copies.run()
                same, diff = difference(serial, cluster)
                identical, largest = identical and same, max(largest, diff)
                rows.append({
                    'serial_s': t_serial, 'serial_elapsed': serial.elapsed,
                    'serial_cpu_s': cpu_serial, 'cluster_s': t_cluster,
                    'cluster_elapsed': cluster.elapsed, 'client_cpu_s': cpu_client,
                    'worker_cpu_s': [cpu_after[w][0] - cpu_before[w][0]
                                     for w in cpu_after if w in cpu_before],
                    'copies_s': seconds, 'speedup': t_serial / t_cluster,
                    'ceiling': workers * t_serial / max(seconds)})
        overhead = chunk_overhead(runner)
        sizes = chunk_sizes(side, runner)
    finally:
        runner.close()
    # The same rounds (without the ceiling) on a cluster with Dask's own settings, once the
    # first is closed: two clusters up at once would each run the other's background work
    # on the same cores.
    plain_rows = []
    with dask_defaults_cluster(workers) as (plain, settings):
        plain.client.run(nonlinear_map, 6)
        idle['dask_defaults'] = dict(idle_cpu(set(plain.client.run(os.getpid).values())),
                                     settings=settings)
        for _ in range(rounds):
            with kernel_threads(1):
                t_serial, serial, _ = nonlinear_map(side)
            t_plain, plain_map, _ = nonlinear_map(side, plain)
            same, diff = difference(serial, plain_map)
            identical, largest = identical and same, max(largest, diff)
            plain_rows.append({'serial_s': t_serial, 'cluster_s': t_plain,
                               'speedup': t_serial / t_plain})
    same_threaded, diff_threaded = difference(serial, threaded)
    median = {name: statistics.median(row[name] for row in rows)
              for name in ('serial_s', 'cluster_s', 'speedup', 'ceiling', 'client_cpu_s')}
    out.update(serial_threads=serial_threads, startup_s=startup,
               worker_kernel_threads=worker_threads, idle=idle, round=rows, median=median,
               reached=statistics.median(row['speedup'] / row['ceiling'] for row in rows),
               speedup=median['speedup'],
               speedup_with_startup=median['serial_s'] / (median['cluster_s'] + startup),
               threaded_speedup=median['serial_s'] / t_threaded,
               over_threaded=t_threaded / median['cluster_s'],
               identical=identical and same_threaded,
               max_difference=max(largest, diff_threaded), overhead=overhead,
               chunk_sizes=sizes, plain_round=plain_rows,
               plain_speedup=statistics.median(row['speedup'] for row in plain_rows))
    return out


def chunk_sizes(side, runner, sizes=CHUNK_SIZES):
    """
    Return the map on the workers at other chunk sizes: wall time and each worker's idle time.

    The idle time of a worker is the sum of the gaps between its chunks (Dask's task
    stream), from its first chunk's start to its last chunk's end. A window other than
    :data:`execution.AHEAD_PER_THREAD` is set for its run only (the shorter window of
    before, for comparison). One map at the first size and window runs first, reported but
    not counted (``'first': True``): the first of these maps idled the workers most, whatever
    its window.
    """
    from distributed import get_task_stream

    x, y = axes(side)
    default = execution.AHEAD_PER_THREAD

    def timed(size, ahead, first=False):
        execution.AHEAD_PER_THREAD = default if ahead is None else ahead
        try:
            with get_task_stream(client=runner.client) as stream:
                begin = time.perf_counter()
                maps.steady_map('tri_pendulum', x, y, fixed(), method='nonlinear',
                                chunk=size, executor=runner)
                wall = time.perf_counter() - begin
        finally:
            execution.AHEAD_PER_THREAD = default
        spans = {}
        for task in stream.data:
            for part in task['startstops']:
                if part['action'] == 'compute':
                    spans.setdefault(task['worker'], []).append((part['start'], part['stop']))
        idle = []
        for items in spans.values():
            items.sort()
            idle.append(sum(max(0.0, b[0] - a[1]) for a, b in zip(items, items[1:])))
        return {'chunk': size, 'chunks': -(-side * side // size), 'wall_s': wall,
                'ahead': default if ahead is None else ahead, 'first': first,
                'idle_s': sorted(idle, reverse=True)}

    return [timed(*sizes[0], first=True)] + [timed(size, ahead) for size, ahead in sizes]


def idle_cpu(workers, seconds=IDLE_S):
    """
    Return the CPU the idle cluster uses, ms per s: this process and each worker process.

    This process holds the local cluster's scheduler and nannies; ``workers`` are the
    process ids of its workers. Measured with psutil over ``seconds`` s of sleep here.
    """
    import psutil   # a dependency of distributed

    me = psutil.Process()
    children = [psutil.Process(pid) for pid in sorted(workers)]

    def used(process):
        times = process.cpu_times()
        return times.user + times.system

    before = [used(p) for p in [me] + children]
    time.sleep(seconds)
    after = [used(p) for p in [me] + children]
    spent = [(b - a) * 1e3 / seconds for a, b in zip(before, after)]
    return {'seconds': seconds, 'client_ms_per_s': spent[0],
            'children_ms_per_s': sorted(spent[1:], reverse=True)}


@contextlib.contextmanager
def dask_defaults_cluster(workers):
    """
    Yield ``(executor, settings)``: a second local cluster with Dask's own settings.

    Started by :meth:`execution.DaskExecutor.local` with, for every setting of
    :data:`execution.LOCAL_CLUSTER_CONFIG`, Dask's own value here (``settings``): what
    those settings change.
    """
    import dask

    settings = {name: dask.config.get(name) for name in execution.LOCAL_CLUSTER_CONFIG}
    with execution.DaskExecutor.local(workers, config=settings) as plain:
        yield plain, settings


def serial_child(side):
    """Child mode: warm up, say 'ready', then run the serial map for each line read."""
    nonlinear_map(6)
    with kernel_threads(1):
        print('ready', flush=True)
        while sys.stdin.readline():
            print(json.dumps({'seconds': nonlinear_map(side)[0]}), flush=True)
    return 0


class SerialCopies:
    """
    ``copies`` independent processes, each running the whole serial map when told: the ceiling.

    Each process runs the serial map (kernel on one thread), all started at the same
    moment after their imports and warm-up: the throughput of this machine's cores on this
    work with no scheduler at all, the most any cluster of ``copies`` workers could reach
    (``copies`` x serial / their wall time). The processes stay up between rounds.
    """

    def __init__(self, side, copies=2):
        self.side, self.copies, self.children = side, copies, []

    def __enter__(self):
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            p for p in (os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        os.environ.get('PYTHONPATH')) if p))
        self.children = [subprocess.Popen([sys.executable, os.path.abspath(__file__),
                                           '--serial-child', '--side', str(self.side)],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          text=True, env=env)
                         for _ in range(self.copies)]
        for child in self.children:
            if child.stdout.readline().strip() != 'ready':
                raise RuntimeError('a serial child did not start')
        return self

    def run(self):
        """Run the serial map in every process at once; return their wall times, s."""
        for child in self.children:
            child.stdin.write('go\n')
            child.stdin.flush()
        return [json.loads(child.stdout.readline())['seconds'] for child in self.children]

    def __exit__(self, *exc):
        for child in self.children:
            child.stdin.close()
            child.wait(timeout=60)
        return False


def carry(params):
    """Do nothing with a chunk's arrays but return one number per point (a chunk function)."""
    return np.zeros(np.shape(params.force_frequency))


def chunk_overhead(runner, count=200):
    """Return the wall time per chunk of ``carry`` on the cluster and in this process."""
    x, y = axes(50)
    built = steady.grid_params(maps.cases.groups_builder('tri_pendulum'), x, y, fixed(),
                               skip_invalid=True)
    flat, _ = steady.flat_params(built.params)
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
    side = int(round(points ** 0.5))
    x, y = axes(side)
    spec = _common.build_case({'case': '3', **FIXED})
    begin = time.perf_counter()
    with execution.DaskExecutor.local(workers) as runner, \
            tempfile.TemporaryDirectory() as folder:
        startup = time.perf_counter() - begin
        small = axes(2 * workers)      # each worker loads the kernel and scipy (the rule)
        begin = time.perf_counter()
        map_tool.stream(spec, *small, os.path.join(folder, 'warm.csv'), gamma_rule='corrected',
                        settle=1, measure=1, chunk=2, executor=runner, preview=False)
        warm = time.perf_counter() - begin
        rss_before = peak_rss_mb()
        path = os.path.join(folder, 'map.csv')
        begin = time.perf_counter()
        _, info, stats, _ = map_tool.stream(spec, x, y, path, gamma_rule='corrected', settle=1,
                                            measure=1, chunk=CHUNK, executor=runner,
                                            preview=False)
        wall = time.perf_counter() - begin
        csv_mb = os.path.getsize(path) / 1e6
        worker_rss = runner.client.run(worker_memory)
    return {'points': info.points, 'side': side, 'wall_s': wall,
            'per_point_us': wall / info.points * 1e6, 'elapsed': info.elapsed,
            'valid': info.valid_points, 'diverged': stats.diverged, 'csv_mb': csv_mb,
            'startup_s': startup, 'warm_s': warm,
            'client_rss_before_mb': rss_before, 'client_peak_rss_mb': peak_rss_mb(),
            'worker_peak_rss_mb': max(peak for peak, _ in worker_rss.values()),
            'worker_rss_after_mb': max(now for _, now in worker_rss.values())}


def worker_memory():
    """Return (peak RSS, RSS now) of this worker process, MB (run on each worker)."""
    import psutil   # a dependency of distributed

    return peak_rss_mb(), psutil.Process().memory_info().rss / 2.0 ** 20


def growth(sizes, workers):
    """Run every size of the growth measurement in a fresh process; return the figures."""
    rows = []
    for points in sizes:
        out = subprocess.run([sys.executable, os.path.abspath(__file__), '--growth-point',
                              str(points), '--workers', str(workers)], check=True,
                             capture_output=True, text=True)
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return rows


def _phases(elapsed):
    return ', '.join(f'{k} {v:.2f} s' for k, v in elapsed.items())


def report_speedup(s, workers):
    """Print the speed-up figures."""
    m = s['median']
    print(f'1. {s["side"]} x {s["side"]} nonlinear map ({s["points"]} points, chunk {CHUNK}, '
          'steady_map method=nonlinear: build + integrate in each chunk), '
          f'{s["rounds"]} rounds of serial, {workers} workers and the ceiling:')
    for k, r in enumerate(s['round'], 1):
        cpu = ', '.join(f'{c:.2f}' for c in r['worker_cpu_s'])
        copies = ', '.join(f'{c:.2f}' for c in r['copies_s'])
        print(f'   round {k}: serial {r["serial_s"]:.2f} s ({_phases(r["serial_elapsed"])}), '
              f'{workers} workers {r["cluster_s"]:.2f} s ({_phases(r["cluster_elapsed"])}; '
              f'CPU s per worker {cpu}, client {r["client_cpu_s"]:.2f}): '
              f'{r["speedup"]:.2f}x; ceiling {r["ceiling"]:.2f}x ({copies} s); reached '
              f'{r["speedup"] / r["ceiling"]:.0%}')
    print(f'   serial: this process, kernel on {s["serial_threads"]} thread; {workers} local '
          f'workers: 1 process, 1 thread each, kernel threads on the workers '
          f'{s["worker_kernel_threads"]}; ceiling: {workers} independent processes, each the '
          f'whole serial map at the same moment, no scheduler ({workers} x serial / their '
          f'wall time: the most {workers} workers could reach here)')
    print(f'   median over the rounds: serial {m["serial_s"]:.2f} s, {workers} workers '
          f'{m["cluster_s"]:.2f} s, speed-up {workers} workers / serial {m["speedup"]:.2f}x '
          f'(goal >= 1.7x; {s["speedup_with_startup"]:.2f}x with the cluster start-up '
          f'{s["startup_s"]:.2f} s), ceiling {m["ceiling"]:.2f}x, the workers reached '
          f'{s["reached"]:.0%} of the ceiling (median of the rounds)')
    plain = ', '.join(f'{r["speedup"]:.2f}x ({r["serial_s"]:.2f} / {r["cluster_s"]:.2f} s)'
                      for r in s['plain_round'])
    print(f"   then {s['rounds']} rounds of serial and the same workers with Dask's own "
          f"settings (not LOCAL_CLUSTER_CONFIG's; the first cluster closed): {plain}; "
          f'median {s["plain_speedup"]:.2f}x')
    print(f'   in-process threaded (kernel on {s["threaded_threads"]} threads): '
          f'{s["threaded_s"]:.2f} s ({_phases(s["threaded_elapsed"])}; CPU '
          f'{s["threaded_cpu_s"]:.2f} s) = {s["threaded_speedup"]:.2f}x the median serial; '
          f'{workers} workers / threaded {s["over_threaded"]:.2f}x')
    i = s['idle']
    children = ', '.join(f'{c:.0f}' for c in i['children_ms_per_s'])
    d = i['dask_defaults']
    names = ', '.join(f'{".".join(k.split(".")[-2:])} {v}' for k, v in d['settings'].items()
                      if 'profile' not in k)
    others = ', '.join(f'{c:.0f}' for c in d['children_ms_per_s'])
    print(f'   the idle cluster over {i["seconds"]:.0f} s: this process (scheduler, nannies, '
          f'client) {i["client_ms_per_s"]:.0f} ms of CPU a second, each worker {children}; '
          f"with Dask's own settings ({names}) {d['client_ms_per_s']:.0f} ms and {others}")
    print(f'   maps identical (serial, threaded, workers, every round): {s["identical"]}, '
          f'largest difference {s["max_difference"]:.3g}')
    median_serial = m['serial_s']
    for row in s['chunk_sizes']:
        idle = ', '.join(f'{v:.2f}' for v in row['idle_s'])
        first = ' (the first of these maps, not counted)' if row['first'] else ''
        print(f'   chunk {row["chunk"]} ({row["chunks"]} chunks, ordered window {row["ahead"]} a '
              f'thread){first} on the workers: '
              f'{row["wall_s"]:.2f} s = {median_serial / row["wall_s"]:.2f}x the median '
              f'serial; each worker idle between its chunks {idle} s')
    o = s['overhead']
    print(f'2. overhead per chunk ({o["chunks"]} chunks carrying {o["bytes_per_chunk"] / 1e3:.0f}'
          f' kB of parameters there and a result back): {o["cluster_ms"]:.2f} ms on the '
          f'cluster, {o["in_process_ms"]:.3f} ms in this process')


def report_growth(rows, workers):
    """Print the growth figures."""
    first = rows[0]
    print(f'3. growth on {workers} workers (map command path: linear + nonlinear, 1 + 1 '
          f'periods, chunk {CHUNK}, CSV streamed, each size in a fresh process):')
    for r in rows:
        print(f'   {r["points"]:>8d} points: {r["wall_s"]:7.2f} s = {r["per_point_us"]:6.1f} us a '
              f'point ({r["wall_s"] / first["wall_s"]:6.1f}x the first for '
              f'{r["points"] / first["points"]:.0f}x the points; {_phases(r["elapsed"])}); '
              f'CSV {r["csv_mb"]:.1f} MB; not counted: cluster start-up {r["startup_s"]:.2f} s, '
              f'first {(2 * workers) ** 2}-point map (the workers load the kernel and scipy) '
              f'{r["warm_s"]:.2f} s; peak RSS client {r["client_peak_rss_mb"]:.0f} MB '
              f'(before the run {r["client_rss_before_mb"]:.0f} MB), largest worker '
              f'{r["worker_peak_rss_mb"]:.0f} MB (after the run '
              f'{r["worker_rss_after_mb"]:.0f} MB)')


def main(argv=None):
    """Print the three measurements (and a JSON line with --json)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='60 x 60 map, 1e3 .. 1e5 points')
    parser.add_argument('--side', type=int, default=None, help='map side (default 200)')
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--rounds', type=int, default=None,
                        help=f'rounds of the speed-up (default {ROUNDS}, 2 with --quick)')
    parser.add_argument('--skip-growth', action='store_true', help='measurements 1 and 2 only')
    parser.add_argument('--skip-speedup', action='store_true', help='measurement 3 only')
    parser.add_argument('--json', action='store_true', help='also print the figures as JSON')
    parser.add_argument('--growth-point', type=int, help=argparse.SUPPRESS)
    parser.add_argument('--serial-child', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.serial_child:
        return serial_child(args.side or 200)
    if args.growth_point:
        print(json.dumps(growth_point(args.growth_point, args.workers)))
        return 0
    side = args.side or (60 if args.quick else 200)
    sizes = (10 ** 3, 10 ** 4, 10 ** 5) if args.quick else (10 ** 4, 10 ** 5, 10 ** 6)
    print(f'{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start; numba '
          f'{kernels.numba_version()}')
    rounds = args.rounds or (2 if args.quick else ROUNDS)
    s = None if args.skip_speedup else speedup(side, args.workers, rounds)
    if s is not None:
        report_speedup(s, args.workers)
    rows = [] if args.skip_growth else growth(sizes, args.workers)
    if rows:
        report_growth(rows, args.workers)
    print(f'load average {os.getloadavg()[0]:.2f} at the end')
    if args.json:
        print(json.dumps({'speedup': s, 'growth': rows}))
    return 0 if s is None or s['identical'] else 1


if __name__ == '__main__':
    sys.exit(main())
