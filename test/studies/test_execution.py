"""
Tests of crane_absorber.execution in this process: chunks, order, failures, progress.

The Dask executors are tested in test_distributed.py; here the in-process default, which
every study uses without options, and the map's chunking (which must not change a bit).
"""

from crane_absorber import cases, errors, execution, integrate
from crane_absorber.studies import map_chunks, maps, steady
import numpy as np
import pytest
import study_runs


def square_or_refuse(values, refuse):
    """Return the squares (a chunk function), or raise a ParameterError at ``refuse``."""
    values = np.asarray(values, dtype=float)
    hit = np.flatnonzero(values == refuse)
    if hit.size:
        exc = errors.ParameterError('value', refuse, 'anything else')
        exc.point = int(hit[0])
        raise exc
    return values * values


def broken(values):
    """Fail with a bug (not an error of the package): a chunk function."""
    return values.no_such_attribute


def _chunks(values, size):
    return [execution.Chunk((values[part], -1.0), part.stop - part.start, part.start)
            for part in execution.split(len(values), size)]


def test_in_process_results_come_back_in_chunk_order_with_progress():
    values = np.arange(10.0)
    calls = []
    results = execution.run(square_or_refuse, _chunks(values, 4),
                            progress=lambda d, t: calls.append((d, t)))
    np.testing.assert_array_equal(np.concatenate(results), values ** 2)
    assert calls == [(4, 10), (8, 10), (10, 10)]
    streamed = {}
    assert execution.run(square_or_refuse, _chunks(values, 3),
                         on_result=streamed.__setitem__) is None
    assert sorted(streamed) == [0, 1, 2, 3]
    np.testing.assert_array_equal(streamed[3], [81.0])


def test_a_failing_chunk_names_the_study_the_point_and_the_reason():
    values = np.arange(10.0)
    chunks = [execution.Chunk((values[p], 6.0), p.stop - p.start, p.start)
              for p in execution.split(10, 4)]
    with pytest.raises(errors.ChunkError) as info:
        execution.run(square_or_refuse, chunks, label='toy')
    message = str(info.value)
    assert message.startswith('toy: chunk 1 failed at point 6: ParameterError: value = 6.0')
    assert 'anything else' in message and 'Traceback' not in message
    assert isinstance(info.value, errors.StudyError) and info.value.index == 1
    with pytest.raises(errors.ChunkError, match='at grid point 6'):
        execution.run(square_or_refuse, chunks, label='toy',
                      where=lambda i, c, p: f'grid point {c.start + p}')


def test_a_bug_in_a_chunk_is_not_hidden():
    with pytest.raises(AttributeError):
        execution.run(broken, [execution.Chunk((np.zeros(2),), 2)])


def test_a_failure_message_is_bounded():
    huge = 'x' * 100000
    failure = execution.call_chunk(square_or_refuse, (np.array([1.0]), 1.0))
    assert isinstance(failure, execution.Failure) and failure.point == 0
    failure = execution.call_chunk(lambda: (_ for _ in ()).throw(errors.InputError(huge)), ())
    assert len(failure.message) == execution.REASON_LIMIT


def test_options_are_checked():
    assert isinstance(execution.open_executor(), execution.InProcess)
    with pytest.raises(errors.ParameterError, match='workers'):
        execution.open_executor(2, 'tcp://127.0.0.1:1')
    with pytest.raises(errors.ParameterError, match='workers'):
        execution.open_executor(0)
    with pytest.raises(errors.ParameterError, match='chunk'):
        execution.split(10, 0)
    with pytest.raises(errors.ParameterError, match='scheduler'):
        execution.DaskExecutor.connect('  ')


def test_an_unreachable_scheduler_is_a_clear_error():
    import socket

    with socket.socket() as probe:          # a port that nothing listens on
        probe.bind(('127.0.0.1', 0))
        port = probe.getsockname()[1]
    with pytest.raises(errors.ClusterError, match=f'tcp://127.0.0.1:{port}'):
        execution.DaskExecutor.connect(f'tcp://127.0.0.1:{port}', timeout=1.0)


def small_map_params():
    """Return a Case II grid whose rows have different forcing frequencies (n an axis)."""
    return steady.grid_params(cases.groups_builder('below'), ('eta', [0.8, 1.0, 1.3]),
                              ('n', [0.9, 1.0, 1.1, 1.2]),
                              {'mu': 0.05, 'd2': 0.1, 'lam': 0.04, 'd1': 0.02}).params


