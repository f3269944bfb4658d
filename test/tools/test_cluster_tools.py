"""
The study commands on a real Dask cluster: ``dask scheduler`` and two ``dask worker``.

The scheduler and the workers are the real command-line tools of the venv, on 127.0.0.1 with
free ports (the scheduler writes its address into a scheduler file), stopped by the
fixture's finalizer whatever the tests do. The workers import the package from this source
tree (PYTHONPATH), as the test process does.
"""

import json
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys
import time

from crane_absorber import cluster, errors, execution
from crane_absorber.studies import maps
from crane_absorber.tools import _common, map as map_tool
import numpy as np
import pytest
import study_runs as here

pytest.importorskip('distributed')

pytestmark = [pytest.mark.cluster, pytest.mark.slow]
ROOT = Path(__file__).resolve().parents[2]
DASK = Path(sys.executable).parent / 'dask'
MAP_ARGS = ['--case', '2', '--x', 'eta', '0.7', '1.4', '6', '--y', 'n', '0.85', '1.2', '5',
            '--mu', '0.05', '--d2', '0.1', '--lam', '0.04', '--d1', '0.02', '--settle', '4',
            '--measure', '1', '--no-plot', '--json']


def _stop(process):
    """Stop a process group started here: SIGTERM, then SIGKILL after 10 s."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(10)


def _dask_env(pythonpath):
    """Return the environment of a dask process importing first from ``pythonpath``."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(pythonpath), os.environ.get('PYTHONPATH', '')) if p))
    env.pop(_common.SCHEDULER_VARIABLE, None)
    return env


def _launch(processes, folder, *args, log, pythonpath=ROOT):
    """Start ``dask *args`` in its own session, its output to ``folder / log``."""
    with open(folder / log, 'w') as stream:
        processes.append(subprocess.Popen([str(DASK), *args], cwd=folder,
                                          env=_dask_env(pythonpath), stdout=stream,
                                          stderr=subprocess.STDOUT, start_new_session=True))
    return processes[-1]


def _start_scheduler(processes, folder):
    """Start ``dask scheduler`` on 127.0.0.1 with a free port; return its address."""
    file = folder / 'scheduler.json'
    _launch(processes, folder, 'scheduler', '--host', '127.0.0.1', '--port', '0',
            '--no-dashboard', '--scheduler-file', str(file), log='scheduler.log')
    end = time.monotonic() + 60
    while not file.exists() and time.monotonic() < end:
        assert processes[0].poll() is None, (folder / 'scheduler.log').read_text()
        time.sleep(0.1)
    address = json.loads(file.read_text())['address']
    assert address.startswith('tcp://127.0.0.1:')
    return address


def _start_worker(processes, folder, address, name, pythonpath=ROOT):
    """Start one ``dask worker`` of one thread for the scheduler at ``address``."""
    return _launch(processes, folder, 'worker', address, '--host', '127.0.0.1', '--nthreads',
                   '1', '--no-dashboard', '--death-timeout', '60', '--name', name,
                   log=f'{name}.log', pythonpath=pythonpath)


@pytest.fixture(scope='module')
def scheduler_address(tmp_path_factory, request):
    """Start ``dask scheduler`` and two ``dask worker`` on 127.0.0.1; return the address."""
    if not DASK.exists():
        pytest.skip(f'{DASK} is not installed')
    from distributed import Client

    folder = tmp_path_factory.mktemp('dask')
    processes = []

    def stop_all():
        for process in reversed(processes):
            _stop(process)
    request.addfinalizer(stop_all)

    address = _start_scheduler(processes, folder)
    for i in range(2):
        _start_worker(processes, folder, address, f'test-worker-{i}')
    with Client(address, timeout=30) as client:
        client.wait_for_workers(2, timeout=90)
    return address


