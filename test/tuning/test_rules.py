"""
Tests of crane_absorber.tuning.rules: the paper's Eq 27, the corrected rule, critical damping.

Oracles: the linear model's matrices, the classical tuned-mass-damper equations, Den Hartog's
fixed points on the sampled FRF, and the paper's numbers for its own rule (Eq 27) and its
numerical tuning (Fig 11).
"""

import math

from crane_absorber import linear
from crane_absorber import model
from crane_absorber import tuning
from crane_absorber.tuning import rules

import numpy as np
import pytest

from tuning_oracles import (
    fixed_points, GROUP_SETS, omega_of, sampled_maxima, tri_pendulum, tuned_mass_damper)


@pytest.mark.parametrize('mu, eta', GROUP_SETS)
def test_corrected_rule_is_b_equals_one_minus_eps_on_the_linear_model(mu, eta):
    # From the linear model's matrices: a = M12/M11, b = M12/M22 = K22/(M22 Omega^2),
    # eps = a b; the corrected rule must give b = 1 - eps for both roots.
    for gamma in tuning.gamma_roots('corrected', mu, eta):
        crane, _ = model.case3_from_groups(mu, gamma, eta)
        lm = linear.linearize_crane(crane)
        m, k = lm.mass, lm.stiffness
        b = m[0, 1] / m[1, 1]
        eps = m[0, 1] ** 2 / (m[0, 0] * m[1, 1])
        assert k[1, 1] / m[1, 1] / omega_of(crane) ** 2 == pytest.approx(b, rel=1e-9)
        assert b + eps == pytest.approx(1.0, rel=1e-12)
        assert tuning.coupling(crane)[2] == pytest.approx(eps, rel=1e-12)


@pytest.mark.parametrize('mu', [0.01, 0.05, 0.2])
def test_corrected_eta_limit(mu):
    limit = tuning.corrected_eta_limit(mu)
    assert limit == pytest.approx(2 * (1 + math.sqrt(3 * (1 - mu))))
    assert tuning.gamma_roots('corrected', mu, limit * (1 - 1e-9)) == ()
    assert len(tuning.gamma_roots('corrected', mu, limit * (1 + 1e-9))) == 2
    with pytest.raises(tuning.TuningError) as info:
        tuning.corrected_den_hartog(mu, 0.99 * limit)
    assert info.value.name == 'eta'
    assert isinstance(info.value, model.ModelError)


def test_effective_mass_ratio_of_the_papers_design_point():
    # Physics notes: eps = mu (gamma - 1)^2 / (gamma^2 + 2) is about 0.002 for mu = 0.05,
    # eta = 10: 25 times smaller than the mu that the paper's Eq 27 uses.
    result = tuning.corrected_den_hartog(0.05, 10.0)
    gamma = result.groups['gamma']
    assert result.effective_mass_ratio == pytest.approx(0.05 * (gamma - 1) ** 2
                                                        / (gamma ** 2 + 2), rel=1e-12)
    assert result.effective_mass_ratio == pytest.approx(0.002, abs=1e-4)
    lm = linear.linearize_crane(result.crane)
    assert (lm.mass[0, 1] ** 2 / (lm.mass[0, 0] * lm.mass[1, 1])
            == pytest.approx(result.effective_mass_ratio, rel=1e-12))


def test_the_papers_numbers_for_its_own_rule_and_its_numerical_tuning():
    # Fig 11 (mu = 0.05, eta = 10): "Den Hartog" 1.3456 is Eq 27; "numerical" 1.3944 is the
    # payload's antiresonance on omega = Omega1: b = 1, gamma = 5 - sqrt 13, for light d2.
    paper = tuning.paper_den_hartog(0.05, 10.0)
    assert round(paper.roots[0], 4) == 1.3456
    assert paper.groups['gamma'] == paper.roots[0]
    crane, _ = model.case3_from_groups(0.05, 1.3, 10.0, d1=0.05, d2=1e-6)
    numerical = tuning.numerical_optimum(crane, omega_of(crane))
    gamma = numerical.groups['gamma']
    assert gamma == pytest.approx(5 - math.sqrt(13), rel=1e-6)
    assert round(gamma, 4) == 1.3944
    corrected = tuning.corrected_den_hartog(0.05, 10.0)
    # The corrected rule lands next to the numerical optimum, the paper's rule does not.
    assert abs(corrected.groups['gamma'] - gamma) < 0.05 * abs(paper.groups['gamma'] - gamma)


