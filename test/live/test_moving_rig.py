"""
The rig while a retune moves the absorber masses: smooth, bounded, and with the moving terms.

The mass drives plan each arm distance like the hoist plans the cable; each sub-step hands the
model S, J and their rates. Checked against the point-mass Lagrangian (``test_dynamics``,
``spatial_oracles``) stepped with the same RK4 along the same arm motion, which the masses'
quasi-static update (S and J of the step, no rates) does not follow. The spatial rig:
``test/spatial/test_spatial_moving.py``.
"""

import math

from crane_absorber import dynamics
from crane_absorber.live.hoist import HoistController
from crane_absorber.live.rig import CraneRig, WARN
from moving_oracles import crane_and_force, oracle_rk4, run_retune, STEP
import numpy as np
import pytest
from test_dynamics import PointMasses, si_cranes


@pytest.mark.slow
def test_a_retune_moves_the_masses_smoothly_and_the_rig_follows_the_point_masses():
    crane, force = crane_and_force()
    x0 = (0.2, 0.15, 0.0, 0.1)
    rig = CraneRig(crane, force, HoistController(20.0, 0.5, 0.3), step=STEP, mass_speed=0.2,
                   mass_acceleration=0.5, baseline=False, state=x0)
    start = crane.absorber.arm_length
    plan, states = run_retune(rig, start + 0.3, 200)
    t, h, v, a = np.array(plan).T
    assert h[0] == start and np.all(np.diff(h) >= 0.0)
    assert np.max(v) == pytest.approx(0.2) and np.max(np.abs(a)) == pytest.approx(0.5)
    # Continuous: each step starts where the last one's plan ended.
    assert h[1:] == pytest.approx(h[:-1] + v[:-1] * STEP + 0.5 * a[:-1] * STEP ** 2, abs=1e-12)
    assert v[1:] == pytest.approx(v[:-1] + a[:-1] * STEP, abs=1e-12)
    assert rig.geometry_moving
    oracle = PointMasses(crane, force, motion={'arm_length': None})
    want = oracle_rk4(oracle, x0, plan)
    assert np.max(np.abs(states - want)) < 1e-8            # measured 3e-9 rad
    quasi_static = oracle_rk4(oracle, x0, plan, frozen=True)
    assert np.max(np.abs(quasi_static - want)) > 1e-4      # measured 3e-3 rad in 1 s
    # The masses arrive (0.3 m at 0.2 m/s, 0.4 s of ramps): still again, at the target.
    for _ in range(300):
        rig.step()
    assert not rig.geometry_moving
    assert rig.geometry['arm_length'] == start + 0.3
    assert not dynamics.masses_move(rig.params)
    tb = crane.with_absorber(arm_length=start + 0.3).reduce()
    assert (rig.params.first_moment, rig.params.inertia) == (tb.first_moment, tb.inertia)


def test_a_moving_payload_drop_moves_the_baseline_with_it():
    """Case I: the payload is body 2's moving mass; the baseline hangs at l + L2(t)."""
    crane = si_cranes()['case1']
    rig = CraneRig(crane, None, HoistController(11.0, 0.5, 0.3), step=STEP, mass_speed=0.1,
                   state=(0.1, 0.1, 0.0, 0.0))
    rig.set_crane(crane.with_absorber(payload_drop=6.5))
    for _ in range(100):
        rig.step()
    p, base = rig.params, rig.baseline_params
    drop = p.first_moment / crane.payload.mass
    assert p.payload_lever == pytest.approx(drop, rel=1e-12)
    assert base.length == pytest.approx(11.0 + drop, rel=1e-12)
    assert base.length_rate == pytest.approx(p.first_moment_rate / crane.payload.mass)
    assert base.length_rate == pytest.approx(-0.1)


def test_a_move_through_an_invalid_geometry_stops_the_masses_where_they_are():
    crane = si_cranes()['case3']
    rig = CraneRig(crane, None, HoistController(20.0, 0.5, 0.3), step=STEP, mass_speed=0.5)
    rig.target = {'arm_length': 1.5, 'side_arm_length': 1.8}   # h1 would pass h2
    for _ in range(600):
        rig.step()
    h1, h2 = rig.geometry['arm_length'], rig.geometry['side_arm_length']
    assert rig.geometry_stalls == 1 and not rig.geometry_moving
    assert h1 > h2 == 1.8 and h1 < 1.8 + 0.5 * STEP
    assert rig.events[-1][0] == WARN and 'not valid' in rig.events[-1][1]
    assert rig.crane.absorber.arm_length == h1
    assert not dynamics.masses_move(rig.params)
    assert all(math.isfinite(v) for v in rig.state)


def test_the_rig_default_mass_acceleration_is_the_live_default():
    from crane_absorber.live import rig, settings
    assert rig.MASS_ACCELERATION == settings.SETTINGS_BY_NAME['tuning.mass_acceleration'].default


def test_with_hoist_is_replace():
    from crane_absorber.live.rig import with_hoist
    from crane_absorber.spatial import model as smod
    crane = si_cranes(200.0)['case3']
    for p in (dynamics.make_params(crane.reduce()), smod.make_params(crane, heading=0.3)):
        want = p._replace(length=12.5, length_rate=-0.3, length_accel=0.1, t_ref=4.0)
        got = with_hoist(p, 12.5, -0.3, 0.1, 4.0)
        assert type(got) is type(p) and got == want