def test_map_command_on_the_real_cluster_writes_the_serial_map(scheduler_address, tmp_path,
                                                               capsys):
    assert map_tool.main(MAP_ARGS + ['--out', str(tmp_path / 'serial')]) == 0
    serial = json.loads(capsys.readouterr().out)
    assert map_tool.main(MAP_ARGS + ['--out', str(tmp_path / 'cluster'), '--chunk', '4',
                                     '--scheduler', scheduler_address]) == 0
    captured = capsys.readouterr()
    cluster = json.loads(captured.out)
    assert 'WARNING' not in captured.err        # the workers run this very code and libraries
    assert (tmp_path / 'serial' / 'map.csv').read_bytes() == \
        (tmp_path / 'cluster' / 'map.csv').read_bytes()
    assert cluster['ranges'] == serial['ranges'] and cluster['best_nonlinear'] == \
        serial['best_nonlinear']


def test_the_scheduler_address_may_come_from_the_environment(scheduler_address):
    environ = {_common.SCHEDULER_VARIABLE: scheduler_address}
    with _common.executor(environ=environ) as runner:
        assert isinstance(runner, execution.DaskExecutor) and runner.workers == 2
        assert scheduler_address in runner.describe()
        kwargs = {'periods_settle': 3, 'periods_measure': 1}
        x, y = ('eta', np.linspace(0.7, 1.4, 5)), ('n', np.linspace(0.9, 1.1, 3))
        fixed = {'mu': 0.05, 'd2': 0.1, 'lam': 0.04, 'd1': 0.02}
        on_cluster = maps.steady_map('below', x, y, fixed, chunk=2, executor=runner, **kwargs)
    here = maps.steady_map('below', x, y, fixed, **kwargs)
    np.testing.assert_array_equal(on_cluster.payload, here.payload)
    np.testing.assert_array_equal(on_cluster.absorber, here.absorber)
    with _common.executor(environ={}) as runner:
        assert isinstance(runner, execution.InProcess)


def test_bad_execution_options_are_one_error_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cluster, 'CONNECT_TIMEOUT', 1.0)      # read there
    assert map_tool.main(MAP_ARGS + ['--out', str(tmp_path), '--workers', '2',
                                     '--scheduler', 'tcp://127.0.0.1:1']) == 1
    err = capsys.readouterr().err
    assert err.startswith("ERROR: --workers 2 and --scheduler 'tcp://127.0.0.1:1': give one")
    assert map_tool.main(MAP_ARGS + ['--out', str(tmp_path), '--scheduler',
                                     'tcp://127.0.0.1:1']) == 1
    err = capsys.readouterr().err
    assert err.startswith('ERROR: cannot reach the Dask scheduler at tcp://127.0.0.1:1')
    assert err.count('\n') == 1


def test_sweep_monte_carlo_and_design_chart_on_the_real_cluster(scheduler_address):
    from crane_absorber.studies import continuation

    cranes, n = here.sweep_cranes()
    kw = {'periods_settle': 2, 'periods_measure': 1, 'backend': 'scalar'}
    with execution.DaskExecutor.connect(scheduler_address) as runner:
        sweep = continuation.sweep(cranes, n, executor=runner, **kw)
        monte_carlo = here.run_monte_carlo(executor=runner, chunk=2)
        chart = here.run_design_chart(executor=runner, chunk=1)
    here.assert_same_sweep(sweep, continuation.sweep(cranes, n, **kw))
    serial = here.run_monte_carlo()
    for name in here.MC_FIELDS:
        np.testing.assert_array_equal(getattr(monte_carlo, name), getattr(serial, name))
    here.assert_same_chart(chart, here.run_design_chart())