@pytest.mark.parametrize('mu, eta', GROUP_SETS)
def test_paper_rule_is_the_raw_mu_frequency_ratio(mu, eta):
    result = tuning.paper_den_hartog(mu, eta, d2=0.03)
    assert result.groups['b'] == pytest.approx(1 / (1 + mu) ** 2, rel=1e-9)
    assert result.groups['d2'] == pytest.approx(0.03, rel=1e-12)
    assert len(result.roots) == 2
    with pytest.raises(tuning.TuningError):
        tuning.paper_den_hartog(mu, 0.99 * tuning.eta_limit(mu))


@pytest.mark.parametrize('case, mu, geometry, eta, d1, d2', [
    (3, 0.05, 1.3934, 10.0, 0.05, 0.054), (3, 0.2, 2.0, 7.0, 0.0, 0.2),
    (2, 0.05, None, 0.95, 0.05, 0.1), (2, 0.3, None, 1.6, 0.1, 0.02)])
def test_linear_model_is_exactly_a_tuned_mass_damper(case, mu, geometry, eta, d1, d2):
    if case == 3:
        crane, force = model.case3_from_groups(mu, geometry, eta, d1=d1, d2=d2)
    else:
        crane, force = model.case2_from_groups(mu, eta, d1=d1, d2=d2)
    a, b, eps = tuning.coupling(crane)
    if case == 2:
        assert eps == pytest.approx(mu, rel=1e-12)
        assert b == pytest.approx(eta, rel=1e-12)
    lm = linear.linearize_crane(crane, force)
    omega = omega_of(crane)
    scale = crane.reduce().hub_mass * crane.payload.cable_length * omega ** 2
    for n in (0.7, 0.95, 1.0, 1.02, 1.3):
        x1, th2 = tuned_mass_damper(eps, b, d1, d2, n)
        frf = lm.frf(n * omega)[0] * scale
        np.testing.assert_allclose(frf, [x1, th2], rtol=1e-6)


@pytest.mark.parametrize('mu, eta', GROUP_SETS)
def test_corrected_rule_has_equal_fixed_points_and_equal_peaks(mu, eta):
    # Undamped primary (d1 = 0), Den Hartog's setting. The frequency rule makes the two fixed
    # points (where every d2 curve passes) equally high; the damping rule puts both peaks on
    # them. The paper's rule (wrong mass ratio) leaves the fixed points unequal.
    corrected = tuning.corrected_den_hartog(mu, eta, d1=0.0)
    heights = fixed_points(corrected.crane)
    assert len(heights) == 2
    assert heights[0] == pytest.approx(heights[1], rel=1e-6)
    peaks = sampled_maxima(corrected.crane, 0.8, 1.2)
    assert len(peaks) == 2
    assert peaks[0][1] == pytest.approx(peaks[1][1], rel=1e-3)
    # No curve can go below the fixed points: the peak equals their height (to 0.1 %).
    assert max(p[1] for p in peaks) >= heights[0] * (1 - 1e-9)
    assert max(p[1] for p in peaks) == pytest.approx(heights[0], rel=1e-3)
    # The exact peak finder agrees with the sampled FRF.
    peak = corrected.performance.payload_peak / corrected.performance.force
    assert peak == pytest.approx(max(p[1] for p in peaks), rel=1e-8)

    paper = tuning.paper_den_hartog(mu, eta, d1=0.0, d2=corrected.groups['d2'])
    low, high = fixed_points(paper.crane)
    assert abs(low - high) > 0.05 * max(low, high)


