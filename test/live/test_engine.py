"""
Tests of the live simulation engine without ROS.

Settings, hoist, pacing, commands, retuning, divergence, determinism, and physics oracles run
through the live path.
"""

from collections import Counter
import math
import subprocess
import sys

from crane_absorber import cases, dynamics, model, tuning
from crane_absorber.live import rig
from crane_absorber.live import settings as live_settings
from crane_absorber.live.engine import ERROR, LiveSim, OK, WARN
from crane_absorber.live.hoist import HoistController
from crane_absorber.live.pacing import Pacer, RateMeter
from crane_absorber.live.rig import CraneRig
from crane_absorber.model import ParameterError
import pytest


G = model.GRAVITY

FLOAT_SETTINGS = [s for s in live_settings.SETTINGS if s.value_type is float]


def payload_only(**extra):
    """Return the settings of an undamped, unforced payload alone (a plain pendulum)."""
    settings = {'absorber.kind': 'none', 'payload.damping': 0.0, 'force.amplitude': 0.0}
    settings.update(extra)
    return settings


def levels(sim):
    return {name: level for name, level, _, _ in sim.diagnostics()}


def values(sim, status):
    for name, _, _, pairs in sim.diagnostics():
        if name == status:
            return dict(pairs)
    raise KeyError(status)


# --- settings ---------------------------------------------------------------------------------

def test_every_setting_is_documented_with_unit_and_range():
    names = [s.name for s in live_settings.SETTINGS]
    assert len(names) == len(set(names))
    for spec in live_settings.SETTINGS:
        assert spec.description.strip(), spec.name
        assert live_settings.check_value(spec.name, spec.default) == spec.default, spec.name
        if spec.value_type is float:
            assert spec.low is not None and spec.high is not None, spec.name
            assert spec.low <= spec.default <= spec.high, spec.name
            assert spec.unit or spec.name in ('real_time_factor', 'afap_budget'), spec.name


@pytest.mark.parametrize('spec', FLOAT_SETTINGS, ids=lambda s: s.name)
def test_float_settings_reject_bad_numbers(spec):
    bad = [math.nan, math.inf, -math.inf, spec.high * 1.5 + 1.0, 'a', True]
    if spec.low > 0:
        bad += [-1.0, spec.low / 2.0]
    elif spec.low == 0:
        bad += [-1e-9]
    for value in bad:
        with pytest.raises(ParameterError) as info:
            live_settings.check_value(spec.name, value)
        assert spec.name in str(info.value)
        assert repr(value) in str(info.value)


def test_choice_bool_and_unknown_settings():
    with pytest.raises(ParameterError, match='tuning.mode'):
        live_settings.check_value('tuning.mode', 'fast')
    with pytest.raises(ParameterError, match='absorber.locked'):
        live_settings.check_value('absorber.locked', 1)
    with pytest.raises(ParameterError, match='payload.mas'):
        live_settings.check_value('payload.mas', 1.0)
    assert live_settings.check_value('payload.mass', 7) == 7.0


def test_complete_settings_defaults_and_kind():
    settings = live_settings.complete_settings({'payload.cable_length': 30.0})
    assert settings['hoist.target_length'] == 30.0
    assert settings['absorber.kind'] == 'tri_pendulum'
    with pytest.raises(ParameterError, match='absorber.length'):
        live_settings.complete_settings({'absorber.kind': 'cable', 'absorber.length': 3.0})
    none = live_settings.complete_settings({'absorber.kind': 'none'})
    assert not any(name.startswith('absorber.') and name != 'absorber.kind' for name in none)


def test_inconsistent_settings_are_rejected():
    with pytest.raises(ParameterError, match='absorber.arm_length'):
        LiveSim({'absorber.arm_length': 1.5, 'absorber.side_arm_length': 2.0})
    with pytest.raises(ParameterError, match='hoist.min_length'):
        LiveSim({'hoist.min_length': 30.0, 'hoist.max_length': 25.0})
    with pytest.raises(ParameterError, match='payload.cable_length'):
        LiveSim({'payload.cable_length': 80.0})
    with pytest.raises(ParameterError, match='tuning.mode'):
        LiveSim({'absorber.kind': 'cable', 'tuning.mode': 'den_hartog'})


