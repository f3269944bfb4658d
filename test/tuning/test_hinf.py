"""
Tests of crane_absorber.tuning.hinf: the H-infinity optimum, global and warm-started.

Oracles: the densely sampled FRF (equal peaks, no better neighbour) and Den Hartog's fixed
points.
"""

import math

from crane_absorber import linear
from crane_absorber import model
from crane_absorber import tuning

import pytest

from tuning_oracles import fixed_points, hinf_crane, local_peak, sampled_maxima, tri_pendulum_live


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
    peaks = sampled_maxima(best.crane)
    assert len(peaks) == 2
    assert peaks[0][1] == pytest.approx(peaks[1][1], rel=2e-3)
    # No better neighbour in geometry or damping.
    here = local_peak(best.crane)
    assert best.performance.payload_peak / best.performance.force == pytest.approx(here,
                                                                                   rel=1e-7)
    for change in ({best.geometry: best.value * 1.003}, {best.geometry: best.value / 1.003},
                   {'damping': best.damping * 1.05}, {'damping': best.damping / 1.05}):
        assert local_peak(best.crane.with_absorber(**change)) >= here * (1 - 1e-6)


def test_hinf_with_an_undamped_payload_is_den_hartog():
    # d1 = 0: nothing beats the fixed points, and Den Hartog already sits on them.
    crane = tuning.corrected_den_hartog(0.05, 10.0, d1=0.0).crane
    best = tuning.hinf_optimum(crane)
    heights = fixed_points(crane)
    peak = best.performance.payload_peak / best.performance.force
    assert peak >= min(heights) * (1 - 1e-6)
    assert peak == pytest.approx(max(heights), rel=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize('case', [3, 2])
@pytest.mark.parametrize('mode', ['absolute', 'relative'])
def test_warm_started_optimum_is_the_global_one(case, mode):
    # Seeded with the global optimum half a grid step away (0.5 m, hoisting down or up), the
    # local search must land on the global search's optimum at the new length.
    crane = hinf_crane(case, mode)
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
    peaks = sampled_maxima(warm.crane)
    assert len(peaks) == 2
    assert peaks[0][1] == pytest.approx(peaks[1][1], rel=1e-3)
    best = local_peak(warm.crane)
    for change in ({warm.geometry: warm.value * 1.002}, {warm.geometry: warm.value / 1.002},
                   {'damping': warm.damping * 1.03}, {'damping': warm.damping / 1.03}):
        assert local_peak(warm.crane.with_absorber(**change)) >= best * (1 - 1e-7)


@pytest.mark.parametrize('case', [3, 2])
def test_warm_path_builds_far_fewer_frfs(case, monkeypatch):
    # Counted at the linear model, below tuning: every FRF the searches build passes here.
    crane = hinf_crane(case, 'relative')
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
    crane = tri_pendulum_live()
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


def test_warm_start_forms_and_retune():
    crane = hinf_crane(3, 'absolute')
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
    crane = hinf_crane(3, 'absolute')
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
