"""
Tests of crane_absorber.tuning and the tune command.

Oracles: the linear model's matrices and its FRF sampled densely (independent of the exact
polynomial peak finder in tuning), the classical tuned-mass-damper equations, Den Hartog's
fixed points, the damped single pendulum's closed-form peak, and the paper's numbers for its
own rule (Eq 27) and its numerical tuning (Fig 11).
"""

import io
import json
import math

import numpy as np
import pytest
import scipy.optimize

from crane_absorber import linear
from crane_absorber import model
from crane_absorber import tuning
from crane_absorber.tools import tune

GROUP_SETS = [(0.05, 10.0), (0.05, 20.0), (0.1, 8.0), (0.2, 15.0)]


def _omega(crane):
    return crane.groups()['omega']


def _amplitude(crane, which='payload'):
    lm = linear.linearize_crane(crane)
    frf = lm.payload_frf if which == 'payload' else lm.absorber_frf
    return lambda w: np.abs(frf(w))


def _sampled_maxima(crane, n_low=0.5, n_high=1.5, which='payload', points=20001):
    """Interior local maxima (omega, |H|) of the sampled FRF, each refined by a 1-D search."""
    amp = _amplitude(crane, which)
    omega = _omega(crane)
    w = np.linspace(n_low, n_high, points) * omega
    a = amp(w)
    out = []
    for i in np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1:
        found = scipy.optimize.minimize_scalar(lambda x: -amp(x)[0], bounds=(w[i - 1], w[i + 1]),
                                               method='bounded', options={'xatol': 1e-12})
        out.append((found.x, -found.fun))
    return out


def _fixed_points(crane, factors=(0.5, 2.0)):
    """Heights of the payload FRF where curves for two absorber dampings cross (Den Hartog)."""
    omega = _omega(crane)
    cranes = [crane.with_absorber(damping=f * crane.absorber.damping) for f in factors]
    amps = [_amplitude(c) for c in cranes]

    def diff(w):
        return amps[0](w) - amps[1](w)

    w = np.linspace(0.8, 1.2, 4001) * omega
    d = diff(w)
    heights = []
    for i in np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:])):
        root = scipy.optimize.brentq(lambda x: diff(x)[0], w[i], w[i + 1], xtol=1e-14)
        heights.append(amps[0](root)[0])
    return heights


# --------------------------------------------------------------------------------------------
# The rules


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
        assert k[1, 1] / m[1, 1] / _omega(crane) ** 2 == pytest.approx(b, rel=1e-9)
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
    numerical = tuning.numerical_optimum(crane, _omega(crane))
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


# --------------------------------------------------------------------------------------------
# Case II and III are classical tuned mass dampers


def _tmd(eps, b, d1, d2, n):
    """
    Classical TMD, per unit force: primary mass 1 - eps, stiffness 1, dashpot d1;
    absorber mass eps at absolute u, spring eps b and dashpot eps d2 on z = u - x1."""
    iw = 1j * n
    k2, c2 = eps * b, eps * d2
    matrix = np.array([[(1 - eps) * -n ** 2 + iw * (d1 + c2) + 1 + k2, -(iw * c2 + k2)],
                       [-(iw * c2 + k2), eps * -n ** 2 + iw * c2 + k2]])
    x1, u = np.linalg.solve(matrix, [1.0, 0.0])
    return x1, b * (u - x1)     # payload angle, absorber angle th2 = b z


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
    omega = _omega(crane)
    scale = crane.reduce().hub_mass * crane.payload.cable_length * omega ** 2
    for n in (0.7, 0.95, 1.0, 1.02, 1.3):
        x1, th2 = _tmd(eps, b, d1, d2, n)
        frf = lm.frf(n * omega)[0] * scale
        np.testing.assert_allclose(frf, [x1, th2], rtol=1e-6)


# --------------------------------------------------------------------------------------------
# Den Hartog's properties on the linear FRF