def test_check_stamp():
    live_settings.check_stamp('s', 10.2, 10.0, 0.5)
    live_settings.check_stamp('s', 0.0, 10.0, 0.5)         # unstamped
    with pytest.raises(ParameterError, match='future'):
        live_settings.check_stamp('s', 11.0, 10.0, 0.5)
    with pytest.raises(ParameterError):
        live_settings.check_stamp('s', math.nan, 10.0, 0.5)


# --- hoist, pacer, rate ----------------------------------------------------------------------

@pytest.mark.parametrize('distance', [6.0, 0.05, -4.0])
def test_hoist_reaches_target_within_speed_and_acceleration(distance):
    h, v_max, a_max = 0.005, 0.5, 0.3
    hoist = HoistController(20.0, v_max, a_max)
    hoist.target = 20.0 + distance
    lengths, speeds, accels = [], [], []
    for _ in range(20000):
        if not hoist.moving:
            break
        accels.append(hoist.plan(h))
        hoist.advance(h)
        lengths.append(hoist.length)
        speeds.append(hoist.speed)
    assert not hoist.moving
    assert hoist.length == hoist.target
    assert max(abs(v) for v in speeds) <= v_max + 1e-12
    assert max(abs(a) for a in accels) <= a_max + 1e-12
    overshoot = max((length - hoist.target) * math.copysign(1.0, distance)
                    for length in lengths)
    assert overshoot < 1e-3
    # Time-optimal trapezoid (or triangle) profile: the controller is close to it.
    d = abs(distance)
    optimum = d / v_max + v_max / a_max if d > v_max ** 2 / a_max else 2 * math.sqrt(d / a_max)
    assert optimum <= len(lengths) * h < optimum * 1.05 + 0.1


def test_pacer_scales_caps_and_counts():
    pacer = Pacer(0.005, real_time_factor=2.0, max_catch_up=0.25)
    assert pacer.steps_due(100.0) == 0
    total = sum(pacer.steps_due(100.0 + 0.01 * k) for k in range(1, 101))
    assert total == 400                           # 1 s of wall time at 2x, 5 ms steps
    assert pacer.overruns == 0
    assert pacer.steps_due(102.0) == 100          # 1 s stall: capped at 0.25 s (x2)
    assert pacer.overruns == 1
    assert pacer.dropped_time == pytest.approx(0.75)
    assert pacer.steps_due(101.0) == 0
    assert pacer.clock_jumps == 1


def test_rate_meter():
    meter = RateMeter(window=1.0)
    assert math.isnan(meter.value)
    for k in range(50):
        meter.add(0.1 * k, 0.5 * k)
    assert meter.value == pytest.approx(5.0)


# --- physics through the live path ------------------------------------------------------------

def test_small_free_swing_is_the_linear_pendulum():
    angle = 0.01
    sim = LiveSim(payload_only(**{'payload.initial_angle': angle}))
    omega = math.sqrt(G / 20.0)
    for _ in range(10):
        sim.run(173)
        expected = angle * math.cos(omega * sim.t)
        assert sim.telemetry().payload_angle == pytest.approx(expected, abs=2e-6)
    tel = sim.telemetry()
    assert tel.payload_amplitude == pytest.approx(angle, rel=1e-3)
    assert tel.payload_position[0] == pytest.approx(20.0 * math.sin(tel.payload_angle))
    assert tel.payload_position[1] == pytest.approx(-20.0 * math.cos(tel.payload_angle))


def test_baseline_is_the_payload_alone_under_the_same_inputs():
    common = {'payload.mass': 4000.0, 'payload.damping': 5000.0, 'force.amplitude': 300.0,
              'force.frequency': 0.65}
    with_absorber = LiveSim(dict(common))
    alone = LiveSim(dict(common, **{'absorber.kind': 'none'}))
    for sim in (with_absorber, alone):
        sim.run(100)
        sim.submit_input('external_force', (150.0, 0.0, 0.0))
        sim.submit_input('suspension_acceleration', (0.2, 0.0, 0.1))
        sim.submit({'hoist.target_length': 22.0})
        sim.run(1500)
    assert with_absorber.baseline_state[0] == alone.state[0]
    assert with_absorber.baseline_state[2] == alone.state[2]
    assert (with_absorber.telemetry().baseline_amplitude ==
            alone.telemetry().payload_amplitude)


