"""Tests of crane_absorber.tuning.retuning: retune to a cable length, schedules, errors."""

import math

from crane_absorber import model
from crane_absorber import tuning
from crane_absorber.tuning import hinf
from crane_absorber.tuning import retuning

import numpy as np
import pytest

from tuning_oracles import omega_of, tri_pendulum


def test_retune_den_hartog_round_trip():
    crane = tri_pendulum()
    at_20 = tuning.retune(crane, 'den_hartog')
    at_35 = tuning.retune(at_20, 'den_hartog', 35.0)
    back = tuning.retune(at_35, 'den_hartog', 20.0)
    assert back.payload == at_20.payload
    assert back.absorber.arm_length == pytest.approx(at_20.absorber.arm_length, rel=1e-12)
    assert back.absorber.damping == pytest.approx(at_20.absorber.damping, rel=1e-12)
    assert tuning.retune(at_20, 'den_hartog') == at_20   # idempotent
    # Only h1, c2 and the cable length change.
    assert at_35.absorber.side_arm_length == crane.absorber.side_arm_length
    assert at_35.absorber.arm_mass == crane.absorber.arm_mass
    assert at_35.payload.mass == crane.payload.mass
    assert at_35.payload.cable_length == 35.0
    assert at_35.absorber.damping_mode == crane.absorber.damping_mode
    # Same as the tuning function at that length, and the rule holds there.
    direct = tuning.den_hartog_tuning(crane.with_payload(cable_length=35.0)).crane
    assert at_35 == direct
    _, b, eps = tuning.coupling(at_35)
    assert b + eps == pytest.approx(1.0, rel=1e-12)


def test_retune_modes_for_the_absorber_below():
    crane = model.Crane(model.Payload(950.0, 20.0, 1000.0),
                        model.HangingAbsorber(50.0, 12.0, 30.0))
    mu = 50.0 / 1000.0
    for length in (8.0, 20.0, 45.0):
        corrected = tuning.retune(crane, 'den_hartog', length)
        assert corrected.absorber.length == pytest.approx(length / (1 - mu), rel=1e-12)
        paper = tuning.retune(crane, 'paper_den_hartog', length)
        assert paper.absorber.length == pytest.approx(length * (1 + mu) ** 2, rel=1e-12)
        assert paper.absorber.damping == crane.absorber.damping


def test_retune_paper_keeps_damping_and_solves_eq27():
    crane = tri_pendulum()
    tuned = tuning.retune(crane, 'paper_den_hartog', 30.0)
    assert tuned.absorber.damping == crane.absorber.damping
    groups = tuned.groups()
    assert groups['gamma'] == pytest.approx(tuning.gamma_roots('paper', groups['mu'],
                                                               groups['eta'])[0], rel=1e-12)


def test_retune_optimal_is_the_hinf_optimum_and_cached():
    crane = tuning.corrected_den_hartog(0.05, 12.0).crane
    first = tuning.retune(crane, 'optimal')
    assert tuning.retune(crane, 'optimal') is first
    best = tuning.hinf_optimum(crane)
    assert first == best.crane


@pytest.mark.slow
def test_live_engine_retunes_optimal_warm_while_hoisting(monkeypatch):
    # The live engine in 'optimal' mode: one global search at the first grid length, then
    # local ones seeded from the neighbour; each grid value is the global optimum there.
    from crane_absorber.live.engine import LiveSim
    calls = []
    search = hinf.hinf_search

    def recording(crane, band, start):
        calls.append(start is not None)
        depth = len(calls)
        out = search(crane, band, start)
        del calls[depth:]                  # a fallback's own global search is not a call
        calls[depth - 1] = (crane, out[0], out[2])
        return out

    monkeypatch.setattr(hinf, 'hinf_search', recording)
    retuning.cached_optimum.cache_clear()       # every retune below searches
    sim = LiveSim({'tuning.mode': 'optimal', 'hoist.target_length': 21.6,
                   'hoist.max_speed': 2.0, 'hoist.max_acceleration': 2.0})
    sim.run(500)
    assert sim.hoist.length == pytest.approx(21.6, abs=1e-6)
    assert sim.retunes == len(calls) == 5            # grid lengths 20, 20.5, ..., 22 m
    assert [kind for _, _, kind in calls] == ['global'] + ['local'] * 4
    for crane, tuned, _ in calls[1:]:
        cold = tuning.hinf_optimum(crane)
        assert tuning.evaluate(tuned).performance.payload_peak == pytest.approx(
            cold.performance.payload_peak, rel=1e-4)
        assert tuned.absorber.arm_length == pytest.approx(cold.value, rel=1e-4)


