"""
Every command ends in a result or one ``ERROR:`` line, never a traceback (issue 23 item 1).

A property test drives each command's ``main(argv)`` in this process with hostile option
values (NaN, inf, huge, negative, zero, empty, very long strings, inverted ranges, a NUL in
a path) and checks the end: exit 0, or exit 1 with one ``ERROR:`` line last on stderr, or
argparse's usage error (exit 2); no traceback, no internal error, memory bounded
(``tracemalloc`` peak). Each example is kept cheap by the options around the hostile one
(3 frequencies, 1 settling period, 8 steps a period, a missing bag, an existing output): the
values that only make a valid study long (a descent of 1e300 m) are issue 25's size limits,
not drawn here. Then the regression tests of the cases that ended in a traceback or in
absurd amplitudes without comment.
"""

import contextlib
import io
import json
import os
import subprocess
import sys
import tracemalloc

from crane_absorber import kernels
from crane_absorber import reproduce
from crane_absorber.tools import _common, _exits
from crane_absorber.tools import analyze, descent, make_sample_bag, replay, salvage, sim
from crane_absorber.tools import map as map_tool
from crane_absorber.tools import sweep, tune
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

MEMORY_LIMIT = 400 * 2 ** 20
"""Largest Python/numpy allocation peak an example may reach (bytes, tracemalloc)."""

NUMBER_TEXTS = ('nan', 'NaN', 'inf', '-inf', '1e400', '-1e400', '0', '-0', '-1', '1e308',
                '-1e308', '1e-320', '1e300', '1e9', '', ' ', 'x', '1,5', '0x10', '--',
                '9' * 5000, 'é' * 300, '1e-300')
"""Hostile number texts: non-finite, overflowing, denormal, empty, not a number, long."""

hostile_number = st.one_of(
    st.sampled_from(NUMBER_TEXTS),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10 ** 12, max_value=10 ** 12).map(str))
cost_number = st.one_of(
    st.sampled_from(NUMBER_TEXTS),
    st.integers(min_value=-10 ** 12, max_value=0).map(str),
    st.integers(min_value=10 ** 7 + 1, max_value=10 ** 12).map(str),
    st.integers(min_value=1, max_value=4).map(str))
"""Hostile values of an option that sets the work (points, periods, steps): refused or tiny."""

hostile_text = st.one_of(st.sampled_from(('', ' ', '\x00', 'a' * 10000, '-x', '..')),
                         st.text(max_size=40))

SETTINGS = settings(max_examples=25, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])


def run_main(main, argv, trace=True):
    """
    Return ``(status, stdout, stderr, peak bytes)`` of ``main(argv)`` in this process.

    ``trace``: measure the allocation peak (``tracemalloc``: it slows the Python float loops).
    """
    out, err = io.StringIO(), io.StringIO()
    if trace:
        tracemalloc.start()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = main(argv)
            except SystemExit as exc:      # argparse: usage errors (2), --help (0)
                status = exc.code
    finally:
        peak = tracemalloc.get_traced_memory()[1] if trace else 0
        tracemalloc.stop()
    return (0 if status is None else status), out.getvalue(), err.getvalue(), peak


def check_end(main, argv, trace=True):
    """Run ``main(argv)``; assert it ended as every command must; return its outputs."""
    status, out, err, peak = run_main(main, argv, trace)
    where = f'{getattr(main, "__module__", main)} {[a[:60] for a in argv]}'
    assert 'Traceback' not in out + err, where + '\n' + err
    assert 'internal error' not in err, where + '\n' + err
    assert peak < MEMORY_LIMIT, f'{where}: peak {peak} bytes'
    lines = err.strip('\n').split('\n')     # a line ends at a line feed
    if status == 1:
        errors = [line for line in lines if line.startswith('ERROR:')]
        assert len(errors) == 1 and lines[-1] == errors[0], where + '\n' + err
        assert len(errors[0]) <= _exits.MESSAGE_LIMIT + 7, where
    elif status == 2:
        assert lines and 'error:' in lines[-1], where + '\n' + err
    else:
        assert status == 0, f'{where}: exit {status}\n{err}'
    return status, out, err


def _sweep_base(out):
    return ['--points', '3', '--settle', '1', '--measure', '1', '--steps-per-period', '8',
            '--zone-points', '0', '--no-plot', '--force', '--out', str(out)]


SWEEP_NUMBERS = ('--f1', '--d1', '--d2', '--mu', '--eta', '--gamma', '--n', '--length',
                 '--total-mass', '--settle-tol', '--band-tol', '--lam')
SWEEP_COSTS = ('--settle', '--points', '--steps-per-period', '--measure', '--zone-points')