def test_sweep_and_tune_curves_commands_on_the_real_cluster(scheduler_address, tmp_path,
                                                            capsys):
    from crane_absorber.tools import sweep as sweep_tool, tune as tune_tool

    sweep_args = ['--case', '2', '--vary', 'eta', '0.8', '1.0', '1.2', '--points', '5',
                  '--settle', '2', '--measure', '1', '--backend', 'scalar', '--no-plot']
    assert sweep_tool.main(sweep_args + ['--out', str(tmp_path / 'sweep_here')]) == 0
    assert sweep_tool.main(sweep_args + ['--out', str(tmp_path / 'sweep_there'),
                                         '--scheduler', scheduler_address]) == 0
    assert (tmp_path / 'sweep_here' / 'sweep.csv').read_bytes() == \
        (tmp_path / 'sweep_there' / 'sweep.csv').read_bytes()
    tune_args = ['--curves', '--mus', '0.01', '0.05', '--points', '4', '--no-optimal']
    assert tune_tool.main(tune_args + ['--out', str(tmp_path / 'tune_here')]) == 0
    assert tune_tool.main(tune_args + ['--out', str(tmp_path / 'tune_there'), '--chunk', '3',
                                       '--scheduler', scheduler_address]) == 0
    assert (tmp_path / 'tune_here' / 'tune_curves.csv').read_bytes() == \
        (tmp_path / 'tune_there' / 'tune_curves.csv').read_bytes()
    capsys.readouterr()
    assert tune_tool.main(['--workers', '2']) == 1
    assert capsys.readouterr().err.startswith('ERROR: --workers, --scheduler and --chunk '
                                              'apply to --curves')