def test_constant_trolley_acceleration_settles_at_the_equilibrium_angle():
    a = 0.8
    sim = LiveSim({'force.amplitude': 0.0, 'payload.damping': 4e6, 'absorber.damping': 2e4,
                   'absorber.damping_mode': 'absolute'})
    sim.submit_input('suspension_acceleration', (a, 0.0, 0.0))
    sim.run(24000)
    th1, th2, w1, w2 = sim.state
    assert th1 == pytest.approx(-math.atan(a / G), abs=1e-4)
    assert th2 == pytest.approx(-math.atan(a / G), abs=1e-4)
    assert sim.baseline_state[0] == pytest.approx(-math.atan(a / G), abs=1e-4)


def test_slow_hoisting_follows_the_adiabatic_invariant():
    # A single pendulum hoisted slowly: amplitude ~ l^(-3/4). This fails if l' does not reach
    # the dynamics (the 2 l l' th' term).
    sim = LiveSim(payload_only(**{'payload.initial_angle': 0.05, 'hoist.max_speed': 0.05,
                                  'amplitude.window': 10.0}))
    sim.run(2000)
    start = sim.telemetry().payload_amplitude
    sim.submit({'hoist.target_length': 10.0})
    sim.run(int(215.0 / sim.step))
    tel = sim.telemetry()
    assert tel.cable_length == pytest.approx(10.0, abs=1e-6)
    assert tel.payload_amplitude / start == pytest.approx((10.0 / 20.0) ** -0.75, rel=0.03)


def test_static_external_force_deflects_both_models():
    force = 2000.0
    sim = LiveSim({'force.amplitude': 0.0, 'payload.damping': 4e6, 'absorber.damping': 2e4,
                   'absorber.damping_mode': 'absolute'})
    sim.submit_input('external_force', (force, 55.0, 0.0))      # y is out of plane
    sim.run(24000)
    total = sim.settings['payload.mass'] + 3 * sim.settings['absorber.arm_mass']
    assert sim.state[0] == pytest.approx(math.atan(force / (total * G)), abs=1e-4)
    assert sim.baseline_state[0] == pytest.approx(
        math.atan(force / (sim.settings['payload.mass'] * G)), abs=1e-4)


# --- commands, determinism --------------------------------------------------------------------

SCRIPT = [
    (1.0, 'settings', {'hoist.target_length': 23.0}),
    (2.5, 'external_force', (400.0, 0.0, 30.0)),
    (4.0, 'settings', {'force.amplitude': 150.0, 'absorber.damping': 260.0}),
    (5.2, 'suspension_acceleration', (0.3, 0.0, 0.0)),
    (6.0, 'settings', {'absorber.locked': True}),
    (7.5, 'settings', {'absorber.locked': False, 'absorber.arm_length': 2.9}),
]


def scripted_run(chunks):
    sim = LiveSim()
    for at, kind, data in SCRIPT:
        if kind == 'settings':
            sim.submit(data, at=at)
        else:
            sim.submit_input(kind, data, at=at)
    trajectory = []
    for n in chunks:
        sim.run(n)
        trajectory.append((sim.t,) + tuple(sim.state) + tuple(sim.baseline_state)
                          + (sim.hoist.length,))
    return sim, trajectory


def test_same_commands_at_same_times_give_the_same_trajectory():
    sim_a, run_a = scripted_run([500, 500, 600])
    chunks = [1, 7, 13, 250, 229] + [37] * 20 + [360]
    sim_b, run_b = scripted_run(chunks)
    assert sum(chunks) == 1600
    assert run_a[-1] == run_b[-1]
    assert sim_a.telemetry() == sim_b.telemetry()
    sim_c, run_c = scripted_run([1600])
    assert run_c[-1] == run_a[-1]
    # ... and the script matters: a different time of one command changes the end.
    sim_d = LiveSim()
    sim_d.submit({'hoist.target_length': 23.0}, at=1.005)
    sim_d.run(1600)
    assert sim_d.state != sim_a.state


