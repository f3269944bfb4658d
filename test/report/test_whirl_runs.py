"""
The whirling study's runs: a nonlinear spatial map per configuration (report.beyond_spatial).

Against a direct integration of the same start (at rest, the out-of-plane disturbance) the
map's per-axis swings are the crests of the sampled ones; in this process and on two local
workers the runs are the same bit for bit.
"""

import dataclasses
import math

from crane_absorber.report import beyond_spatial
from crane_absorber.spatial import integrate, model as spatial_model
import numpy as np
import pytest

FORCES = (300.0, 450.0)
RATIOS = (0.95, 1.0)
PERIODS, STEP = 20, 0.08


def configurations():
    crane, force, _ = beyond_spatial.design_crane()
    halves = crane.with_absorber(arm_mass=0.5 * crane.absorber.arm_mass,
                                 damping=0.5 * crane.absorber.damping)
    return crane, force, {'payload alone': (crane.baseline(), force, {}),
                          'two units': (halves, force, {'second_unit': True})}


def runs(executor=None):
    crane, _, confs = configurations()
    omega = math.sqrt(crane.gravity / beyond_spatial.DESIGN['length'])
    return beyond_spatial.whirl_runs(confs, FORCES, RATIOS, omega, PERIODS, STEP,
                                     executor=executor), omega


def test_the_runs_are_the_crests_of_a_direct_integration():
    result, omega = runs()
    crane, force, confs = configurations()
    along, lateral = result['payload alone']
    assert along.shape == lateral.shape == (len(FORCES), len(RATIOS))
    for i, f in enumerate(FORCES):
        for j, r in enumerate(RATIOS):
            point = spatial_model.make_params(crane.baseline(), dataclasses.replace(
                force, amplitude=f, frequency=r * omega, direction='horizontal'))
            x0 = np.zeros((1, 8))
            x0[0, 1] = beyond_spatial.WHIRL_DISTURBANCE
            period = 2.0 * math.pi / (r * omega)
            span = PERIODS * 2.0 * math.pi / (min(RATIOS) * omega)
            t, x = integrate.integrate_batch(spatial_model.stack_params([point]), x0, span,
                                             STEP / 8.0, record_every=1)
            last = t >= span - 0.2 * PERIODS * period
            th, ps = x[last, 0, 0], x[last, 0, 1]
            sampled = np.max(np.abs(th)), np.max(np.arcsin(np.abs(np.cos(th) * np.sin(ps))))
            assert along[i, j] == pytest.approx(sampled[0], rel=1e-4)
            assert lateral[i, j] == pytest.approx(sampled[1], rel=1e-4)


@pytest.mark.cluster
@pytest.mark.slow
def test_the_runs_are_the_same_on_two_local_workers():
    pytest.importorskip('distributed')
    from crane_absorber import execution

    serial, _ = runs()
    runner = execution.DaskExecutor.local(2)
    try:
        spread, _ = runs(runner)
    finally:
        runner.close()
    assert list(spread) == list(serial)
    for name in serial:
        for a, b in zip(spread[name], serial[name]):
            assert np.array_equal(a, b), name