@pytest.mark.parametrize('mu, eta', GROUP_SETS)
def test_corrected_rule_has_equal_fixed_points_and_equal_peaks(mu, eta):
    # Undamped primary (d1 = 0), Den Hartog's setting. The frequency rule makes the two fixed
    # points (where every d2 curve passes) equally high; the damping rule puts both peaks on
    # them. The paper's rule (wrong mass ratio) leaves the fixed points unequal.
    corrected = tuning.corrected_den_hartog(mu, eta, d1=0.0)
    heights = _fixed_points(corrected.crane)
    assert len(heights) == 2
    assert heights[0] == pytest.approx(heights[1], rel=1e-6)
    peaks = _sampled_maxima(corrected.crane, 0.8, 1.2)
    assert len(peaks) == 2
    assert peaks[0][1] == pytest.approx(peaks[1][1], rel=1e-3)
    # No curve can go below the fixed points: the peak equals their height (to 0.1 %).
    assert max(p[1] for p in peaks) >= heights[0] * (1 - 1e-9)
    assert max(p[1] for p in peaks) == pytest.approx(heights[0], rel=1e-3)
    # The exact peak finder agrees with the sampled FRF.
    peak = corrected.performance.payload_peak / corrected.performance.force
    assert peak == pytest.approx(max(p[1] for p in peaks), rel=1e-8)

    paper = tuning.paper_den_hartog(mu, eta, d1=0.0, d2=corrected.groups['d2'])
    low, high = _fixed_points(paper.crane)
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
    assert result.damping == pytest.approx(result.groups['d2'] * _omega(result.crane)
                                           * result.crane.reduce().inertia, rel=1e-12)


def test_baseline_peak_is_the_damped_pendulum_peak():
    # Payload alone: |H| = 1 / (m l |Omega^2 - omega^2 + i omega c|), c = c1 / (m l^2);
    # its maximum is 1 / (m l c sqrt(Omega^2 - c^2 / 4)).
    result = tuning.corrected_den_hartog(0.05, 10.0)
    crane, perf = result.crane, result.performance
    m, l = crane.payload.mass, crane.payload.cable_length
    c = crane.payload.damping / (m * l ** 2)
    omega = _omega(crane)
    expected = perf.force / (m * l * c * math.sqrt(omega ** 2 - c ** 2 / 4))
    assert perf.baseline_peak == pytest.approx(expected, rel=1e-9)
    assert perf.reduction == pytest.approx(perf.baseline_peak / perf.payload_peak)


def test_performance_reports_the_absorber_stroke():
    result = tuning.corrected_den_hartog(0.05, 10.0)
    perf = result.performance
    absorber = _sampled_maxima(result.crane, which='absorber')
    assert perf.absorber_peak / perf.force == pytest.approx(max(a for _, a in absorber),
                                                            rel=1e-8)
    assert perf.stroke_ratio == pytest.approx(perf.absorber_peak / perf.payload_peak)
    # The absorber swings an order of magnitude more than the payload (physics notes).
    assert perf.stroke_ratio > 5
    assert perf.relative_peak > 0.9 * perf.absorber_peak
    assert perf.force == pytest.approx(tuning.DESIGN_FORCE_FRACTION * 1000.0 * model.GRAVITY)
    scaled = tuning.performance(result.crane, force=2 * perf.force)
    assert scaled.payload_peak == pytest.approx(2 * perf.payload_peak, rel=1e-12)
    assert scaled.stroke_ratio == pytest.approx(perf.stroke_ratio, rel=1e-12)


# --------------------------------------------------------------------------------------------
# Numerical optima


@pytest.mark.parametrize('d1', [0.0, 0.05])
@pytest.mark.parametrize('n', [0.95, 1.0, 1.05])
def test_numerical_optimum_is_the_antiresonance_for_light_damping(n, d1):
    # Eq 24: the payload stands still where b = n^2 (d2 = 0). Case III: b(gamma) = n^2 on the
    # compact branch; Case II: eta = n^2, L2 = l / n^2. (d1 = 0 and n = 1: the payload alone
    # would be on its undamped resonance, where the weakly coupled designs blow up.)
    crane, _ = model.case3_from_groups(0.05, 1.3, 10.0, d1=d1, d2=1e-7)
    result = tuning.numerical_optimum(crane, n * _omega(crane))
    assert result.groups['b'] == pytest.approx(n ** 2, rel=1e-6)
    assert result.crane.absorber.side_arm_length == crane.absorber.side_arm_length
    assert result.groups['gamma'] < 1 + math.sqrt(3)
    crane2, _ = model.case2_from_groups(0.05, 0.5, d1=d1, d2=1e-7)
    result2 = tuning.numerical_optimum(crane2, n * _omega(crane2))
    assert result2.value == pytest.approx(crane2.payload.cable_length / n ** 2, rel=1e-6)