def test_den_hartog_damping_formula():
    # d2 = sqrt(3 eps (1 - eps) / 2), from (c/c_c)^2 = 3 mu_e / (8 (1 + mu_e)^3),
    # mu_e = eps / (1 - eps), c_c = 2 m_absorber omega_n, omega_n^2 = 1 / (1 - eps).
    for eps in (1e-3, 0.002, 0.05, 0.2):
        mu_e = eps / (1 - eps)
        zeta = math.sqrt(3 * mu_e / (8 * (1 + mu_e) ** 3))
        assert tuning.den_hartog_d2(eps) == pytest.approx(2 * zeta / math.sqrt(1 - eps))
    result = tuning.corrected_den_hartog(0.05, 10.0)
    assert result.groups['d2'] == pytest.approx(tuning.den_hartog_d2(
        result.effective_mass_ratio), rel=1e-12)
    assert result.damping == pytest.approx(result.groups['d2'] * omega_of(result.crane)
                                           * result.crane.reduce().inertia, rel=1e-12)


def test_critical_damping_separates_two_peaks_from_one():
    result = tuning.critical_damping(tuning.corrected_den_hartog(0.05, 10.0).crane)
    crane = result.crane
    below = crane.with_absorber(damping=0.95 * result.damping)
    above = crane.with_absorber(damping=1.05 * result.damping)
    assert len(sampled_maxima(below)) == 2
    assert len(sampled_maxima(above)) == 1
    assert result.performance.payload_maxima <= 1


def test_critical_damping_falls_as_eta_grows():
    # Paper, Fig 12: "as eta increases, the critical damping value becomes smaller".
    values = [tuning.critical_damping(tuning.corrected_den_hartog(0.05, eta).crane)
              .groups['d2'] for eta in (10.0, 15.0, 20.0)]
    assert values[0] > values[1] > values[2]


def test_replace_groups_keeps_the_physical_scale():
    crane = tri_pendulum(mode='relative')
    changed = tuning.replace_groups(crane, gamma=1.25, d2=0.07)
    groups, before = changed.groups(), crane.groups()
    assert groups['gamma'] == pytest.approx(1.25) and groups['d2'] == pytest.approx(0.07)
    for name in ('mu', 'eta', 'd1'):
        assert groups[name] == pytest.approx(before[name], rel=1e-12)
    assert changed.payload.cable_length == crane.payload.cable_length
    assert changed.reduce().hub_mass == pytest.approx(crane.reduce().hub_mass)
    assert changed.absorber.damping_mode == 'relative'
    with pytest.raises(model.ParameterError):
        tuning.replace_groups(crane, zeta=0.1)


def test_quadratic_roots_and_the_corrected_gamma():
    assert rules.quadratic_roots(1.0, -3.0, 2.0) == (1.0, 2.0)
    assert rules.quadratic_roots(1.0, 0.0, 1.0) == ()
    # Stable for a tiny root next to a large one.
    small, large = rules.quadratic_roots(1.0, -1e8, 1.0)
    assert small == pytest.approx(1e-8, rel=1e-12) and large == pytest.approx(1e8)
    assert rules.corrected_gamma(0.05, 10.0) == tuning.gamma_roots('corrected', 0.05, 10.0)[0]
    assert rules.corrected_gamma(0.05, 4.0) == 1 + math.sqrt(3)
    assert rules.rule_eta_limit('paper', 0.05) == tuning.eta_limit(0.05)
    assert rules.rule_eta_limit('corrected', 0.05) == tuning.corrected_eta_limit(0.05)


def test_rule_geometry_and_the_optimisers_start():
    crane = tri_pendulum()
    value, roots, damping = rules.rule_geometry(crane, 'corrected')
    tuned = tuning.den_hartog_tuning(crane, 'corrected')
    assert (value, damping) == (tuned.value, tuned.damping) and roots == tuned.roots
    assert rules.den_hartog_start(crane) == (value, damping)
    value, roots, damping = rules.rule_geometry(crane, 'paper')
    assert damping is None and value == tuning.den_hartog_tuning(crane, 'paper').value
    # Below the corrected eta_lim: the start is the end of the arm's branch.
    short = crane.with_payload(cable_length=8.0)
    with pytest.raises(tuning.TuningError):
        rules.rule_geometry(short, 'corrected')
    value, damping = rules.den_hartog_start(short)
    assert value == pytest.approx(2.0 * (1 + math.sqrt(3)), rel=1e-6) and damping > 0
