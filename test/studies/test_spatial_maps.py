"""
Spatial maps: the planar special case, per-axis and radial amplitudes, where they run, bad input.

The planar special case (wind and unit at heading 0, no second unit) is the planar map: the
swing along x to 1e-10 (not bit for bit: the spatial equations, with their 4x4 mass matrix,
round differently from the planar ones), the radial swing to the crest interpolation (of
sin^2 of the swing angle instead of the angle). A spatial map is the same array bit for bit
in this process, on a LocalCluster of two workers and on a real ``dask scheduler`` with two
``dask worker`` processes.
"""

import contextlib
import io
import os
import sys

from crane_absorber import execution
from crane_absorber.studies import maps, spatial_maps
from crane_absorber.tools import map as map_tool
import numpy as np
import pytest

FIXED = {'mu': 0.05, 'eta': 10.0, 'gamma': 1.3, 'd1': 0.05, 'd2': 0.08, 'f1': 0.004}
X = ('eta', np.linspace(8.0, 12.0, 3))
Y = ('n', np.linspace(0.9, 1.1, 2))
SHORT = {'periods_settle': 4, 'periods_measure': 1}
FIELDS = spatial_maps.SpatialMapPart.FIELDS + ('frequency', 'valid', 'settled')


def relative(a, b):
    return float(np.max(np.abs(a - b) / np.abs(b)))


def heading_map(**options):
    """Return a tiny Case III spatial map over the wind heading and the unit's heading."""
    return spatial_maps.spatial_map('tri_pendulum', ('wind_heading_deg', [0.0, 40.0, 90.0]),
                                    ('absorber_heading_deg', [0.0, 30.0]),
                                    dict(FIXED, n=1.0), **SHORT, **options)


def assert_same(a, b):
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.step, a.t_end) == (b.step, b.t_end)


def test_the_planar_special_case_of_a_spatial_map_is_the_planar_map():
    planar = maps.steady_map('tri_pendulum', X, Y, FIXED, **SHORT)
    space = spatial_maps.spatial_map('tri_pendulum', X, Y,
                                     dict(FIXED, wind_heading_deg=0.0,
                                          absorber_heading_deg=0.0, second_unit=0.0),
                                     **SHORT)
    assert np.all(space.settled) and (space.step, space.t_end) == (planar.step, planar.t_end)
    assert relative(space.payload_x, planar.payload) < 1e-10
    assert relative(space.linear_payload_x, planar.linear_payload) < 1e-10
    assert relative(space.absorber, planar.absorber) < 1e-10
    assert relative(space.linear_absorber, planar.linear_absorber) < 1e-10
    assert relative(space.baseline, planar.baseline) < 1e-10
    # Radially: the crest of sin^2 of the swing angle, not of the angle (40 steps a period).
    assert relative(space.payload, planar.payload) < 1e-5
    assert relative(space.linear_payload, planar.linear_payload) < 1e-10
    # In the plane nothing moves across it.
    assert np.all(space.payload_y == 0.0) and np.all(space.linear_payload_y == 0.0)
    assert np.all(space.second_absorber == 0.0)


def test_radial_and_per_axis_amplitudes_agree():
    space = heading_map()
    assert np.all(space.settled)
    for prefix in ('', 'linear_'):
        radial = getattr(space, prefix + 'payload')
        along_x, along_y = (getattr(space, prefix + 'payload_' + a) for a in 'xy')
        assert np.all(radial >= along_x) and np.all(radial >= along_y)
        # sin^2 of the swing angle is the sum of the squared direction components, each at
        # most its own largest: the radial swing is at most the two axes' together.
        assert np.all(np.sin(radial) ** 2 <= (np.sin(along_x) ** 2 + np.sin(along_y) ** 2)
                      * (1.0 + 1e-6))
    # The unit in the plane x-z: the wind along x swings the payload in that plane, across
    # it (90 deg) along y; in between on both. A unit turned by 30 deg couples the two.
    assert space.payload_y[0, 0] == 0.0 and space.linear_payload_y[0, 0] == 0.0
    assert space.payload_x[0, 2] < 1e-12 * space.payload_y[0, 2]
    assert np.all(space.payload_x[:, 1] > 0.2 * space.payload[:, 1])
    assert np.all(space.payload_y[:, 1] > 0.2 * space.payload[:, 1])
    assert space.payload_y[1, 0] > 1e-3 * space.payload_x[1, 0]
    # The unit protects its own plane: turned by 30 deg, the wind along x swings more.
    assert space.linear_payload[1, 0] > space.linear_payload[0, 0]


