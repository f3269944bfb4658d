"""Tests of crane_absorber.tuning.numerical: least payload amplitude at one frequency."""

import math

from crane_absorber import model
from crane_absorber import tuning

import pytest

from tuning_oracles import amplitude, omega_of


@pytest.mark.parametrize('d1', [0.0, 0.05])
@pytest.mark.parametrize('n', [0.95, 1.0, 1.05])
def test_numerical_optimum_is_the_antiresonance_for_light_damping(n, d1):
    # Eq 24: the payload stands still where b = n^2 (d2 = 0). Case III: b(gamma) = n^2 on the
    # compact branch; Case II: eta = n^2, L2 = l / n^2. (d1 = 0 and n = 1: the payload alone
    # would be on its undamped resonance, where the weakly coupled designs blow up.)
    crane, _ = model.case3_from_groups(0.05, 1.3, 10.0, d1=d1, d2=1e-7)
    result = tuning.numerical_optimum(crane, n * omega_of(crane))
    assert result.groups['b'] == pytest.approx(n ** 2, rel=1e-6)
    assert result.crane.absorber.side_arm_length == crane.absorber.side_arm_length
    assert result.groups['gamma'] < 1 + math.sqrt(3)
    crane2, _ = model.case2_from_groups(0.05, 0.5, d1=d1, d2=1e-7)
    result2 = tuning.numerical_optimum(crane2, n * omega_of(crane2))
    assert result2.value == pytest.approx(crane2.payload.cable_length / n ** 2, rel=1e-6)


def test_numerical_optimum_is_a_minimum_at_its_frequency():
    crane, _ = model.case3_from_groups(0.05, 1.3, 10.0, d1=0.05, d2=0.04)
    for hold in tuning.HOLDS:
        result = tuning.numerical_optimum(crane, omega_of(crane), hold=hold)
        omega = omega_of(crane)
        here = amplitude(result.crane)(omega)[0] * result.performance.force
        assert result.objective == pytest.approx(here, rel=1e-9)
        for step in (-1e-3, 1e-3):
            moved = result.crane.with_absorber(arm_length=result.value * (1 + step))
            if hold == 'd2':
                assert result.groups['d2'] == pytest.approx(0.04, rel=1e-9)
            assert amplitude(moved)(omega)[0] * result.performance.force >= here
