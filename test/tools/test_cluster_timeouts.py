"""
Every wait of a study command on a cluster is bounded, and its end is one ``ERROR:`` line.

``map --scheduler`` runs as a command in its own process (its stderr is what a user sees:
no traceback, no Dask log line) against what is not a Dask scheduler (a listener that
accepts and stays silent, one that answers HTTP), against a real ``dask scheduler`` killed
or stopped mid-study, and against a real ``dask worker`` stopped mid-study. The timeouts
are shortened through their environment variables; the tests wait for the command with a
generous subprocess timeout only (no assertion on time).
"""

import contextlib
import json
import os
from pathlib import Path
import re
import signal
import socket
import subprocess
import sys
import threading
import time

from crane_absorber import execution
import pytest

pytest.importorskip('distributed')

ROOT = Path(__file__).resolve().parents[2]
DASK = Path(sys.executable).parent / 'dask'
ENDED = 240
"""Seconds a command may take before the test calls it hung (far beyond its timeouts)."""

LONG_MAP = ['--case', '2', '--x', 'eta', '0.7', '1.4', '40', '--y', 'n', '0.85', '1.2', '40',
            '--mu', '0.05', '--d2', '0.1', '--lam', '0.04', '--d1', '0.02', '--settle', '400',
            '--measure', '4', '--chunk', '10', '--no-plot', '--json']
"""A map of 160 chunks: still running when the first of them is on a worker."""


def _env(**variables):
    """Return the environment of a command or dask process importing this source tree."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(ROOT), os.environ.get('PYTHONPATH', '')) if p), **variables)
    env.pop(execution.SCHEDULER_VARIABLE, None)
    return env


def _map(tmp_path, address, **variables):
    """Start ``map LONG_MAP --scheduler address`` as a command; return the process."""
    return subprocess.Popen([sys.executable, '-m', 'crane_absorber.tools.map', *LONG_MAP,
                             '--out', str(tmp_path / 'map'), '--scheduler', address],
                            cwd=tmp_path, env=_env(**variables), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _ended(process):
    """Return ``(status, stderr)`` of a command once it ended (killed if it did not)."""
    try:
        _, err = process.communicate(timeout=ENDED)
    except subprocess.TimeoutExpired:
        process.kill()
        _, err = process.communicate()
        pytest.fail(f'the command did not end in {ENDED} s; stderr: {err[-2000:]}')
    return process.returncode, err


def _one_error(err, pattern):
    """Assert stderr is one ``ERROR:`` line matching ``pattern`` and nothing else."""
    assert 'Traceback' not in err, err
    assert err.count('\n') == 1 and err.endswith('\n'), err
    assert re.fullmatch('ERROR: ' + pattern + '\n', err), err


class _Listener:
    """A TCP listener on 127.0.0.1 that is not a Dask scheduler: silent, or answering HTTP."""

    def __init__(self, answer=None):
        self.answer = answer
        self.server = socket.create_server(('127.0.0.1', 0))
        self.address = f'tcp://127.0.0.1:{self.server.getsockname()[1]}'
        self.connections = []
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        while True:
            try:
                connection, _ = self.server.accept()
            except OSError:
                return
            self.connections.append(connection)
            if self.answer is not None:
                with contextlib.suppress(OSError):
                    connection.recv(65536)
                    connection.sendall(self.answer)

    def close(self):
        self.server.close()
        for connection in self.connections:
            connection.close()


@pytest.mark.parametrize('answer, said', [
    (None, 'it accepted the connection but sent nothing in 2 s'),
    (b'HTTP/1.1 400 Bad Request\r\nContent-Type: text/plain\r\nContent-Length: 11\r\n\r\n'
     b'Bad Request', 'it sent something else, not a Dask message .*'),
], ids=['silent', 'http'])
def test_a_listener_that_is_no_dask_scheduler_is_one_error_line(tmp_path, answer, said):
    listener = _Listener(answer)
    try:
        status, err = _ended(_map(tmp_path, listener.address,
                                  CRANE_ABSORBER_CONNECT_TIMEOUT='2'))
    finally:
        listener.close()
    assert status == 1
    _one_error(err, f'no Dask scheduler answered at {re.escape(listener.address)} within 2 s: '
               f'{said}; is it the address and port of a dask scheduler\\? '
               r'\(\$CRANE_ABSORBER_CONNECT_TIMEOUT to wait longer\)')
    assert listener.connections     # it was reached
    assert not (tmp_path / 'map').exists() or not any((tmp_path / 'map').iterdir())


def _signal_group(process, number):
    """Send ``number`` to the process group of ``process`` (started in its own session)."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, number)