def counting(counts, name, function):
    """Wrap ``function`` so that every call counts in ``counts[name]``."""
    def wrapper(*args, **kwargs):
        counts[name] += 1
        return function(*args, **kwargs)
    return wrapper


def test_a_command_is_checked_once_and_changes_only_what_it_touches(monkeypatch):
    sim = LiveSim()
    sim.run(1)
    counts = Counter()
    monkeypatch.setattr(live_settings, 'check_value',
                        counting(counts, 'check_value', live_settings.check_value))
    monkeypatch.setattr(cases, 'from_fields', counting(counts, 'crane', cases.from_fields))
    monkeypatch.setattr(CraneRig, 'rebuild', counting(counts, 'rebuild', CraneRig.rebuild))
    sim.submit({'hoist.target_length': 25.0})
    assert counts == {'check_value': 1}              # one check, no crane built for it
    sim.run(400)
    assert sim.hoist.target == 25.0 and sim.hoist.length > 20.0
    assert counts == {'check_value': 1}              # a new hoist target rebuilds nothing
    counts.clear()
    sim.submit({'publish.rate': 50.0, 'limits.payload_amplitude': 0.1})
    sim.run(1)
    assert counts == {'check_value': 2}
    counts.clear()
    sim.submit({'absorber.damping': 150.0})
    assert counts == {'check_value': 1, 'crane': 1}  # the crane that checks it
    sim.run(1)
    assert counts == {'check_value': 1, 'crane': 2, 'rebuild': 1}
    assert sim.absorber_state['damping'] == 150.0


def test_commands_apply_at_step_boundaries_only():
    sim = LiveSim()
    sim.run(10)
    sim.submit({'force.amplitude': 500.0}, at=sim.t + 0.012)
    assert sim.settings['force.amplitude'] == 80.0
    sim.run(2)
    assert sim.settings['force.amplitude'] == 80.0      # t + 0.010 < t + 0.012
    sim.run(1)
    assert sim.settings['force.amplitude'] == 500.0     # applied at t + 0.015


def test_rejected_commands_leave_everything_unchanged():
    sim = LiveSim()
    sim.run(50)
    before = (dict(sim.settings), sim.state, sim.inputs)
    bad_settings = [
        {'hoist.target_length': 100.0}, {'hoist.target_length': math.nan},
        {'payload.mass': -5.0}, {'absorber.arm_length': 1.9}, {'force.frequency': math.inf},
        {'step': 0.001}, {'tuning.mode': 'fastest'}, {'absorber.mass': 3.0},
        {'absorber.locked': 'yes'},
    ]
    for changes in bad_settings:
        with pytest.raises(ParameterError) as info:
            sim.submit(changes)
        name = next(iter(changes))
        assert name in str(info.value)
    for name, vector in [('external_force', (math.nan, 0.0, 0.0)),
                         ('external_force', (0.0, 0.0, 2e6)),
                         ('suspension_acceleration', (math.inf, 0.0, 0.0)),
                         ('suspension_acceleration', (30.0, 0.0, 0.0)),
                         ('external_force', (1.0, 2.0))]:
        with pytest.raises(ParameterError) as info:
            sim.submit_input(name, vector)
        assert name in str(info.value)
    sim.run(1)
    assert (dict(sim.settings), sim.inputs) == (before[0], before[2])
    assert not sim._queue


def test_read_only_setting_accepts_its_current_value():
    sim = LiveSim()
    assert sim.submit({'step': sim.settings['step']}) == {'step': sim.settings['step']}
    with pytest.raises(ParameterError, match='read-only'):
        sim.submit({'absorber.kind': 'none'})