def test_numerical_optimum_is_a_minimum_at_its_frequency():
    crane, _ = model.case3_from_groups(0.05, 1.3, 10.0, d1=0.05, d2=0.04)
    for hold in tuning.HOLDS:
        result = tuning.numerical_optimum(crane, _omega(crane), hold=hold)
        omega = _omega(crane)
        here = _amplitude(result.crane)(omega)[0] * result.performance.force
        assert result.objective == pytest.approx(here, rel=1e-9)
        for step in (-1e-3, 1e-3):
            moved = result.crane.with_absorber(arm_length=result.value * (1 + step))
            if hold == 'd2':
                assert result.groups['d2'] == pytest.approx(0.04, rel=1e-9)
            assert _amplitude(moved)(omega)[0] * result.performance.force >= here


def _local_peak(crane):
    return max(a for _, a in _sampled_maxima(crane))


@pytest.mark.parametrize('case, mode', [(3, 'absolute'), (3, 'relative'), (2, 'absolute')])
def test_hinf_is_not_worse_than_corrected_den_hartog(case, mode):
    if case == 3:
        crane = tuning.corrected_den_hartog(0.05, 10.0, damping_mode=mode).crane
    else:
        crane, _ = model.case2_from_groups(0.05, 1.0, d1=0.05, d2=0.1, damping_mode=mode)
    den_hartog = tuning.den_hartog_tuning(crane, 'corrected')
    best = tuning.hinf_optimum(crane)
    assert best.performance.payload_peak <= den_hartog.performance.payload_peak * (1 + 1e-12)
    assert best.objective == pytest.approx(best.performance.payload_peak, rel=1e-9)
    assert best.crane.absorber.damping_mode == mode
    # Minimax with a damped payload (d1 = 0.05): two equal peaks, checked on the sampled FRF.
    peaks = _sampled_maxima(best.crane)
    assert len(peaks) == 2
    assert peaks[0][1] == pytest.approx(peaks[1][1], rel=2e-3)
    # No better neighbour in geometry or damping.
    here = _local_peak(best.crane)
    assert best.performance.payload_peak / best.performance.force == pytest.approx(here,
                                                                                   rel=1e-7)
    for change in ({best.geometry: best.value * 1.003}, {best.geometry: best.value / 1.003},
                   {'damping': best.damping * 1.05}, {'damping': best.damping / 1.05}):
        assert _local_peak(best.crane.with_absorber(**change)) >= here * (1 - 1e-6)


def test_hinf_with_an_undamped_payload_is_den_hartog():
    # d1 = 0: nothing beats the fixed points, and Den Hartog already sits on them.
    crane = tuning.corrected_den_hartog(0.05, 10.0, d1=0.0).crane
    best = tuning.hinf_optimum(crane)
    heights = _fixed_points(crane)
    peak = best.performance.payload_peak / best.performance.force
    assert peak >= min(heights) * (1 - 1e-6)
    assert peak == pytest.approx(max(heights), rel=1e-3)


def test_critical_damping_separates_two_peaks_from_one():
    result = tuning.critical_damping(tuning.corrected_den_hartog(0.05, 10.0).crane)
    crane = result.crane
    below = crane.with_absorber(damping=0.95 * result.damping)
    above = crane.with_absorber(damping=1.05 * result.damping)
    assert len(_sampled_maxima(below)) == 2
    assert len(_sampled_maxima(above)) == 1
    assert result.performance.payload_maxima <= 1


def test_critical_damping_falls_as_eta_grows():
    # Paper, Fig 12: "as eta increases, the critical damping value becomes smaller".
    values = [tuning.critical_damping(tuning.corrected_den_hartog(0.05, eta).crane)
              .groups['d2'] for eta in (10.0, 15.0, 20.0)]
    assert values[0] > values[1] > values[2]


# --------------------------------------------------------------------------------------------
# Retuning while hoisting


def _tri_pendulum(length=20.0, mode='absolute'):
    return model.Crane(model.Payload(850.0, length, 14000.0),
                       model.TriPendulum(50.0, 3.0, 2.0, 25.0, mode))


def test_retune_den_hartog_round_trip():
    crane = _tri_pendulum()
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
    crane = _tri_pendulum()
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


# --------------------------------------------------------------------------------------------
# The warm-started (local) H-infinity search


def _hinf_crane(case, mode):
    """A Case III or Case II crane at 20 m, d1 = 0.05 (the paper's scale), to be tuned."""
    if case == 3:
        return tuning.corrected_den_hartog(0.05, 10.0, damping_mode=mode).crane
    crane, _ = model.case2_from_groups(0.05, 1.0, d1=0.05, d2=0.1, damping_mode=mode)
    return crane


