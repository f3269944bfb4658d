"""
Tests of crane_absorber.studies.descent: the swing while the cable pays out, frozen vs retuned.

Oracles: the live engine itself (crane_absorber.live.engine.LiveSim, step by step and bit for
bit, for the retuned absorber, the frozen one and the baseline); the adiabatic invariant of a
slowly lowered pendulum (amplitude ~ l^(-3/4)); the tuning schedule (crane_absorber.tuning).
"""

import math
import subprocess
import sys

from crane_absorber import model, tuning
from crane_absorber.errors import ParameterError
from crane_absorber.live import settings as live_settings
from crane_absorber.live.engine import LiveSim
from crane_absorber.studies import descent
import numpy as np
import pytest


SETTINGS = {'absorber.kind': 'tri_pendulum', 'payload.mass': 850.0,
            'payload.cable_length': 20.0, 'payload.damping': 14000.0,
            'absorber.arm_mass': 50.0, 'absorber.arm_length': 2.8,
            'absorber.side_arm_length': 2.0, 'absorber.damping': 30.0,
            'absorber.damping_mode': 'relative', 'force.amplitude': 20.0,
            'force.frequency': 0.6, 'force.direction': 'horizontal',
            'hoist.target_length': 24.0, 'hoist.max_speed': 1.0,
            'payload.initial_angle': 0.02, 'tuning.mass_speed': 0.05}
STEPS = 2400


def _live(settings, steps=STEPS):
    sim = LiveSim(settings)
    rows = []
    for _ in range(steps):
        sim.run(1)
        rows.append(sim.state + sim.baseline_state + (sim.absorber_state['arm_length'],))
    return np.array(rows), sim


def _offline(crane, force, **options):
    return descent.descent(crane, force, 20.0, 24.0, forcing='fixed', speed=1.0,
                           start='rest', initial_angle=0.02, record_every=1,
                           hold_after=STEPS * 0.005, reference=False, **options)


@pytest.mark.parametrize('mode', ['den_hartog', 'paper_den_hartog'])
def test_retuned_descent_is_the_live_engine_step_by_step(mode):
    settings = dict(SETTINGS, **{'tuning.mode': mode})
    live, sim = _live(settings)
    crane, force = live_settings.build_crane(live_settings.complete_settings(settings))
    result = _offline(crane, force, mode=mode)
    n = min(STEPS, len(result.t) - 1)
    assert n == STEPS
    np.testing.assert_allclose(result.t[1:n + 1], np.arange(1, n + 1) * 0.005, atol=1e-9)
    # One engine (live.rig.CraneRig) under both: the trajectories are bit-identical.
    np.testing.assert_array_equal(result.payload[2][1:n + 1], live[:n, 0])
    np.testing.assert_array_equal(result.absorber[2][1:n + 1], live[:n, 1])
    np.testing.assert_array_equal(result.payload[0][1:n + 1], live[:n, 4])
    np.testing.assert_array_equal(result.geometry[1:n + 1], live[:n, 8])
    assert result.retunes == sim.retunes
    assert result.geometry[-1] != result.geometry[0]         # the masses did move


def test_frozen_descent_is_the_live_engine_in_manual_mode():
    tuned = dict(SETTINGS, **{'tuning.mode': 'den_hartog'})
    crane, force = live_settings.build_crane(live_settings.complete_settings(tuned))
    start = tuning.retune(crane, 'den_hartog', 20.0).absorber
    manual = dict(SETTINGS, **{'tuning.mode': 'manual', 'absorber.arm_length': start.arm_length,
                               'absorber.damping': start.damping})
    live, _ = _live(manual)
    result = _offline(crane, force, mode='den_hartog')
    assert result.frozen_geometry == pytest.approx(start.arm_length)
    np.testing.assert_array_equal(result.payload[1][1:STEPS + 1], live[:, 0])
    np.testing.assert_array_equal(result.absorber[1][1:STEPS + 1], live[:, 1])


def test_defaults_are_the_live_nodes_handed_in_not_imported():
    # descent drives the live engine's rig with its own defaults: they are the live node's
    # parameter defaults, yet descent imports neither the settings table nor the ROS glue.
    defaults = live_settings.SETTINGS_BY_NAME
    assert descent.DEFAULT_SPEED == defaults['hoist.max_speed'].default
    assert descent.DEFAULT_ACCELERATION == defaults['hoist.max_acceleration'].default
    assert descent.DEFAULT_MASS_SPEED == defaults['tuning.mass_speed'].default
    assert descent.DEFAULT_LENGTH_STEP == defaults['tuning.length_step'].default
    assert descent.DEFAULT_LENGTH_ORIGIN == defaults['hoist.min_length'].default
    code = ('import sys, crane_absorber.studies.descent; '
            'bad = [m for m in ("crane_absorber.live.settings", "crane_absorber.live.engine", '
            '"crane_absorber.ros", "rclpy") if m in sys.modules]; '
            'sys.exit(1 if bad else 0)')
    assert subprocess.run([sys.executable, '-c', code]).returncode == 0