@pytest.mark.parametrize('chunk', [1, 3, 5, 12])
def test_the_chunk_size_never_changes_a_map(chunk):
    params = small_map_params()
    whole = maps.nonlinear_amplitudes(params, periods_settle=4, periods_measure=1, chunk=100)
    parts = maps.nonlinear_amplitudes(params, periods_settle=4, periods_measure=1, chunk=chunk)
    for got, want in zip(parts, whole):
        np.testing.assert_array_equal(got, want)
    assert np.all(whole[2]) and np.all(np.isfinite(whole[0]))


def test_the_pacer_rests_and_paces():
    flat, _ = steady.flat_params(small_map_params())
    pacer = maps.pacer_params(flat)
    assert float(pacer.force_frequency[0]) == float(np.min(flat.force_frequency))
    res = steady.steady_amplitudes(pacer, periods_settle=2, periods_measure=1)
    assert res.payload[0] == 0.0 and res.absorber[0] == 0.0


def test_a_point_that_raises_in_a_map_is_named(monkeypatch):
    """An error of the package at one grid point: the message gives its axis values."""
    real = steady.steady_amplitudes

    def refuse(params, **kw):
        if np.any(np.asarray(params.c2) == 7.0):
            raise errors.ParameterError('c2', 7.0, 'not 7 (a test)')
        return real(params, **kw)

    monkeypatch.setattr(steady, 'steady_amplitudes', refuse)
    grid = steady.grid_params(cases.groups_builder('below'), ('eta', [0.8, 1.0, 1.3]),
                              ('n', [0.9, 1.1]), {'mu': 0.05, 'd2': 0.1, 'lam': 0.04,
                                                  'd1': 0.02})
    c2 = np.array(np.broadcast_to(grid.params.c2, grid.valid.shape))
    c2[1, 2] = 7.0
    params = grid.params._replace(c2=c2)
    with pytest.raises(errors.ChunkError) as info:
        maps.nonlinear_amplitudes(params, periods_settle=2, periods_measure=1, chunk=4,
                                  where=lambda i: f'flat point {i}')
    assert 'chunk 1 failed at flat point 5: ParameterError: c2 = 7.0' in str(info.value)


def test_steady_map_names_the_axis_values_of_a_failing_point(monkeypatch):
    real = maps.nonlinear_chunk

    def refuse(params, *rest):
        slowest = float(rest[-1].force_frequency[0])         # the pacer: n = 0.9
        if np.any(params.force_frequency > 1.1 * slowest):   # the row n = 1.1
            exc = errors.ParameterError('n', 1.1, 'a test refusal')
            exc.point = 0
            raise exc
        return real(params, *rest)

    monkeypatch.setattr(map_chunks, 'nonlinear_chunk', refuse)     # what map_chunk calls
    with pytest.raises(errors.ChunkError, match=r'chunk 2 failed at eta = 0\.8, n = 1\.1: '
                       'ParameterError'):
        maps.steady_map('below', ('eta', [0.8, 1.0]), ('n', [0.9, 1.1]),
                        {'mu': 0.05, 'd2': 0.1, 'lam': 0.04, 'd1': 0.02}, chunk=1,
                        periods_settle=2, periods_measure=1)


def test_divergence_still_costs_one_point_with_the_pacer(monkeypatch):
    real = steady.steady_amplitudes

    def flaky(params, **kw):
        if np.any(np.asarray(params.c2) == 123.0):
            raise integrate.DivergenceError(1.0, (0.0, 0.0, 99.0, 0.0), 'test')
        return real(params, **kw)

    monkeypatch.setattr(steady, 'steady_amplitudes', flaky)
    flat, _ = steady.flat_params(small_map_params())
    c2 = np.array(np.broadcast_to(flat.c2, flat.force_frequency.shape))
    c2[4] = 123.0
    params = flat._replace(c2=c2)
    for chunk in (1, 5, 12):
        payload, _, settled, _, _ = maps.nonlinear_amplitudes(params, periods_settle=2,
                                                              periods_measure=1, chunk=chunk)
        assert settled.tolist() == [i != 4 for i in range(12)]
        assert np.isnan(payload[4]) and np.all(np.isfinite(np.delete(payload, 4)))