@pytest.mark.parametrize('case', [3, 2])
@pytest.mark.parametrize('mode', ['absolute', 'relative'])
def test_warm_started_optimum_is_the_global_one(case, mode):
    # Seeded with the global optimum half a grid step away (0.5 m, hoisting down or up), the
    # local search must land on the global search's optimum at the new length.
    crane = _hinf_crane(case, mode)
    for length, neighbour in ((12.0, 11.5), (20.0, 20.5), (31.0, 30.5)):
        here = crane.with_payload(cable_length=length)
        cold = tuning.hinf_optimum(here)
        seed = tuning.hinf_optimum(crane.with_payload(cable_length=neighbour))
        warm = tuning.hinf_optimum(here, start=seed.crane)
        assert cold.search == 'global' and warm.search == 'local'
        assert warm.crane.payload == here.payload
        assert warm.crane.absorber.damping_mode == mode
        assert warm.objective == pytest.approx(cold.objective, rel=1e-4)
        assert warm.performance.payload_peak == pytest.approx(cold.performance.payload_peak,
                                                              rel=1e-4)
        assert warm.value == pytest.approx(cold.value, rel=1e-4)
        assert warm.damping == pytest.approx(cold.damping, rel=1e-3)
        assert warm.objective == pytest.approx(warm.performance.payload_peak, rel=1e-9)
    # The minimax of the last one on the sampled FRF: two equal peaks, no better neighbour.
    peaks = _sampled_maxima(warm.crane)
    assert len(peaks) == 2
    assert peaks[0][1] == pytest.approx(peaks[1][1], rel=1e-3)
    best = _local_peak(warm.crane)
    for change in ({warm.geometry: warm.value * 1.002}, {warm.geometry: warm.value / 1.002},
                   {'damping': warm.damping * 1.03}, {'damping': warm.damping / 1.03}):
        assert _local_peak(warm.crane.with_absorber(**change)) >= best * (1 - 1e-7)


@pytest.mark.parametrize('case', [3, 2])
def test_warm_path_builds_far_fewer_frfs(case, monkeypatch):
    # Counted at the linear model, below tuning: every FRF the searches build passes here.
    crane = _hinf_crane(case, 'relative')
    seed = tuning.hinf_optimum(crane.with_payload(cable_length=19.5)).crane
    built = []
    linearize = linear.linearize_crane

    def counting(*args, **kwargs):
        built.append(1)
        return linearize(*args, **kwargs)

    monkeypatch.setattr(linear, 'linearize_crane', counting)
    here = crane.with_payload(cable_length=20.0)
    cold = tuning.hinf_optimum(here)
    cold_built = len(built)
    warm = tuning.hinf_optimum(here, start=seed)
    warm_built = len(built) - cold_built
    # The reported count is the search's; performance() adds the payload and its baseline.
    assert cold_built == cold.evaluations + 2
    assert warm_built == warm.evaluations + 2
    assert warm.search == 'local'
    assert warm_built * 5 <= cold_built
    assert warm.evaluations <= 40


def test_warm_start_from_the_wrong_branch_falls_back_to_the_global_search():
    # The live defaults' tri-pendulum: at 10.5 m the corrected rule has no root and the
    # optimum holds the arm at the end of its branch; at 11 m the optimum is inside again,
    # while holding the arm at its end is only a local optimum, worse than Den Hartog.
    crane = _tri_pendulum_live()
    seed = tuning.hinf_optimum(crane.with_payload(cable_length=10.5))
    end = crane.absorber.side_arm_length * (1 + math.sqrt(3))
    assert seed.value == pytest.approx(end, rel=1e-9)
    here = crane.with_payload(cable_length=11.0)
    warm = tuning.hinf_optimum(here, start=seed.crane)
    cold = tuning.hinf_optimum(here)
    assert warm.search == 'global'
    assert warm.crane == cold.crane
    assert warm.value < 0.9 * end
    assert warm.evaluations > cold.evaluations
    rule = tuning.den_hartog_tuning(here, 'corrected')
    assert warm.performance.payload_peak <= rule.performance.payload_peak


def _tri_pendulum_live():
    return model.Crane(model.Payload(5000.0, 20.0, 33000.0),
                       model.TriPendulum(300.0, 2.787, 2.0, 181.0, 'relative'))


