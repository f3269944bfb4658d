"""
The studies on a Dask LocalCluster (worker processes on 127.0.0.1): identical results.

Every study gives the same arrays, bit for bit, in this process, on one worker, on two
workers and with any chunk size; a worker killed mid-map is survived with the same map;
an interrupt cancels the chunks on the cluster. The real command-line scheduler and workers
are in test/tools/test_cluster_tools.py.
"""

import os
import signal
import threading
import time
import traceback

from crane_absorber import cases, execution
from crane_absorber.studies import maps
import numpy as np
import pytest
import study_runs as here

pytest.importorskip('distributed')

pytestmark = [pytest.mark.cluster, pytest.mark.slow]
FIXED = {'mu': 0.05, 'd2': 0.1, 'lam': 0.04, 'd1': 0.02}
X = ('eta', np.linspace(0.7, 1.4, 6))
Y = ('n', np.linspace(0.85, 1.2, 5))


@pytest.fixture(scope='module')
def two_workers():
    """Start a LocalCluster of two worker processes; stop it after the module."""
    runner = execution.DaskExecutor.local(2)
    yield runner
    runner.close()


def small_map(**options):
    """Return a 6 x 5 Case II map over eta and n (rows of different forcing frequencies)."""
    return maps.steady_map('below', X, Y, FIXED, periods_settle=4, periods_measure=1,
                           **options)


def assert_same_map(a, b):
    for name in ('linear_payload', 'linear_absorber', 'payload', 'absorber', 'baseline',
                 'frequency', 'valid', 'settled'):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.step, a.t_end) == (b.step, b.t_end)