def test_a_second_unit_as_an_axis_swings_and_the_radial_swing_is_isotropic_without_units():
    space = spatial_maps.spatial_map('tri_pendulum', ('wind_heading_deg', [0.0, 90.0]),
                                     ('second_unit', [0.0, 1.0]), dict(FIXED, n=1.0),
                                     method='linear')
    assert np.all(space.linear_second_absorber[0] == 0.0)
    assert np.all(space.linear_second_absorber[1, 1] > 0.1 * space.linear_absorber[1, 1])
    # Two units: the wind along either axis meets one; the baseline is isotropic.
    assert relative(space.linear_payload[1, 1], space.linear_payload[1, 0]) < 1e-6
    np.testing.assert_allclose(space.baseline[:, 1], space.baseline[:, 0], rtol=1e-12)


def test_a_spatial_map_does_not_depend_on_the_chunks():
    assert_same(heading_map(chunk=2), heading_map(chunk=100))

    def flags(chunk):
        return spatial_maps.spatial_map('tri_pendulum', ('follower', [0.0, 1.0]),
                                        ('second_unit', [0.0, 1.0]), dict(FIXED, n=1.0),
                                        **SHORT, chunk=chunk)
    assert_same(flags(1), flags(4))


@pytest.mark.cluster
@pytest.mark.slow
def test_a_spatial_map_is_the_same_on_two_local_workers():
    pytest.importorskip('distributed')
    serial = heading_map(chunk=2)
    runner = execution.DaskExecutor.local(2)
    try:
        assert_same(heading_map(chunk=2, executor=runner), serial)
    finally:
        runner.close()


@pytest.mark.cluster
@pytest.mark.slow
def test_a_spatial_map_is_the_same_on_a_real_scheduler(tmp_path, request):
    pytest.importorskip('distributed')
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..', 'tools'))
    try:
        import test_cluster_tools as real
    finally:
        sys.path.pop(0)
    if not real.DASK.exists():
        pytest.skip(f'{real.DASK} is not installed')
    from distributed import Client

    processes = []

    def stop_all():
        for process in reversed(processes):
            real._stop(process)
    request.addfinalizer(stop_all)
    address = real._start_scheduler(processes, tmp_path)
    for i in range(2):
        real._start_worker(processes, tmp_path, address, f'spatial-worker-{i}')
    with Client(address, timeout=30) as client:
        client.wait_for_workers(2, timeout=90)
    serial = heading_map(chunk=2)
    with execution.DaskExecutor.connect(address) as runner:
        assert_same(heading_map(chunk=2, executor=runner), serial)


def run_map(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = map_tool.main(argv)
    return status, out.getvalue(), err.getvalue()


def one_error(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('ERROR: '), err
    return lines[0]


@pytest.mark.parametrize('argv, words', [
    (['--wind-heading', 'nan'], ('wind_heading_deg = nan', 'finite')),
    (['--x', 'wind_heading_deg', '0', '90', '3', '--y', 'absorber_heading_deg', '0', '90',
      '2', '--case', '2'], ('absorber_heading_deg', "kind 'below'", 'tri_pendulum')),
    (['--case', '1', '--second-unit'], ('second_unit', "kind 'cable'")),
    (['--x', 'second_unit', '0', '0.5', '2'], ('second_unit', '0 or 1')),
    (['--x', 'wind_heading_deg', '0', '90', '3', '--wind-heading', '10'],
     ('wind_heading_deg is an axis',)),
])
def test_bad_spatial_inputs_are_one_error_line(tmp_path, argv, words):
    status, out, err = run_map(argv + ['--out', str(tmp_path / 'map'), '--no-plot'])
    line = one_error(err)
    assert status == 1 and out == ''
    assert all(w in line for w in words), line
    assert not (tmp_path / 'map').exists()


def test_the_command_writes_a_spatial_map_with_its_axes(tmp_path):
    status, out, err = run_map(['--x', 'wind_heading_deg', '0', '90', '2', '--y', 'n', '0.9',
                                '1.1', '2', '--settle', '3', '--measure', '1', '--show', 'y',
                                '--out', str(tmp_path), '--json'])
    assert status == 0, err
    header = (tmp_path / 'map.csv').read_text().splitlines()[0].split(',')
    for column in ('nonlinear_payload_rad', 'nonlinear_payload_x_rad',
                   'nonlinear_payload_y_rad', 'linear_payload_x_rad', 'linear_payload_y_rad',
                   'nonlinear_second_absorber_rad'):
        assert column in header
    assert (tmp_path / 'map.png').stat().st_size > 0
    assert '"spatial": true' in out


def test_the_size_estimate_costs_a_spatial_step_more_than_a_planar_one(monkeypatch):
    from crane_absorber.tools import _common

    seen = []
    monkeypatch.setattr(_common, 'check_size', lambda what, memory, seconds, *a: seen.append(
        (what, seconds)))
    for spatial in (False, True):
        map_tool.check_size(100, 100, 'nonlinear', 30, 3, 40, 5000, spatial=spatial)
    (planar, planar_s), (space, space_s) = seen
    assert space.startswith('a spatial map') and 'spatial RK4 steps' in space
    assert space_s == pytest.approx(planar_s * spatial_maps.COST_FACTOR)
    assert map_tool.SPATIAL_STEP_COST_S == pytest.approx(1e-5)