def test_ctrl_c_in_a_study_command_exits_130_with_one_line(tmp_path, capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(maps, 'stream_map', interrupted)
    assert map_tool.main(MAP_ARGS + ['--out', str(tmp_path)]) == _common.INTERRUPTED == 130
    assert capsys.readouterr().err == 'interrupted: the chunks not yet done were cancelled\n'
    assert list(tmp_path.iterdir()) == []        # no CSV, not even a partial one


def _wait_for_no_workers(address):
    """Wait until the scheduler at ``address`` knows no worker (one was just stopped)."""
    from distributed import Client

    with Client(address, timeout=30) as client:
        end = time.monotonic() + 30
        while client.nthreads() and time.monotonic() < end:
            time.sleep(0.1)
        assert not client.nthreads()


def test_workers_that_cannot_run_a_study_are_one_clear_error(tmp_path, request):
    if not DASK.exists():
        pytest.skip(f'{DASK} is not installed')
    from distributed import Client

    processes = []
    request.addfinalizer(lambda: [_stop(p) for p in reversed(processes)])
    address = _start_scheduler(processes, tmp_path)
    # No worker at all: the study would wait for ever.
    with pytest.raises(errors.ClusterError, match=rf'the Dask scheduler at {re.escape(address)} '
                       r'has no workers after 1\.5 s: start some, e\.g\. dask worker'):
        with execution.opened(environ={execution.SCHEDULER_VARIABLE: address,
                                       execution.WORKERS_TIMEOUT_VARIABLE: ' 1.5 '}):
            pass
    # A worker whose crane_absorber cannot be imported.
    stand_in = tmp_path / 'stand_in' / 'crane_absorber'
    stand_in.mkdir(parents=True)
    (stand_in / '__init__.py').write_text("raise ImportError('a stand-in crane_absorber')\n")
    worker = _start_worker(processes, tmp_path, address, 'no-package',
                           pythonpath=stand_in.parent)
    with pytest.raises(errors.ClusterError, match=r"1 of 1 workers cannot run crane_absorber's "
                       r'chunks \(tcp://127\.0\.0\.1:\d+\): .*a stand-in crane_absorber.*; '
                       'install the same crane_absorber 0.1.0 on every worker'):
        execution.DaskExecutor.connect(address)
    # The same worker joining after the check: what a study sends it fails as clearly.
    with Client(address, timeout=30) as client:
        runner = execution.DaskExecutor(client)
        with pytest.raises(errors.ClusterError, match='map: the workers did not take the '
                           'arguments every chunk shares .*a stand-in crane_absorber.*; every '
                           'worker needs the same crane_absorber as this process'):
            maps.steady_map('below', ('eta', [0.8, 1.0]), ('n', [0.9, 1.0]),
                            {'mu': 0.05, 'd2': 0.1, 'lam': 0.04, 'd1': 0.02},
                            executor=runner, periods_settle=2, periods_measure=1)
        # A chunk's own function cannot be loaded: the worker dies of it, none is left, and
        # the study gives up after the workers' timeout instead of waiting for ever.
        runner = execution.DaskExecutor(client, workers_timeout=2.0)
        begin = time.monotonic()
        with pytest.raises(errors.ClusterError, match='cut: the cluster had no worker for 2 s '
                           r'\(the last one left or died; its log tells why\), so chunk '
                           r'[0-2] and the others not done were cancelled'):
            execution.run(errors.cut, [execution.Chunk(('text',))] * 3, executor=runner,
                          label='cut')
        assert time.monotonic() - begin < 30
    assert 'ImportError: a stand-in crane_absorber' in (tmp_path / 'no-package.log').read_text()
    _stop(worker)
    _wait_for_no_workers(address)
    # A worker that runs a changed copy of the code.
    copy = tmp_path / 'changed' / 'crane_absorber'
    shutil.copytree(ROOT / 'crane_absorber', copy,
                    ignore=shutil.ignore_patterns('__pycache__'))
    with open(copy / 'model.py', 'a') as stream:
        stream.write('# changed on the worker only\n')
    assert execution.tree_digest(copy) != execution.source_digest()
    _start_worker(processes, tmp_path, address, 'changed', pythonpath=copy.parent)
    with pytest.raises(errors.ClusterError, match=r'1 of 1 workers run other crane_absorber '
                       r'code than this process \(tcp://127\.0\.0\.1:\d+\): .* has 0\.1\.0 '
                       rf'\(source {execution.tree_digest(copy)}\) in .*changed.*, here 0\.1\.0 '
                       rf'\(source {execution.source_digest()}\)'):
        execution.DaskExecutor.connect(address)


def test_what_the_executor_found_odd_about_the_workers_is_printed_first(
        tmp_path, capsys, monkeypatch):
    class Noted(execution.InProcess):
        warnings = ('2 of 2 workers have numpy 2.1.0, this process 1.26.4 (a, b): results '
                    "may differ from this process's in the last bits",)

    monkeypatch.setattr(execution, 'open_executor', lambda *args, **kwargs: Noted())
    assert map_tool.main(MAP_ARGS + ['--out', str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert err.startswith(f'WARNING: {Noted.warnings[0]}\n')


def test_a_chunk_computed_by_a_worker_that_joined_with_other_code_stops_the_study(
        tmp_path, request):
    if not DASK.exists():
        pytest.skip(f'{DASK} is not installed')
    processes = []
    request.addfinalizer(lambda: [_stop(p) for p in reversed(processes)])
    address = _start_scheduler(processes, tmp_path)
    _start_worker(processes, tmp_path, address, 'same')
    copy = tmp_path / 'changed' / 'crane_absorber'
    shutil.copytree(ROOT / 'crane_absorber', copy,
                    ignore=shutil.ignore_patterns('__pycache__'))
    with open(copy / 'errors.py', 'a') as stream:
        stream.write('# changed on the late worker only\n')
    changed = execution.tree_digest(copy)
    seen = []

    def on_result(index, result):
        if not seen:    # the study runs on the checked worker: now one with other code joins
            _start_worker(processes, tmp_path, address, 'late', pythonpath=copy.parent)
        seen.append(index)

    with execution.DaskExecutor.connect(address) as runner:
        assert runner.workers == 1 and runner.warnings == []
        with pytest.raises(errors.ClusterError, match=r'^slow: chunk \d+ was computed by other '
                           r"crane_absorber code than this process's, on the worker "
                           rf'tcp://127\.0\.0\.1:\d+ \(source {changed}, here '
                           rf'{execution.source_digest()}; one that joined after the check\?\): '
                           'install the same code on every worker$'):
            execution.run(time.sleep, [execution.Chunk((0.25,))] * 200, executor=runner,
                          label='slow', on_result=on_result)
    assert 0 < len(seen) < 200