def test_reset_restarts_from_the_initial_state_with_the_settings_kept():
    sim = LiveSim({'payload.initial_angle': 0.02})
    sim.submit({'force.amplitude': 200.0})
    sim.submit_input('external_force', (100.0, 0.0, 0.0))
    sim.run(1000)
    sim.reset()
    sim.run(1)
    fresh = LiveSim({'payload.initial_angle': 0.02, 'force.amplitude': 200.0})
    fresh.run(1)
    assert sim.t == fresh.t == pytest.approx(sim.step)
    assert sim.state == fresh.state
    assert sim.inputs == fresh.inputs


def test_lock_keeps_the_absorber_rigid_and_momentum():
    sim = LiveSim({'force.amplitude': 400.0})
    sim.run(3000)
    th1, th2, w1, w2 = sim.state
    p = dynamics.make_params(sim.rig.two_body, length=sim.hoist.length)
    m = dynamics.mass_matrix(sim.state, p)
    momentum = (m[0, 0] + m[0, 1]) * w1 + (m[1, 0] + m[1, 1]) * w2
    sim.submit({'absorber.locked': True})
    sim.run(1)
    relative = sim.state[1] - sim.state[0]
    # The step that applies the lock starts from the rigid rate with the same momentum.
    assert relative == pytest.approx(th2 - th1, abs=1e-9 + abs(w1 - w2) * sim.step)
    sim.run(2000)
    assert sim.state[1] - sim.state[0] == pytest.approx(relative, abs=1e-9)
    assert sim.state[2] == pytest.approx(sim.state[3], abs=1e-9)
    assert momentum != 0.0


# --- tuning ------------------------------------------------------------------------------------

def test_manual_geometry_change_moves_at_the_mass_speed():
    sim = LiveSim({'tuning.mass_speed': 0.02})
    sim.submit({'absorber.arm_length': 2.99})
    sim.run(1)
    start = sim.absorber_state['arm_length']
    sim.run(int(5.0 / sim.step))
    moved = sim.absorber_state['arm_length'] - start
    assert 0.0 < moved <= 0.02 * 5.0 + 1e-9
    assert moved == pytest.approx(0.1, abs=0.02 * sim.step * rig.GEOMETRY_EVERY + 1e-9)
    assert sim.geometry_moving
    sim.run(int(6.0 / sim.step))
    assert sim.absorber_state['arm_length'] == 2.99
    assert not sim.geometry_moving


class FakeRetune:
    """h1 = 0.5 + 0.1 l, damping 100 + l: a tuning rule whose answer is easy to check."""

    def __init__(self):
        self.lengths = []

    def __call__(self, crane, mode, cable_length):
        self.lengths.append(cable_length)
        return crane.with_absorber(arm_length=0.5 + 0.1 * cable_length,
                                   damping=100.0 + cable_length)


def test_retune_follows_the_cable_length_in_bins_at_bounded_speed():
    fake = FakeRetune()
    sim = LiveSim({'tuning.mode': 'den_hartog', 'tuning.mass_speed': 0.5,
                   'tuning.length_step': 0.5, 'hoist.max_speed': 1.0,
                   'hoist.max_acceleration': 1.0}, retune=fake)
    assert sim.absorber_state['arm_length'] == pytest.approx(2.5)
    assert sim.absorber_state['damping'] == pytest.approx(120.0)
    sim.submit({'hoist.target_length': 30.0})
    history = []
    for _ in range(300):
        sim.run(20)
        history.append(sim.absorber_state['arm_length'])
    assert sim.hoist.length == 30.0
    assert sim.absorber_state['arm_length'] == pytest.approx(3.5)
    assert sim.absorber_state['damping'] == pytest.approx(130.0)
    steps = [b - a for a, b in zip(history, history[1:])]
    assert max(steps) <= 0.5 * 20 * sim.step + 1e-9
    assert all(abs((length - 2.0) / 0.5 - round((length - 2.0) / 0.5)) < 1e-9
               for length in fake.lengths)
    assert len(set(fake.lengths)) == len(fake.lengths)      # cached per bin
    # In a retune mode the tuned fields are not set by hand; the others are.
    with pytest.raises(ParameterError, match='tuning.mode'):
        sim.submit({'absorber.arm_length': 2.5})
    with pytest.raises(ParameterError, match='absorber.damping'):
        sim.submit({'absorber.damping': 50.0})
    sim.submit({'absorber.arm_mass': 250.0})