def test_warm_start_forms_and_retune():
    crane = _hinf_crane(3, 'absolute')
    seed = tuning.hinf_optimum(crane.with_payload(cable_length=20.5))
    here = crane.with_payload(cable_length=20.0)
    cold = tuning.hinf_optimum(here)
    # A pair is taken as it is, a crane at another length is carried over in the groups.
    pair = tuning.hinf_optimum(here, start=(seed.value, seed.damping))
    from_tuning = tuning.hinf_optimum(here, start=seed)
    assert pair.search == from_tuning.search == 'local'
    for warm in (pair, from_tuning):
        assert warm.objective == pytest.approx(cold.objective, rel=1e-4)
    # Starting on the optimum itself: the search stays there.
    again = tuning.hinf_optimum(here, start=cold.crane)
    assert again.value == pytest.approx(cold.value, rel=1e-6)
    assert again.objective <= cold.objective * (1 + 1e-9)
    # retune: the local search with a start, cached on it, the global one without.
    tuned = tuning.retune(crane, 'optimal', 20.0, start=seed.crane)
    assert tuning.retune(crane, 'optimal', 20.0, start=seed.crane) is tuned
    assert tuned == from_tuning.crane
    assert tuning.retune(crane, 'optimal', 20.0, start=(seed.value, seed.damping)) == pair.crane
    # The closed-form modes ignore it.
    assert (tuning.retune(crane, 'den_hartog', 20.0, start=seed.crane)
            == tuning.retune(crane, 'den_hartog', 20.0))


def test_warm_start_errors_name_the_value():
    crane = _hinf_crane(3, 'absolute')
    for start in ((1.0,), 'far', (2.5, -1.0), (math.nan, 10.0)):
        with pytest.raises(model.ParameterError) as info:
            tuning.hinf_optimum(crane, start=start)
        assert 'start' in info.value.name
    below, _ = model.case2_from_groups(0.05, 1.0, d1=0.05, d2=0.1, length=25.0)
    with pytest.raises(model.ParameterError) as info:
        tuning.hinf_optimum(crane, start=below)
    assert info.value.name == 'start'
    with pytest.raises(model.ParameterError):
        tuning.retune(crane, 'optimal', start=(1.0, 2.0, 3.0))