def _start(processes, folder, *args, log):
    """Start ``dask *args`` in its own session, its output to ``folder / log``."""
    with open(folder / log, 'w') as stream:
        processes.append(subprocess.Popen([str(DASK), *args], cwd=folder, env=_env(),
                                          stdout=stream, stderr=subprocess.STDOUT,
                                          start_new_session=True))
    return processes[-1]


@pytest.fixture
def cluster(tmp_path, request):
    """Start ``dask scheduler`` and one ``dask worker``; return (address, scheduler, worker)."""
    if not DASK.exists():
        pytest.skip(f'{DASK} is not installed')
    from distributed import Client

    processes = []

    def stop_all():
        for process in reversed(processes):
            _signal_group(process, signal.SIGKILL)      # also a stopped one
            process.wait(30)
    request.addfinalizer(stop_all)
    file = tmp_path / 'scheduler.json'
    scheduler = _start(processes, tmp_path, 'scheduler', '--host', '127.0.0.1', '--port', '0',
                       '--no-dashboard', '--scheduler-file', str(file), log='scheduler.log')
    end = time.monotonic() + 60
    while not file.exists() and time.monotonic() < end:
        assert scheduler.poll() is None, (tmp_path / 'scheduler.log').read_text()
        time.sleep(0.1)
    address = json.loads(file.read_text())['address']
    worker = _start(processes, tmp_path, 'worker', address, '--host', '127.0.0.1',
                    '--nthreads', '1', '--no-dashboard', '--death-timeout', '60',
                    log='worker.log')
    with Client(address, timeout=30) as client:
        client.wait_for_workers(1, timeout=90)
    return address, scheduler, worker


def _when_a_chunk_runs(address, command):
    """Return once a chunk of the study is on a worker (asked of the scheduler)."""
    from distributed import Client

    with Client(address, timeout=30) as client:
        end = time.monotonic() + 120
        while time.monotonic() < end:
            assert command.poll() is None, command.communicate()
            if any(key.startswith('map-') for keys in client.processing().values()
                   for key in keys):
                return
            time.sleep(0.05)
    pytest.fail('no chunk of the map reached the worker')


def test_a_scheduler_killed_mid_study_is_one_error_line(tmp_path, cluster):
    address, scheduler, _ = cluster
    command = _map(tmp_path, address)
    _when_a_chunk_runs(address, command)
    _signal_group(scheduler, signal.SIGKILL)
    status, err = _ended(command)
    assert status == 1
    # Lost while a chunk runs, or between the map's two passes over its chunks.
    _one_error(err, rf'(map: )?the connection to the scheduler at {re.escape(address)} was '
               r'lost \(the scheduler stopped or the network failed\)(, so chunk \d+ and the '
               'others not done were cancelled)?')


def test_a_scheduler_stopped_mid_study_is_one_error_line(tmp_path, cluster):
    address, scheduler, _ = cluster
    command = _map(tmp_path, address, CRANE_ABSORBER_CONNECT_TIMEOUT='2')
    _when_a_chunk_runs(address, command)
    _signal_group(scheduler, signal.SIGSTOP)
    status, err = _ended(command)
    assert status == 1
    _one_error(err, rf'map: the scheduler at {re.escape(address)} did not answer for 2 s '
               r'\(stopped, overloaded or cut off\), so chunk \d+ and the others not done '
               'were cancelled')


def test_a_worker_stopped_mid_study_is_one_error_line(tmp_path, cluster):
    address, _, worker = cluster
    command = _map(tmp_path, address, CRANE_ABSORBER_WORKERS_TIMEOUT='3')
    _when_a_chunk_runs(address, command)
    _signal_group(worker, signal.SIGSTOP)           # the nanny and its worker: hung
    status, err = _ended(command)
    assert status == 1
    _one_error(err, r'map: the worker tcp://127\.0\.0\.1:\d+ sent the scheduler no heartbeat '
               r'for 3 s while it held chunk \d+ \(hung, stopped or cut off; its log may tell '
               r'why\), so that chunk and the others not done were cancelled')


def test_a_worker_address_given_as_the_scheduler_is_one_error_line(tmp_path, cluster):
    from distributed import Client

    address, _, _ = cluster
    with Client(address, timeout=30) as client:
        worker = sorted(client.scheduler_info(n_workers=-1)['workers'])[0]
    status, err = _ended(_map(tmp_path, worker, CRANE_ABSORBER_CONNECT_TIMEOUT='5'))
    assert status == 1
    _one_error(err, rf'what answers at {re.escape(worker)} speaks Dask but is no scheduler '
               r'that takes a client \(a worker\?\): .+')