def test_the_in_process_default_imports_no_dask():
    import subprocess
    import sys

    code = ('import sys; from crane_absorber import execution; '
            'from crane_absorber.studies import maps; '
            "maps.steady_map('below', ('eta', [1.0]), ('n', [1.0]), {'mu': 0.05}, "
            'periods_settle=1, periods_measure=1); '
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('dask', 'distributed')))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == '[]'


# --------------------------------------------------------------------------------------------
# The other studies: chunked here gives what one chunk gives, bit for bit


@pytest.mark.parametrize('backend', ['scalar', 'batch'])
def test_a_sweep_in_chunks_of_curves_is_the_sweep(backend):
    from crane_absorber.studies import continuation

    cranes, n = study_runs.sweep_cranes()
    kw = {'periods_settle': 2, 'periods_measure': 1, 'backend': backend}
    whole = continuation.sweep(cranes, n, **kw)
    calls = []
    for chunk in (1, 2) if backend == 'scalar' else (2,):
        parts = continuation.sweep(cranes, n, chunk=chunk,
                                   progress=lambda d, t: calls.append((d, t)), **kw)
        study_runs.assert_same_sweep(parts, whole)
    if backend == 'scalar':
        assert calls == [(5, 15), (10, 15), (15, 15), (10, 15), (15, 15)]