@SETTINGS
@given(data=st.data())
def test_sweep_with_hostile_options_ends_cleanly(tmp_path, data):
    argv = _sweep_base(tmp_path / 'out') + ['--case', data.draw(st.sampled_from(
        ('none', '1', '2', '3')))]
    choice = data.draw(st.sampled_from(SWEEP_NUMBERS + SWEEP_COSTS + (
        '--n-range', '--omega-range', '--vary', '--case')))
    if choice in SWEEP_COSTS:
        argv += [choice, data.draw(cost_number)]
    elif choice in ('--n-range', '--omega-range'):
        argv += [choice, data.draw(hostile_number), data.draw(hostile_number)]
    elif choice == '--vary':
        argv += [choice, data.draw(st.sampled_from(('d1', 'f1', 'eta', 'bogus', '')))]
        argv += data.draw(st.lists(hostile_number, max_size=2))
    elif choice == '--case':
        argv += [choice, data.draw(hostile_text)]
    else:
        argv += [choice, data.draw(hostile_number)]
    check_end(sweep.main, argv)


@SETTINGS
@given(data=st.data())
def test_map_with_hostile_axes_ends_cleanly(tmp_path, data):
    axis = [data.draw(st.sampled_from(('eta', 'mu', 'd2', 'f1', 'n', 'bogus', ''))),
            data.draw(hostile_number), data.draw(hostile_number),
            data.draw(st.sampled_from(('2', '0', '-1', '1e9', '100000000', 'x', '2')))]
    argv = ['--case', '3', '--method', 'linear', '--no-plot', '--force', '--out',
            str(tmp_path / 'out'), '--x'] + axis + ['--y', 'mu', '0.02', '0.06', '2']
    if data.draw(st.booleans()):
        argv += [data.draw(st.sampled_from(('--f1', '--d1', '--settle', '--n'))),
                 data.draw(hostile_number)]
    check_end(map_tool.main, argv)


@settings(SETTINGS, max_examples=12)
@given(option=st.sampled_from(('--mu', '--eta', '--gamma', '--d1', '--d2', '--f1',
                               '--frequency', '--band')), value=hostile_number,
       high=hostile_number)
def test_tune_with_hostile_options_ends_cleanly(option, value, high):
    argv = [option, value] + ([high] if option == '--band' else [])
    check_end(tune.main, argv)


@settings(SETTINGS, max_examples=15)
@given(option=st.sampled_from(('--f1', '--d1', '--initial-angle', '--window', '--speed',
                               '--step', '--to-length', '--acceleration', '--mass-speed')),
       value=hostile_number)
def test_descent_with_hostile_options_ends_cleanly(tmp_path, option, value):
    # Positive values that only make a valid descent long (a slow --speed, a tiny --step, a
    # far --to-length) are not drawn: bounded time is issue 25's size limits.
    if option in ('--speed', '--step', '--to-length', '--acceleration', '--mass-speed'):
        try:
            number = float(value)
        except ValueError:
            number = None
        if number is not None and number == number and 0 < number < float('inf'):
            value = '-' + value
    argv = ['--to-length', '20.5', '--speed', '1', '--step', '0.05', '--hold-after', '0.5',
            '--window', '2', '--no-plot', '--force', '--out', str(tmp_path / 'out'),
            option, value]
    check_end(descent.main, argv)


def _missing(tmp_path, text):
    """Return a path under ``tmp_path`` that does not exist, with ``text`` (NUL...) in it."""
    return str(tmp_path / 'missing') + '-' + text.replace('/', '_')


@settings(SETTINGS, max_examples=15)
@given(text=hostile_text, option=st.sampled_from(('--window', '--peaks', '--length-bins',
                                                  '--topic', '--time-base')),
       value=hostile_number)
def test_bag_commands_with_hostile_paths_end_cleanly(tmp_path, text, option, value):
    path = _missing(tmp_path, text)
    check_end(analyze.main, [path, option, value])
    check_end(salvage.main, [path])
    check_end(replay.main, [path, '--rate', value])


@settings(SETTINGS, max_examples=10)
@given(text=hostile_text, duration=hostile_number, domain=hostile_number)
def test_sim_make_sample_bag_and_reproduce_with_hostile_options_end_cleanly(tmp_path, text,
                                                                            duration, domain):
    check_end(sim.main, ['--config', _missing(tmp_path, text)])
    # An existing --output without --force: a valid duration and domain end there too.
    check_end(make_sample_bag.main, ['--output', str(tmp_path), '--duration', duration,
                                     '--domain-id', domain])
    check_end(reproduce.main, ['--quick', '--out', str(tmp_path / 'report'), '--sections',
                               'no-such-' + text])


# --- regressions ----------------------------------------------------------------------------


def _sweep_status(tmp_path, *options):
    return check_end(sweep.main, _sweep_base(tmp_path / 'out') + list(options), trace=False)


@pytest.mark.parametrize('f1', ['10', '1000'])
def test_a_huge_force_is_a_runaway_swing_not_a_traceback(tmp_path, f1):
    status, _, err = _sweep_status(tmp_path, '--f1', f1, '--settle', '5', '--measure', '2')
    line = err.strip().splitlines()[-1]
    assert status == 1
    assert line.startswith(f'ERROR: a swing ran away at f1 = {f1} ')
    assert 'integration diverged at t = ' in line and 'rad/s' in line
    assert 'a smaller --f1' in line


