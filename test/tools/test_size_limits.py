"""The study commands estimate their memory and time before they start (--force-size)."""

import contextlib
import io
import tracemalloc

from crane_absorber.tools import _common
from crane_absorber.tools import descent as descent_tool
from crane_absorber.tools import map as map_tool
from crane_absorber.tools import sweep as sweep_tool
from crane_absorber.tools import tune as tune_tool

SMALL_PEAK = 20 * 2 ** 20
"""Largest allocation peak of a refused run (bytes): nothing of the run's size."""


def run_main(main, argv):
    """Return ``(status, stderr, allocation peak)`` of ``main(argv)`` in this process."""
    err = io.StringIO()
    tracemalloc.start()
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            status = main(argv)
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return status, err.getvalue(), peak


def single_error(text):
    lines = text.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('ERROR: '), text
    return lines[0]


def test_a_billion_point_map_is_refused_at_once(tmp_path):
    status, err, peak = run_main(map_tool.main, ['--x', 'eta', '5', '10', str(10 ** 9),
                                                 '--out', str(tmp_path), '--no-plot'])
    line = single_error(err)
    assert status == 1 and peak < SMALL_PEAK
    assert '1000000000 x 20 = 2e+10 points' in line and 'days estimated' in line
    assert '--force-size' in line and not any(tmp_path.iterdir())


def test_a_billion_settling_periods_are_refused(tmp_path):
    status, err, peak = run_main(map_tool.main, ['--settle', '1e9', '--out', str(tmp_path)])
    assert status == 1 and peak < SMALL_PEAK and 'RK4 steps' in single_error(err)


def test_descent_hold_before_1e9_is_refused_with_its_estimate(tmp_path):
    status, err, peak = run_main(descent_tool.main, ['--hold-before', '1e9', '--out',
                                                     str(tmp_path), '--no-plot'])
    line = single_error(err)
    assert status == 1 and peak < SMALL_PEAK
    assert '--hold-before 1e+09 s' in line and '2e+11 sub-steps' in line
    assert 'over the limit of 1 h' in line and 'arrays' in line


def test_descent_tiny_step_huge_length_and_slow_hoist_are_refused(tmp_path):
    for option, value in (('--step', '1e-9'), ('--to-length', '1e300'), ('--speed', '1e-9')):
        status, err, peak = run_main(descent_tool.main, [option, value, '--out',
                                                         str(tmp_path), '--no-plot'])
        assert status == 1 and peak < SMALL_PEAK and 'sub-steps' in single_error(err)


def test_sweep_and_tune_curves_of_a_billion_points_are_refused(tmp_path):
    status, err, peak = run_main(sweep_tool.main, ['--points', str(10 ** 9), '--out',
                                                   str(tmp_path), '--no-plot'])
    assert status == 1 and peak < SMALL_PEAK and '1000000000 points' in single_error(err)
    status, err, peak = run_main(tune_tool.main, ['--curves', '--points', str(10 ** 9),
                                                  '--out', str(tmp_path)])
    assert status == 1 and peak < SMALL_PEAK and '1000000000 points' in single_error(err)


def test_force_size_lifts_the_time_limit(tmp_path, monkeypatch):
    # A 3-point linear map is just over a limit lowered far below its estimate.
    monkeypatch.setattr(_common, 'TIME_LIMIT_S', 0.5 * 3 * map_tool.LINEAR_COST_S)
    argv = ['--case', '2', '--x', 'eta', '0.5', '2', '3', '--y', 'mu', '0.05', '0.05', '1',
            '--method', 'linear', '--no-plot']
    status, err, _ = run_main(map_tool.main, argv + ['--out', str(tmp_path / 'a')])
    assert status == 1 and 'over the limit of' in single_error(err)
    status, err, _ = run_main(map_tool.main, argv + ['--out', str(tmp_path / 'b'),
                                                     '--force-size'])
    assert status == 0, err
    assert (tmp_path / 'b' / 'map.csv').read_text().count('\n') == 4


def test_force_size_lifts_the_memory_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(_common, 'memory_limit', lambda: 1.0)
    argv = ['--case', 'none', '--d1', '0.1', '--f1', '0.01', '--n-range', '0.9', '1.1',
            '--points', '3', '--settle', '2', '--measure', '1', '--zone-points', '0',
            '--no-plot']
    status, err, _ = run_main(sweep_tool.main, argv + ['--out', str(tmp_path / 'a')])
    assert status == 1 and 'half the available memory' in single_error(err)
    status, err, _ = run_main(sweep_tool.main, argv + ['--out', str(tmp_path / 'b'),
                                                       '--force-size'])
    assert status == 0, err


def test_memory_limit_is_half_of_mem_available(tmp_path):
    meminfo = tmp_path / 'meminfo'
    meminfo.write_text('MemTotal: 8000 kB\nMemAvailable:    2000 kB\n')
    assert _common.memory_limit(str(meminfo)) == 1000 * 1024
    assert _common.memory_limit(str(tmp_path / 'missing')) == _common.MEMORY_FALLBACK