def test_a_map_is_the_same_on_two_workers_with_any_chunk(two_workers):
    serial = small_map(chunk=1000)
    assert np.all(serial.settled)
    for chunk in (1, 4, 30):
        calls = []
        on_cluster = small_map(chunk=chunk, executor=two_workers,
                               progress=lambda d, t: calls.append((d, t)))
        assert_same_map(on_cluster, serial)
        assert len(calls) == -(-30 // chunk) and calls[-1] == (30, 30)
        assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert two_workers.workers == 2 and 'local cluster: 2 workers' in two_workers.describe()


def test_a_map_is_the_same_on_one_worker():
    with execution.DaskExecutor.local(1) as one:
        assert_same_map(small_map(chunk=7, executor=one), small_map(chunk=1000))


def test_a_failing_point_on_a_worker_is_reported_like_here(two_workers):
    """A chunk that raises on a worker: the same ChunkError as in this process."""
    from crane_absorber import errors

    params = cases.groups_builder('below')
    grid = maps.steady.grid_params(params, X, Y, FIXED)
    bad = np.array(np.broadcast_to(grid.params.force_frequency, grid.valid.shape))
    bad[2, 3] = -1.0           # rejected inside the chunk by steady_amplitudes' own check
    p = grid.params._replace(force_frequency=bad)
    flat, _ = maps.steady.flat_params(p)
    pacer = maps.pacer_params(flat._replace(force_frequency=np.abs(flat.force_frequency)))
    chunks = [execution.Chunk((maps.steady.take_params(flat, part), 0.05, 1.0, 1.0, pacer),
                              part.stop - part.start, part.start)
              for part in execution.split(30, 4)][3:5]      # points 12..19
    for runner in (None, two_workers):
        with pytest.raises(errors.ChunkError) as info:
            execution.run(maps.nonlinear_chunk, chunks, executor=runner, label='map')
        assert str(info.value).startswith('map: chunk 0 failed at point 15: ParameterError: '
                                          'force_frequency = -1.0')


def _wait(condition, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return False


def broken(values):
    """Fail with a bug (not an error of the package): a chunk function."""
    return values.no_such_attribute


def test_a_bug_in_a_chunk_on_a_worker_is_not_hidden_and_keeps_its_traceback(two_workers):
    with pytest.raises(AttributeError, match='no_such_attribute') as info:
        execution.run(broken, [execution.Chunk((np.zeros(2),), 2)], executor=two_workers)
    assert 'in broken' in ''.join(traceback.format_tb(info.tb))
    assert maps.steady_map is not None and two_workers.workers == 2     # the cluster lives on


def test_an_interrupt_cancels_the_chunks_on_the_cluster(two_workers):
    client = two_workers.client

    def interrupt(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        small_map(chunk=1, executor=two_workers, progress=interrupt)
    # Nothing of the study is left on the scheduler (cancelled, not run to the end).
    assert _wait(lambda: client.run_on_scheduler(
        lambda dask_scheduler: len(dask_scheduler.tasks)) == 0)
    # The cluster is still usable afterwards.
    assert_same_map(small_map(chunk=10, executor=two_workers), small_map(chunk=1000))


def test_a_worker_killed_mid_map_is_survived_with_the_identical_map():
    """Kill the process of a worker that is running a chunk; Dask re-runs its chunks."""
    # Chunks long against a round trip (about 50 ms each here), so that a worker is busy
    # when a result comes back: a worker is sent its next chunk only when it is free.
    settle = 2000
    serial = maps.steady_map('below', X, Y, FIXED, periods_settle=settle, periods_measure=1,
                             chunk=1000)
    with execution.DaskExecutor.local(2) as runner:
        client = runner.client
        pids = client.run(os.getpid)
        killed = {}

        def kill_once(done, total):
            if killed:
                return
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                killed[busy[0]] = pids[busy[0]]
                os.kill(pids[busy[0]], signal.SIGKILL)

        result = maps.steady_map('below', X, Y, FIXED, periods_settle=settle,
                                 periods_measure=1, chunk=2, executor=runner,
                                 progress=kill_once)
        assert killed, 'no worker was busy when the first chunk came back'
        (address, pid), = killed.items()
        assert pid not in client.run(os.getpid).values()     # that process is gone
        lost = client.run_on_scheduler(
            lambda dask_scheduler: [event for event in dask_scheduler.get_events('all')
                                    if 'remove-worker' in str(event)])
        assert lost, 'the scheduler saw no worker leave'
    assert_same_map(result, serial)


def test_a_sweep_a_monte_carlo_and_a_design_chart_are_the_same_on_two_workers(two_workers):
    from crane_absorber.studies import continuation

    cranes, n = here.sweep_cranes()
    kw = {'periods_settle': 2, 'periods_measure': 1, 'backend': 'scalar'}
    here.assert_same_sweep(continuation.sweep(cranes, n, executor=two_workers, **kw),
                           continuation.sweep(cranes, n, **kw))
    # Refined where a zone is thin: the grid is decided from the results, the same here.
    refined = dict(kw, zone_points=6)
    here_refined = continuation.sweep(cranes, n, **refined)
    assert here_refined.frequency.shape[1] > n.size
    here.assert_same_sweep(continuation.sweep(cranes, n, executor=two_workers, **refined),
                           here_refined)
    serial, cluster = here.run_monte_carlo(), here.run_monte_carlo(executor=two_workers,
                                                                   chunk=2)
    for name in here.MC_FIELDS:
        np.testing.assert_array_equal(getattr(cluster, name), getattr(serial, name))
    here.assert_same_chart(here.run_design_chart(executor=two_workers),
                           here.run_design_chart())


def test_a_study_whose_chunks_are_cancelled_elsewhere_is_a_cluster_error():
    """Its tasks cancelled on the scheduler (as when the connection is lost): ClusterError."""
    from crane_absorber import errors
    from distributed import Future

    with execution.DaskExecutor.local(1) as runner:
        client = runner.client

        def cancel_the_rest(done, total):
            keys = client.run_on_scheduler(lambda dask_scheduler: list(dask_scheduler.tasks))
            client.cancel([Future(key, client) for key in keys], force=True)

        with pytest.raises(errors.ClusterError, match='was lost with the cluster'):
            small_map(chunk=1, executor=runner, progress=cancel_the_rest)


def stamp(index, pause):
    """Sleep ``pause`` s; return (index, start, end) on the wall clock (a chunk function)."""
    begin = time.time()
    time.sleep(pause)
    return index, begin, time.time()


def test_ordered_results_come_in_order_and_no_chunk_runs_far_ahead(two_workers):
    """Chunk 0 is slow: the others wait for it, and none starts beyond the window."""
    ahead = execution.AHEAD_PER_THREAD * 2
    count = ahead + 6
    chunks = [execution.Chunk((i, 1.5 if i == 0 else 0.01), 1, i) for i in range(count)]
    got = []
    execution.run(stamp, chunks, executor=two_workers, ordered=True,
                  on_result=lambda i, r: got.append((i, r)))
    assert [i for i, _ in got] == list(range(count)) and all(i == r[0] for i, r in got)
    first_end = got[0][1][2]
    assert all(r[1] >= first_end for i, r in got if i >= ahead), got
    # While chunk 0 runs the other worker goes on through the window (but for the few a
    # worker holds queued behind chunk 0): it does not idle after the in-flight limit.
    started = sum(r[1] < first_end for i, r in got if 0 < i < ahead)
    queued = execution.IN_FLIGHT_PER_THREAD
    assert started >= ahead - 1 - queued > execution.IN_FLIGHT_PER_THREAD * 2, got


def test_a_study_runs_on_its_own_cluster_when_another_client_was_made_after_it(two_workers):
    """Dask's default client is the last one made: the study must not use that one's loop."""
    serial = small_map(chunk=1000)
    with execution.DaskExecutor.local(1) as later:
        got = []
        for executor in (two_workers, later, two_workers):
            worker = threading.Thread(target=lambda e=executor: got.append(
                small_map(chunk=7, executor=e)), daemon=True)
            worker.start()
            worker.join(120)
            assert not worker.is_alive(), 'a map on one of two clusters did not finish'
    assert len(got) == 3
    for result in got:
        assert_same_map(result, serial)


def test_local_workers_run_the_kernel_on_one_thread(two_workers):
    from crane_absorber import kernels

    assert set(two_workers.client.run(kernels.default_threads).values()) == {1}
    setting = two_workers.client.run(lambda: os.environ.get('CRANE_ABSORBER_THREADS'))
    assert set(setting.values()) == {'1'}
    assert execution.LOCAL_WORKER_ENV == {kernels.ENV_THREADS: '1'}


def test_local_workers_run_no_statistical_profiler(two_workers):
    import dask

    enabled = two_workers.client.run(lambda: dask.config.get('distributed.worker.profile.enabled'))
    assert set(enabled.values()) == {False}
    assert dask.config.get('distributed.worker.profile.enabled') is True   # here: untouched


def test_local_workers_take_every_quieter_setting_and_this_process_keeps_its_own(two_workers):
    import dask

    names = sorted(execution.LOCAL_CLUSTER_CONFIG)
    assert {'distributed.admin.tick.interval', 'distributed.admin.system-monitor.interval',
            'distributed.worker.memory.monitor-interval'} <= set(names)

    def settings():
        return [dask.config.get(name) for name in names]

    wanted = [execution.LOCAL_CLUSTER_CONFIG[name] for name in names]
    assert all(got == wanted for got in two_workers.client.run(settings).values())
    assert settings() != wanted                      # here: Dask's own defaults again
    assert dask.config.get('distributed.admin.tick.interval') == '20ms'

    def intervals(dask_scheduler=None, dask_worker=None):
        server = dask_scheduler or dask_worker
        return {k: v.callback_time for k, v in server.periodic_callbacks.items()}

    scheduler = two_workers.client.run_on_scheduler(intervals)  # the scheduler runs here
    assert (scheduler['tick'], scheduler['monitor']) == (1000, 10000)
    saturation = two_workers.client.run_on_scheduler(
        lambda dask_scheduler: dask_scheduler.WORKER_SATURATION)
    assert saturation == 1.0
    for worker in two_workers.client.run(intervals).values():
        assert (worker['tick'], worker['monitor'], worker['memory_monitor']) == (1000, 10000, 1000)


def test_a_local_cluster_takes_other_settings_when_given():
    with execution.DaskExecutor.local(1, config={
            'distributed.scheduler.worker-saturation': 1.1}) as runner:
        saturation = runner.client.run_on_scheduler(
            lambda dask_scheduler: dask_scheduler.WORKER_SATURATION)
        tick = runner.client.run(lambda dask_worker: dask_worker.periodic_callbacks[
            'tick'].callback_time)
    assert saturation == 1.1
    assert set(tick.values()) == {20}       # Dask's own: LOCAL_CLUSTER_CONFIG not applied


def test_a_streamed_map_on_two_workers_is_the_serial_map(two_workers):
    serial = small_map(chunk=1000)
    parts = []
    info = maps.stream_map('below', X, Y, FIXED, on_part=parts.append, periods_settle=4,
                           periods_measure=1, chunk=7, executor=two_workers)
    assert [p.start for p in parts] == list(range(0, 30, 7))
    arrays = maps.MapArrays(info.shape)
    for part in parts:
        arrays(part)
    assert_same_map(arrays.result(info), serial)