@pytest.mark.parametrize('chunk', [1, 3])
def test_a_monte_carlo_in_chunks_of_realisations_is_the_monte_carlo(chunk):
    whole = study_runs.run_monte_carlo()
    calls = []
    parts = study_runs.run_monte_carlo(chunk=chunk,
                                       progress=lambda d, t: calls.append((d, t)))
    for name in study_runs.MC_FIELDS:
        np.testing.assert_array_equal(getattr(parts, name), getattr(whole, name),
                                      err_msg=name)
    assert calls[-1] == (5, 5) and len(calls) == -(-5 // chunk)
    assert whole.history.shape == (2, 2, 3, 2, whole.history_t.size)


def test_a_design_chart_in_chunks_is_the_chart():
    whole = study_runs.run_design_chart()
    for chunk in (1, 3):
        parts = study_runs.run_design_chart(chunk=chunk)
        study_runs.assert_same_chart(parts, whole)


def test_a_design_point_that_fails_is_named(monkeypatch):
    from crane_absorber.studies import design

    real = design.design_point

    def refuse(payload_mass, lengths, mass, size, **options):
        if (mass, size) == (600.0, 2.0):
            raise errors.ParameterError('size', size, 'a test refusal')
        return real(payload_mass, lengths, mass, size, **options)

    monkeypatch.setattr(design, 'design_point', refuse)
    with pytest.raises(errors.ChunkError, match='design_chart: chunk 1 failed at absorber '
                       'mass 600 kg, size 2 m: ParameterError: size = 2.0'):
        study_runs.run_design_chart(chunk=2)


def diverge(values):
    """Raise a DivergenceError (a chunk function)."""
    raise integrate.DivergenceError(1.5, (0.0, 0.0, 1e9, 0.0), 'test runaway')


def test_a_diverging_chunk_is_still_a_divergence_for_its_callers():
    with pytest.raises(integrate.DivergenceError) as info:
        execution.run(diverge, [execution.Chunk((None,), 1)], label='monte_carlo')
    assert isinstance(info.value, errors.ChunkError)
    assert 'monte_carlo: chunk 0 failed at points 0..0: DivergenceError: integration ' \
        'diverged at t = 1.5 s: test runaway' in str(info.value)
    import pickle

    again = pickle.loads(pickle.dumps(info.value))
    assert type(again) is errors.ChunkDivergenceError and str(again) == str(info.value)


def test_the_source_digest_follows_the_code_not_where_it_lies(tmp_path):
    import shutil

    import crane_absorber

    here = execution.source_digest()
    assert len(here) == 16 and int(here, 16) >= 0
    root = tmp_path / 'copy' / 'crane_absorber'
    shutil.copytree(crane_absorber.__path__[0], root,
                    ignore=shutil.ignore_patterns('__pycache__'))
    assert execution.tree_digest(root) == here            # another folder, the same code
    (root / '__pycache__').mkdir(exist_ok=True)
    (root / '__pycache__' / 'stale.py').write_text('x = 1\n')
    (root / 'notes.txt').write_text('not code\n')
    assert execution.tree_digest(root) == here            # neither caches nor other files
    with open(root / 'studies' / 'maps.py', 'a') as stream:
        stream.write('\n')
    changed = execution.tree_digest(root)
    assert changed != here
    (root / 'studies' / 'maps.py').rename(root / 'studies' / 'maps2.py')
    assert execution.tree_digest(root) not in (here, changed)    # a renamed file counts


def test_a_worker_identity_names_the_code_and_the_numeric_libraries():
    import crane_absorber
    import numpy

    identity = execution.worker_identity()
    assert identity['crane_absorber'] == crane_absorber.__version__
    assert identity['source'] == execution.source_digest()
    assert identity['numpy'] == numpy.__version__
    assert set(execution.IDENTITY_WARNED) <= set(identity)


def _identity(**changed):
    here = {'crane_absorber': '0.1.0', 'source': 'a' * 16, 'folder': '/here',
            'python': '3.12.3', 'numpy': '1.26.4', 'scipy': '1.11.4', 'numba': '0.58.1'}
    return dict(here, **changed)


def test_workers_like_this_process_give_no_warning():
    workers = {f'tcp://10.0.0.{i}:1': _identity(folder=f'/w{i}') for i in range(3)}
    assert execution.compare_workers(_identity(), workers) == []


def test_workers_with_other_numeric_libraries_are_warned_of_by_name():
    workers = {'tcp://b:1': _identity(numpy='2.1.0'), 'tcp://a:1': _identity(numpy='2.1.0'),
               'tcp://c:1': _identity(), 'tcp://d:1': _identity(numba=None)}
    notes = execution.compare_workers(_identity(), workers)
    assert notes == [
        '2 of 4 workers have numpy 2.1.0, this process 1.26.4 (tcp://a:1, tcp://b:1): results '
        "may differ from this process's in the last bits",
        '1 of 4 workers have numba None, this process 0.58.1 (tcp://d:1): results may differ '
        "from this process's in the last bits"]


def test_workers_with_other_code_or_none_are_a_cluster_error_naming_a_few():
    workers = {f'tcp://w{i}:1': _identity(source='b' * 16, folder='/old') for i in range(5)}
    workers['tcp://ok:1'] = _identity()
    with pytest.raises(errors.ClusterError, match=r'^5 of 6 workers run other crane_absorber '
                       r'code than this process \(tcp://w0:1, tcp://w1:1, tcp://w2:1 and 2 '
                       r'more\): tcp://w0:1 has 0\.1\.0 \(source b{16}\) in /old, here 0\.1\.0 '
                       r'\(source a{16}\) in /here: install the same code on every worker$'):
        execution.compare_workers(_identity(), workers)
    workers = {'tcp://w:1': _identity(crane_absorber='0.2.0'), 'tcp://x:1': _identity()}
    with pytest.raises(errors.ClusterError, match=r'1 of 2 workers run other .* has 0\.2\.0'):
        execution.compare_workers(_identity(), workers)
    workers = {'tcp://w:1': ModuleNotFoundError("No module named 'crane_absorber'"),
               'tcp://x:1': _identity()}
    with pytest.raises(errors.ClusterError, match=r"^1 of 2 workers cannot run crane_absorber's "
                       r'chunks \(tcp://w:1\): ModuleNotFoundError: No module named '
                       r"'crane_absorber'; install the same crane_absorber 0\.1\.0 on every "
                       r'worker$'):
        execution.compare_workers(_identity(), workers)


@pytest.mark.parametrize('text', ['0', '-3', 'nan', 'inf', 'soon', '1e999'])
def test_a_bad_workers_timeout_in_the_environment_names_the_variable(text):
    environ = {execution.WORKERS_TIMEOUT_VARIABLE: text}
    with pytest.raises(errors.ParameterError, match=r'CRANE_ABSORBER_WORKERS_TIMEOUT.*'
                       + text.replace('.', r'\.') + r'.*a number of seconds > 0'):
        execution.workers_timeout_of(environ)
    # Read only for a cluster: the in-process default starts nothing and waits for no one.
    with execution.opened(environ=environ) as runner:
        assert isinstance(runner, execution.InProcess)


def test_a_workers_timeout_in_the_environment_is_read():
    assert execution.workers_timeout_of({}) is None
    assert execution.workers_timeout_of({execution.WORKERS_TIMEOUT_VARIABLE: ' '}) is None
    assert execution.workers_timeout_of({execution.WORKERS_TIMEOUT_VARIABLE: '600'}) == 600.0