@pytest.mark.parametrize('f1', ['10', '1000'])
def test_a_huge_force_without_numba_is_a_runaway_swing(tmp_path, f1):
    # CRANE_ABSORBER_JIT=0: kernels.available() is False, the numpy/scalar paths run;
    # --backend batch and the default (scalar for one curve) both.
    code = ('import sys; from crane_absorber import kernels; '
            'from crane_absorber.tools import sweep; assert not kernels.available(); '
            'sys.exit(sweep.main(sys.argv[1:]))')
    env = dict(os.environ, CRANE_ABSORBER_JIT='0', PYTHONPATH=ROOT)
    for backend in ('scalar', 'batch'):
        done = subprocess.run(
            [sys.executable, '-c', code, '--f1', f1, '--settle', '5', '--measure', '2',
             '--backend', backend] + _sweep_base(tmp_path / backend),
            env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 1, done.stderr
        assert 'Traceback' not in done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f'ERROR: a swing ran away at f1 = {f1}')


@pytest.mark.parametrize('jit', ['1', '0'])
def test_a_huge_force_in_a_map_is_flagged_with_its_cure(tmp_path, jit):
    # The map's nonlinear cells: numba's steady kernel (kernels.available()) or, with
    # CRANE_ABSORBER_JIT=0, the numpy batch. A runaway cell is NaN, flagged with the cure.
    code = ('import sys; from crane_absorber import kernels; '
            'from crane_absorber.tools import map; '
            f'assert kernels.available() is {jit == "1" and kernels.available()}; '
            'sys.exit(map.main(sys.argv[1:]))')
    env = dict(os.environ, CRANE_ABSORBER_JIT=jit, PYTHONPATH=ROOT)
    done = subprocess.run(
        [sys.executable, '-c', code, '--x', 'eta', '6', '12', '2', '--y', 'mu', '0.02',
         '0.06', '2', '--method', 'nonlinear', '--settle', '2', '--measure', '1', '--f1',
         '1000', '--no-plot', '--json', '--out', str(tmp_path / 'map')],
        env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and 'Traceback' not in done.stderr, done.stderr
    doc = json.loads(done.stdout)
    assert doc['diverged'] == 4
    assert [w for w in doc['warnings'] if w.startswith('4 of 4 points diverged')
            and 'a smaller --f1' in w]


def test_a_swing_over_the_top_is_flagged(tmp_path):
    over = ['--f1', '1', '--settle', '2', '--steps-per-period', '32']
    status, out, err = _sweep_status(tmp_path, *over, '--json')
    doc = json.loads(out)
    assert status == 0
    assert doc['over_the_top']['payload'] > 0
    flags = [w for w in doc['warnings'] if w.startswith('the payload went over the top')]
    assert len(flags) == 1 and 'beyond what the model can carry' in flags[0]
    status, out, _ = _sweep_status(tmp_path, *over)
    assert 'WARNING: the payload went over the top' in out


def test_a_gentle_force_is_not_flagged(tmp_path):
    status, out, _ = _sweep_status(tmp_path, '--f1', '0.002', '--json')
    doc = json.loads(out)
    assert status == 0 and doc['over_the_top'] == {'payload': 0, 'absorber': 0}
    assert not [w for w in doc['warnings'] if 'over the top' in w]


def test_an_internal_error_is_one_line_and_the_traceback_on_request(monkeypatch):
    def broken(spec, **options):
        raise KeyError('a bug')

    monkeypatch.setattr(sweep, 'check', broken)
    monkeypatch.delenv(_exits.DEBUG_VARIABLE, raising=False)
    status, out, err, _ = run_main(sweep.main, ['--no-plot'])
    assert status == 1 and 'Traceback' not in err
    assert err.strip().splitlines() == [
        "ERROR: internal error: KeyError: 'a bug' (please report; run with "
        'CRANE_ABSORBER_DEBUG=1 for the traceback)']
    monkeypatch.setenv(_exits.DEBUG_VARIABLE, '1')
    status, out, err, _ = run_main(sweep.main, ['--no-plot'])
    assert status == 1 and 'Traceback' in err
    assert err.strip().splitlines()[-1].startswith('ERROR: internal error: KeyError')


def test_ctrl_c_is_130_and_no_traceback(monkeypatch):
    def interrupted(spec, **options):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, 'check', interrupted)
    status, _, err, _ = run_main(sweep.main, ['--no-plot'])
    assert status == _exits.INTERRUPTED == _common.INTERRUPTED
    assert 'Traceback' not in err


def test_huge_point_counts_are_refused_before_anything_is_allocated(tmp_path):
    status, _, err = _sweep_status(tmp_path, '--points', str(10 ** 9))
    assert status == 1 and '1000000000 points' in err and 'over the limit' in err
    status, _, err = check_end(map_tool.main, ['--x', 'eta', '5', '10', str(10 ** 8), '--out',
                                               str(tmp_path / 'map'), '--no-plot'])
    assert status == 1 and '100000000 x 20' in err and 'over the limit' in err