def test_retune_target_is_interpolated_between_grid_lengths():
    def curved(crane, mode, cable_length):
        return crane.with_absorber(arm_length=2.1 + 0.002 * cable_length ** 2)
    sim = LiveSim({'tuning.mode': 'den_hartog', 'tuning.length_step': 0.5,
                   'hoist.min_length': 5.0, 'payload.cable_length': 20.2,
                   'hoist.target_length': 20.2}, retune=curved)
    low, high = 2.1 + 0.002 * 20.0 ** 2, 2.1 + 0.002 * 20.5 ** 2
    assert sim.absorber_state['arm_length'] == pytest.approx(low + 0.4 * (high - low))


def test_den_hartog_follows_the_hoist_to_the_tuning_of_the_new_length():
    sim = LiveSim({'tuning.mode': 'den_hartog', 'tuning.mass_speed': 1.0,
                   'hoist.max_speed': 2.0, 'hoist.max_acceleration': 1.0})
    sim.submit({'hoist.target_length': 30.0})
    sim.run(int(12.0 / sim.step))
    crane = live_settings.build_crane(sim.settings)[0]
    expected = tuning.retune(crane, 'den_hartog', 30.0).absorber
    assert sim.hoist.length == 30.0
    assert sim.absorber_state['arm_length'] == pytest.approx(expected.arm_length)
    assert sim.absorber_state['damping'] == pytest.approx(expected.damping)


def test_den_hartog_mode_uses_the_tuning_module():
    sim = LiveSim({'tuning.mode': 'den_hartog', 'tuning.mass_speed': 10.0})
    crane = live_settings.build_crane(sim.settings)[0]
    expected = tuning.retune(crane, 'den_hartog', 20.0).absorber
    assert sim.absorber_state['arm_length'] == pytest.approx(expected.arm_length)
    assert sim.absorber_state['damping'] == pytest.approx(expected.damping)
    diag = values(sim, 'tuning')
    assert diag['mode'] == 'den_hartog'


def test_retune_failure_holds_the_absorber_and_warns():
    def failing(crane, mode, cable_length):
        if cable_length > 21.0:
            raise tuning.TuningError('payload.cable_length', cable_length, 'no root here')
        return crane
    sim = LiveSim({'tuning.mode': 'den_hartog', 'hoist.max_speed': 2.0}, retune=failing)
    before = sim.absorber_state
    sim.submit({'hoist.target_length': 25.0})
    sim.run(3000)
    assert sim.absorber_state == before
    assert sim.retune_failures >= 1
    assert levels(sim)['tuning'] == WARN
    assert any('no root here' in message for _, message in sim.events)


def test_commands_are_checked_against_the_queued_settings():
    sim = LiveSim({'tuning.mode': 'den_hartog'}, retune=FakeRetune())
    sim.submit({'tuning.mode': 'manual'})
    sim.submit({'absorber.arm_length': 3.1})         # valid once the mode change applies
    sim.submit({'absorber.side_arm_length': 2.8})    # valid with the queued arm length
    with pytest.raises(ParameterError, match='side_arm_length'):
        sim.submit({'absorber.arm_length': 2.5})     # not with the queued side arm length
    assert sim.settings['tuning.mode'] == 'den_hartog'
    sim.run(1)
    assert sim.settings['tuning.mode'] == 'manual'
    assert sim.settings['absorber.arm_length'] == 3.1


def test_mode_that_cannot_tune_is_rejected_with_the_reason():
    def failing(crane, mode, cable_length):
        raise tuning.TuningError('payload.cable_length', cable_length, 'needs l >= 30 m')
    sim = LiveSim(retune=failing)
    with pytest.raises(ParameterError, match='needs l >= 30 m'):
        sim.submit({'tuning.mode': 'den_hartog'})
    assert sim.settings['tuning.mode'] == 'manual'


# --- divergence and diagnostics ----------------------------------------------------------------