def test_the_masses_move_at_the_bounded_speed_towards_the_schedule():
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, d1=0.1, d2=0.04)
    r = descent.descent(crane, force, 20.0, 30.0, speed=1.0, mass_speed=0.02, step=0.02,
                        hold_after=20.0, reference=False)
    dt = np.diff(r.t)
    moves = np.abs(np.diff(r.geometry))
    assert np.all(moves <= 0.02 * dt + 1e-12)
    assert np.max(np.abs(r.geometry - r.geometry_target)) > 0.05     # it lags at 0.02 m/s
    final = tuning.retune(crane, 'den_hartog', 30.0).absorber
    assert r.geometry_target[-1] == pytest.approx(final.arm_length)
    assert r.damping[-1] == pytest.approx(final.damping)
    assert r.geometry[-1] == pytest.approx(final.arm_length, abs=1e-9)   # caught up
    assert np.all(np.diff(r.cable_length) >= -1e-12)
    assert r.cable_length[-1] == 30.0
    # The hoist arrived (the run ended hold_after seconds later, not at a time-out).
    assert r.t[-1] == pytest.approx(r.t_hoist_end + 20.0, abs=0.2)
    assert r.t_hoist_end < 15.0
    assert np.max(np.abs(r.hoist_speed)) <= 1.0 + 1e-12


def test_retuning_beats_the_frozen_absorber_on_a_long_cable():
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, d1=0.1, d2=0.04)
    r = descent.descent(crane, force, 20.0, 35.0, speed=1.0, forcing='resonant', step=0.02,
                        hold_after=60.0)
    s = r.summary()['variants']
    # The same tuned absorber at the start; the retune target then follows the cable
    # continuously (grid values interpolated, as in the live engine), so the two swings part
    # only slowly while the cable is still near its starting length.
    assert r.payload[1][0] == r.payload[2][0]
    early = r.cable_length < 20.0 + 0.5 * descent.DEFAULT_LENGTH_STEP
    assert early.sum() >= 3
    np.testing.assert_allclose(r.payload[1][early], r.payload[2][early], rtol=1e-3)
    assert s['retuned']['payload_final'] < 0.95 * s['frozen']['payload_final']
    assert s['frozen']['payload_final'] < s['baseline']['payload_final']
    qs = r.quasi_static
    # Quasi-static: at the start both are the same tuned absorber; at 35 m the frozen one is
    # detuned to almost nothing while the retuned one still cuts the swing.
    assert qs.frozen[0] == pytest.approx(qs.retuned[0], rel=1e-9)
    assert qs.retuned[-1] < 0.8 * qs.frozen[-1]
    assert qs.frozen[-1] > 0.9 * qs.baseline[-1]
    np.testing.assert_allclose(qs.frequency, np.sqrt(model.GRAVITY / qs.cable_length))


def test_slow_lowering_of_a_free_swing_follows_the_adiabatic_invariant():
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.0, d1=0.0, d2=0.04)
    r = descent.descent(crane, force, 20.0, 40.0, speed=0.2, acceleration=0.1, forcing='free',
                        start='rest', initial_angle=0.05, step=0.02, hold_after=30.0)
    after = r.t > r.t_hoist_end
    ratio = np.max(np.abs(r.payload[0][after])) / 0.05
    assert ratio == pytest.approx(2.0 ** -0.75, rel=0.02)
    assert r.quasi_static is None


def test_summary_is_plain_numbers():
    crane, force = model.case2_from_groups(0.05, 1.0, lam=0.04, d1=0.1, d2=0.1)
    r = descent.descent(crane, force, 20.0, 22.0, speed=1.0, step=0.02, hold_after=5.0)
    s = r.summary()
    assert s['geometry_name'] == 'length'
    assert set(s['variants']) == set(descent.VARIANTS)
    for v in s['variants'].values():
        for key, value in v.items():
            assert value is None or isinstance(value, float), key
    assert s['variants']['baseline']['absorber_peak'] == 0.0


@pytest.mark.parametrize('options, name', [
    ({'mode': 'fastest'}, 'mode'), ({'forcing': 'gusty'}, 'forcing'),
    ({'speed': 0.0}, 'speed'), ({'forcing': 'free', 'start': 'steady'}, 'start'),
    ({'forcing': 'fixed', 'force_frequency': 0.0}, 'force.frequency'),
    ({'mass_speed': -1.0}, 'mass_speed')])
def test_bad_inputs_are_rejected(options, name):
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, d1=0.1, d2=0.04)
    if 'force_frequency' in options:
        force = model.SideForce(force.amplitude, options.pop('force_frequency'))
    with pytest.raises(model.ParameterError) as info:
        descent.descent(crane, force, 20.0, 30.0, **options)
    assert info.value.name == name


def test_untunable_cranes_and_impossible_starts_are_rejected():
    crane, force = model.case1_from_groups(0.5, 1.0, lam=0.004)
    with pytest.raises(model.ParameterError):
        descent.descent(crane, force, 20.0, 30.0)
    tri, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002)
    with pytest.raises(tuning.TuningError):
        descent.descent(tri, force, 8.0, 30.0)           # eta = 4 < eta_lim at the start
    assert math.isfinite(tuning.corrected_eta_limit(0.05))


def test_a_constructor_pair_in_place_of_the_crane_is_refused_with_the_cure():
    pair = model.case3_from_groups(0.05, 10.0, 1.4)
    with pytest.raises(ParameterError, match=r'descent\(crane, force'):
        descent.descent(pair, pair[1], 30.0, 10.0)