def test_descent_retunes_optimal_as_the_live_engine_step_by_step():
    # descent's retuner seeds the local search from the same neighbours as the live engine,
    # so the two runs stay identical in 'optimal' mode too.
    from crane_absorber.studies import descent
    from crane_absorber.live import settings as live_settings
    from crane_absorber.live.engine import LiveSim
    settings = {'absorber.kind': 'tri_pendulum', 'payload.mass': 850.0,
                'payload.cable_length': 20.0, 'payload.damping': 14000.0,
                'absorber.arm_mass': 50.0, 'absorber.arm_length': 2.8,
                'absorber.side_arm_length': 2.0, 'absorber.damping': 30.0,
                'absorber.damping_mode': 'relative', 'force.amplitude': 20.0,
                'force.frequency': 0.6, 'hoist.target_length': 22.0, 'hoist.max_speed': 1.0,
                'payload.initial_angle': 0.02, 'tuning.mass_speed': 1.0,
                'tuning.mode': 'optimal'}
    steps = 1000
    sim = LiveSim(settings)
    live = []
    for _ in range(steps):
        sim.run(1)
        live.append(sim.state[:2] + (sim.absorber_state['arm_length'],
                                     sim.absorber_state['damping']))
    live = np.array(live)
    crane, force = live_settings.build_crane(live_settings.complete_settings(settings))
    result = descent.descent(crane, force, 20.0, 22.0, mode='optimal', forcing='fixed',
                             speed=1.0, mass_speed=1.0, start='rest', initial_angle=0.02,
                             record_every=1, hold_after=steps * 0.005, reference=False)
    np.testing.assert_allclose(result.payload[2][1:steps + 1], live[:, 0], atol=1e-9)
    np.testing.assert_allclose(result.absorber[2][1:steps + 1], live[:, 1], atol=1e-9)
    # The masses follow the target closely (1 m/s): the tuned values themselves agree.
    np.testing.assert_allclose(result.geometry[1:steps + 1], live[:, 2], rtol=0, atol=1e-13)
    np.testing.assert_allclose(result.damping[1:steps + 1], live[:, 3], rtol=1e-13)
    assert result.retunes == sim.retunes >= 4
    assert result.geometry[steps] != result.geometry[1]


def test_schedule_follows_retune_and_marks_infeasible_lengths():
    crane = tri_pendulum()
    lengths = [3.0, 10.0, 20.0, 40.0]     # eta = 1.5 and 5 are below the corrected limit 5.38
    table = tuning.schedule(crane, 'den_hartog', lengths)
    assert list(table.feasible) == [False, False, True, True]
    assert math.isnan(table.value[0]) and table.cranes[0] is None
    for i in (2, 3):
        tuned = tuning.retune(crane, 'den_hartog', lengths[i])
        assert table.cranes[i] == tuned
        assert table.value[i] == tuned.absorber.arm_length
        assert table.damping[i] == tuned.absorber.damping
        assert table.eta[i] == pytest.approx(lengths[i] / 2.0)
        perf = tuning.performance(tuned)
        assert table.payload_peak[i] == perf.payload_peak
        assert table.absorber_peak[i] == perf.absorber_peak
    # Longer cable: eta grows, gamma falls (paper Fig 10).
    assert table.group[3] < table.group[2]
    with pytest.raises(ValueError):
        table.value[2] = 0.0


def test_errors_name_the_value():
    case1, _ = model.case1_from_groups(0.9, 2.0)
    with pytest.raises(tuning.TuningError) as info:
        tuning.retune(case1, 'den_hartog')
    assert info.value.name == 'absorber.kind' and info.value.value == 'cable'
    with pytest.raises(tuning.TuningError):
        tuning.hinf_optimum(case1)
    with pytest.raises(tuning.TuningError) as info:
        tuning.retune(tri_pendulum(), 'den_hartog', 5.0)
    assert info.value.name == 'payload.cable_length' and info.value.value == 5.0
    assert '5.0' in str(info.value)
    assert isinstance(info.value, model.ModelError)
    with pytest.raises(model.ParameterError):
        tuning.retune(tri_pendulum(), 'fastest')
    with pytest.raises(model.ParameterError):
        tuning.retune(tri_pendulum(), 'den_hartog', -3.0)
    with pytest.raises(model.ParameterError):
        tuning.performance(tri_pendulum(), band=(2.0, 1.0))
    with pytest.raises(model.ParameterError):
        tuning.numerical_optimum(tri_pendulum(), 0.0)
    with pytest.raises(model.ParameterError):
        tuning.den_hartog_tuning(tri_pendulum(), 'wrong')
    crane = tuning.corrected_den_hartog(0.05, 10.0).crane
    omega = omega_of(crane)
    with pytest.raises(tuning.TuningError) as info:
        tuning.critical_damping(crane, (1.1 * omega, 1.4 * omega))
    assert info.value.name == 'band'