def test_divergence_resets_to_a_safe_state_and_reports_error():
    clock = [0.0]
    sim = LiveSim(clock=lambda: clock[0])
    sim.submit({'hoist.target_length': 25.0})
    sim.run(200)
    sim.submit_input('external_force', (9e5, 0.0, 0.0))
    sim.run(2000)
    assert sim.divergences == 1
    assert sim.state == (0.0, 0.0, 0.0, 0.0) or max(map(abs, sim.state)) < 0.05
    assert sim.inputs['external_force'] == (0.0, 0.0)
    assert not sim.hoist.moving
    assert sim.changed_by_sim['hoist.target_length'] == sim.hoist.length
    assert levels(sim)['numerics'] == ERROR
    assert any(level == ERROR for level, _ in sim.events)
    assert 'diverged' in values(sim, 'numerics')['last_divergence'] or \
        sim.last_divergence
    clock[0] = sim.DIVERGENCE_HOLD + 1.0
    assert levels(sim)['numerics'] == OK
    sim.run(100)
    assert all(math.isfinite(v) for v in sim.state)


def test_diagnostics_report_rejections_and_limits():
    sim = LiveSim({'limits.payload_amplitude': 0.001, 'payload.initial_angle': 0.01})
    sim.run(100)
    assert levels(sim)['amplitude'] == WARN
    sim.note_rejection('hoist_length', 'hoist.target_length = 900.0 is not allowed')
    first = levels(sim)
    assert first['inputs'] == WARN
    assert values(sim, 'inputs')['rejected.hoist_length'] == '1'
    assert levels(sim)['inputs'] == OK          # nothing new since the last report
    line = sim.status_line(1.0)
    assert 'payload swing' in line and 'cable  20.00 m' in line


def test_geometry_points():
    sim = LiveSim({'payload.initial_angle': 0.1})
    g = sim.geometry()
    assert g.hub == pytest.approx((20 * math.sin(0.1), -20 * math.cos(0.1)))
    assert len(g.absorber_masses) == 3
    lengths = sorted(math.dist(g.hub, m) for m in g.absorber_masses)
    assert lengths == pytest.approx([2.0, 2.0, 2.787])
    cable = LiveSim({'absorber.kind': 'cable', 'payload.cable_length': 15.0,
                     'hoist.target_length': 15.0})
    g = cable.geometry()
    assert g.payload == pytest.approx((0.0, -20.0))
    assert cable.telemetry().payload_position == pytest.approx((0.0, -20.0))


def test_run_budget_and_speed_independent_of_wall_time():
    ticks = iter(range(1000))
    sim = LiveSim()
    done = sim.run_budget(5, timer=lambda: next(ticks), chunk=10)
    assert done == 50                  # the deadline is checked after each chunk


def test_core_imports_no_ros():
    code = ('import sys, crane_absorber.live.engine; '
            'bad = [m for m in ("rclpy", "matplotlib") if m in sys.modules]; '
            'sys.exit(1 if bad else 0)')
    assert subprocess.run([sys.executable, '-c', code]).returncode == 0


@pytest.mark.parametrize('step', [0.001, 0.005, 0.01, 0.02, 0.05])
@pytest.mark.parametrize('a_max, v_max', [(0.2, 0.3), (1.0, 2.0), (0.05, 0.1)])
@pytest.mark.parametrize('target', [15.3, 25.7, 20.001])
def test_hoist_arrives_and_stops_for_every_allowed_step(step, a_max, v_max, target):
    # Regression: with a 1e-6 m snap only, steps >= 0.01 s left the controller in a limit
    # cycle micrometres short of the target, so `moving` never became False.
    hoist = HoistController(20.0, v_max, a_max)
    hoist.target = target
    top_speed = 0.0
    for _ in range(int(60.0 / step) + 10):
        if not hoist.moving:
            break
        hoist.plan(step)
        hoist.advance(step)
        top_speed = max(top_speed, abs(hoist.speed))
    assert not hoist.moving
    assert hoist.length == target and hoist.speed == 0.0
    assert top_speed <= v_max + 1e-12