def test_live_engine_retunes_optimal_warm_while_hoisting(monkeypatch):
    # The live engine in 'optimal' mode: one global search at the first grid length, then
    # local ones seeded from the neighbour; each grid value is the global optimum there.
    from crane_absorber.live import engine as sim_core
    calls = []
    search = tuning._hinf_search

    def recording(crane, band, start):
        calls.append(start is not None)
        depth = len(calls)
        out = search(crane, band, start)
        del calls[depth:]                  # a fallback's own global search is not a call
        calls[depth - 1] = (crane, out[0], out[2])
        return out

    monkeypatch.setattr(tuning, '_hinf_search', recording)
    tuning._optimal_cached.cache_clear()        # every retune below searches
    sim = sim_core.LiveSim({'tuning.mode': 'optimal', 'hoist.target_length': 21.6,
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
    from crane_absorber.live import engine as sim_core
    settings = {'absorber.kind': 'tri_pendulum', 'payload.mass': 850.0,
                'payload.cable_length': 20.0, 'payload.damping': 14000.0,
                'absorber.arm_mass': 50.0, 'absorber.arm_length': 2.8,
                'absorber.side_arm_length': 2.0, 'absorber.damping': 30.0,
                'absorber.damping_mode': 'relative', 'force.amplitude': 20.0,
                'force.frequency': 0.6, 'hoist.target_length': 22.0, 'hoist.max_speed': 1.0,
                'payload.initial_angle': 0.02, 'tuning.mass_speed': 1.0,
                'tuning.mode': 'optimal'}
    steps = 1000
    sim = sim_core.LiveSim(settings)
    live = []
    for _ in range(steps):
        sim.run(1)
        live.append(sim.state[:2] + (sim.absorber_state['arm_length'],
                                     sim.absorber_state['damping']))
    live = np.array(live)
    crane, force = sim_core.build_crane(sim_core.complete_settings(settings))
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
    crane = _tri_pendulum()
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


def test_replace_groups_keeps_the_physical_scale():
    crane = _tri_pendulum(mode='relative')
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


# --------------------------------------------------------------------------------------------
# Error paths


def test_errors_name_the_value():
    case1, _ = model.case1_from_groups(0.9, 2.0)
    with pytest.raises(tuning.TuningError) as info:
        tuning.retune(case1, 'den_hartog')
    assert info.value.name == 'absorber.kind' and info.value.value == 'cable'
    with pytest.raises(tuning.TuningError):
        tuning.hinf_optimum(case1)
    with pytest.raises(tuning.TuningError) as info:
        tuning.retune(_tri_pendulum(), 'den_hartog', 5.0)
    assert info.value.name == 'payload.cable_length' and info.value.value == 5.0
    assert '5.0' in str(info.value)
    assert isinstance(info.value, model.ModelError)
    with pytest.raises(model.ParameterError):
        tuning.retune(_tri_pendulum(), 'fastest')
    with pytest.raises(model.ParameterError):
        tuning.retune(_tri_pendulum(), 'den_hartog', -3.0)
    with pytest.raises(model.ParameterError):
        tuning.performance(_tri_pendulum(), band=(2.0, 1.0))
    with pytest.raises(model.ParameterError):
        tuning.numerical_optimum(_tri_pendulum(), 0.0)
    with pytest.raises(model.ParameterError):
        tuning.den_hartog_tuning(_tri_pendulum(), 'wrong')
    crane = tuning.corrected_den_hartog(0.05, 10.0).crane
    omega = _omega(crane)
    with pytest.raises(tuning.TuningError) as info:
        tuning.critical_damping(crane, (1.1 * omega, 1.4 * omega))
    assert info.value.name == 'band'


# --------------------------------------------------------------------------------------------
# The tune command


def _run(**options):
    out, err = io.StringIO(), io.StringIO()
    code = tune.command(out=out, err=err, **options)
    return code, out.getvalue(), err.getvalue()


def test_tune_command_default_is_the_papers_case3():
    code, out, err = _run()
    assert code == 0, err
    for name in ('paper', 'corrected', 'numerical', 'optimal', 'critical'):
        assert name in out
    assert '1.3456' in out and '1.3934' in out


def test_tune_command_json_matches_the_library():
    code, out, err = _run(json_output=True, eta=15.0)
    assert code == 0, err
    doc = json.loads(out)
    rows = {row['name']: row for row in doc['tunings']}
    assert set(rows) >= {'paper', 'corrected', 'numerical', 'optimal'}
    expected = tuning.corrected_den_hartog(0.05, 15.0)
    assert rows['corrected']['groups']['gamma'] == pytest.approx(expected.groups['gamma'])
    assert rows['paper']['roots'] == pytest.approx(list(tuning.gamma_roots('paper', 0.05, 15)))
    assert rows['paper']['groups']['d2'] == pytest.approx(tuning.PAPER_D2)
    for row in rows.values():
        perf = row['performance']
        assert perf['absorber_peak'] > perf['payload_peak'] > 0
        assert perf['stroke_ratio'] == pytest.approx(perf['absorber_peak']
                                                     / perf['payload_peak'])
    assert (rows['optimal']['performance']['payload_peak']
            <= rows['corrected']['performance']['payload_peak'])
    assert doc['eta_limit']['paper'] == pytest.approx(tuning.eta_limit(0.05))


def test_tune_command_physical_units_and_case2():
    code, out, err = _run(payload_mass=850.0, cable_length=20.0, arm_mass=50.0,
                          side_arm_length=2.0, payload_damping=14000.0, json_output=True)
    assert code == 0, err
    rows = {row['name']: row for row in json.loads(out)['tunings']}
    assert rows['corrected']['groups']['gamma'] == pytest.approx(
        tuning.gamma_roots('corrected', 0.05, 10.0)[0])
    code, out, err = _run(case=2, mu=0.05, eta=1.0)
    assert code == 0, err
    assert 'Case II' in out and 'given' in out


@pytest.mark.parametrize('options', [
    {'mu': 0.5}, {'eta': -1.0}, {'mu': 0.05, 'payload_mass': 800.0},
    {'payload_mass': 800.0}, {'band': (1.5, 0.5)}, {'case': 1}, {'case': 2, 'gamma': 1.4},
    {'damping_mode': 'sideways'}, {'f1': 0.0}, {'gamma': 0.9},
    {'payload_mass': 850.0, 'cable_length': 20.0, 'arm_mass': 50.0, 'side_arm_length': 2.0,
     'arm_length': 1.0}])
def test_tune_command_bad_input(options):
    code, out, err = _run(**options)
    assert code == 1
    assert err.startswith('ERROR: ')
    assert out == ''


def test_tune_main_parses_arguments(capsys):
    assert tune.main(['--mu', '0.05', '--eta', '12', '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['groups']['eta'] == pytest.approx(12.0)
    assert tune.main(['--mu', '0.9']) == 1
    assert capsys.readouterr().err.startswith('ERROR: ')
