"""
Tests of the swing metrics (crane_absorber.bags.metrics) against analytic values.

The bags are synthetic (test/synthetic_bag.py): sines of known amplitude and frequency, a
hoist ramp and a constant baseline, so every metric has an analytic value.
"""

import math

from crane_absorber.bags import analysis
import numpy as np
import pytest

pytest.importorskip('rclpy.serialization')
import synthetic_bag as syn  # noqa: E402,I100

REDUCTION = 1.0 - syn.PAYLOAD_AMPLITUDE / syn.BASELINE_AMPLITUDE


# --------------------------------------------------------------------------------------------
# Metrics against the analytic values


def test_payload_metrics(result):
    payload = result.body('payload_swing')
    a = syn.PAYLOAD_AMPLITUDE
    assert payload.role == 'payload'
    assert payload.peak == pytest.approx(a, rel=1e-9)  # a sample falls on each crest
    assert payload.rms == pytest.approx(a / math.sqrt(2), rel=1e-6)  # whole periods
    assert abs(payload.mean) < 1e-9
    line = payload.dominant[0]
    assert line.frequency == pytest.approx(syn.PAYLOAD_FREQUENCY, abs=2e-3)
    assert line.amplitude == pytest.approx(a, rel=0.02)
    assert payload.envelope_window == pytest.approx(1 / syn.PAYLOAD_FREQUENCY, rel=0.01)
    steady = payload.t >= payload.envelope_window
    bound = a * math.cos(math.pi * syn.PAYLOAD_FREQUENCY / syn.RATE)
    assert np.all(payload.envelope[steady] >= bound - 1e-12)
    assert np.all(payload.envelope <= a + 1e-12)
    assert payload.envelope_final == pytest.approx(a, rel=1e-3)
    assert payload.recorded_amplitude['topic'] == '/crane/payload/swing_amplitude'
    assert payload.recorded_amplitude['mean'] == pytest.approx(a)


def test_absorber_metrics(result):
    absorber = result.body('absorber')
    assert absorber.name == 'absorber_swing'
    assert absorber.dominant[0].frequency == pytest.approx(syn.ABSORBER_FREQUENCY, abs=2e-3)
    assert absorber.dominant[0].amplitude == pytest.approx(syn.ABSORBER_AMPLITUDE, rel=0.02)
    assert absorber.rms == pytest.approx(syn.ABSORBER_AMPLITUDE / math.sqrt(2), rel=1e-6)
    assert syn.ABSORBER_AMPLITUDE * 0.999 < absorber.peak <= syn.ABSORBER_AMPLITUDE
    assert absorber.reduction is None


def test_reduction_against_baseline(result):
    payload = result.body('payload')
    reduction = payload.reduction
    assert reduction.compared == '/crane/payload/swing_amplitude'
    assert reduction.reference == '/crane/baseline/swing_amplitude'
    for value in (reduction.peak, reduction.mean, reduction.final):
        assert value == pytest.approx(REDUCTION, abs=1e-12)
    assert reduction.peak_db == pytest.approx(20 * math.log10(1 - REDUCTION))
    baseline = result.body('baseline')
    assert baseline.angle is None and baseline.envelope_max == syn.BASELINE_AMPLITUDE


def test_reduction_from_the_envelope_without_amplitude_topics(tmp_path):
    path = tmp_path / 'no_amplitudes'
    syn.write_bag(path, amplitude_topics=False, commands=False, diagnostics=False,
                  markers=False)
    payload = analysis.analyze_bag(path).body('payload')
    assert payload.recorded_amplitude is None
    assert payload.reduction.compared.startswith('envelope of /joint_states')
    # After the first window the envelope is within a sample step of the amplitude.
    assert payload.reduction.final == pytest.approx(REDUCTION, abs=2e-3)
    assert payload.reduction.peak == pytest.approx(REDUCTION, abs=1e-9)


def test_hoist_profile_and_amplitude_against_length(result):
    hoist = result.hoist
    assert (hoist.length_start, hoist.length_end) == (syn.LENGTH_START, syn.LENGTH_END)
    assert (hoist.length_min, hoist.length_max) == (syn.LENGTH_START, syn.LENGTH_END)
    assert hoist.travel == pytest.approx(syn.LENGTH_END - syn.LENGTH_START)
    assert hoist.max_speed == pytest.approx(syn.HOIST_SPEED)
    assert hoist.moving_time == pytest.approx(syn.RAMP_END - syn.RAMP_START, abs=2 / syn.RATE)
    assert hoist.moves_total == 1
    t0, t1, l0, l1 = hoist.moves[0]
    assert t0 == pytest.approx(syn.RAMP_START, abs=1.5 / syn.RATE)
    assert t1 == pytest.approx(syn.RAMP_END, abs=1.5 / syn.RATE)
    bins = result.amplitude_vs_length
    assert len(bins) == 20
    assert sum(b.samples for b in bins) == result.body('payload').samples
    assert bins[0].length_low == syn.LENGTH_START and bins[-1].length_high == syn.LENGTH_END
    for item in bins[1:]:  # the first bin holds the first, partial window
        assert item.amplitude['payload_swing'] == pytest.approx(syn.PAYLOAD_AMPLITUDE, rel=2e-3)
        assert item.amplitude['/crane/baseline/swing_amplitude'] == pytest.approx(
            syn.BASELINE_AMPLITUDE)


def test_commands_and_rejections(result):
    assert [(c.t, c.topic) for c in result.commands] == [
        (t, '/crane/' + relative) for t, relative, _ in syn.COMMANDS]
    values = {c.topic: c.value for c in result.commands}
    assert values['/crane/tuning/mode'] == 'optimal'
    assert values['/crane/hoist_length'] == syn.LENGTH_END
    assert values['/crane/external_force'] == [100.0, 0.0, -5.0]
    assert result.rejected_total == syn.REJECTIONS[-1][1]
    assert [(r.t, r.total) for r in result.rejections] == [
        (t, total) for t, total, _ in syn.REJECTIONS]
    assert result.rejections[1].sources == {'tuning/mode': 2}
    assert result.rejections[1].last == syn.LAST_REJECTION[3]
    assert result.diagnostics['crane_absorber: inputs']['rejected_commands'] == '3'


def test_spectrum_of_two_lines():
    t = np.arange(0, 100, 0.02)
    x = 0.3 * np.sin(2 * np.pi * 0.5 * t) + 0.05 * np.sin(2 * np.pi * 1.7 * t + 1.0) + 0.2
    lines = analysis.dominant_frequencies(analysis.spectrum(t, x), count=3)
    assert len(lines) == 2
    assert lines[0].frequency == pytest.approx(0.5, abs=1e-3)
    assert lines[0].amplitude == pytest.approx(0.3, rel=0.02)
    assert lines[1].frequency == pytest.approx(1.7, abs=1e-3)
    assert lines[1].amplitude == pytest.approx(0.05, rel=0.02)
    jittered = t + 0.004 * np.sin(7.0 * t)  # irregular samples are resampled
    spec = analysis.spectrum(jittered, 0.3 * np.sin(2 * np.pi * 0.5 * jittered))
    assert spec.resampled
    assert analysis.dominant_frequencies(spec)[0].frequency == pytest.approx(0.5, abs=1e-3)


def test_bad_options_raise_typed_errors(result, crane_bag):
    tel = analysis.load(crane_bag)
    for kwargs in ({'window': -1.0}, {'window': math.nan}, {'peaks': -1},
                   {'length_bins': 0}):
        with pytest.raises(analysis.AnalysisError):
            analysis.analyze(tel, **kwargs)
    with pytest.raises(analysis.AnalysisError):
        analysis.load(crane_bag, time_base='wall')


def test_short_record_is_noted(tmp_path):
    path = tmp_path / 'short'
    syn.write_bag(path, duration=6.0, commands=False, diagnostics=False, markers=False)
    result = analysis.analyze_bag(path)
    assert any('payload_swing: the record holds fewer than two periods' in note
               for note in result.notes)  # 6 s of a 4 s period
    assert not any(note.startswith('absorber_swing') for note in result.notes)  # 2.4 periods


def test_recorder_drops_are_noted(crane_bag):
    tel = analysis.load(crane_bag)
    assert not any('dropped' in note for note in analysis.analyze(tel).notes)
    tel.diagnostics['/crane_absorber: recording'] = {'state': 'recording', 'dropped': '7'}
    notes = analysis.analyze(tel).notes
    assert any('7 dropped message(s)' in note for note in notes)


# --- sway in both axes (the spatial node's joints) ------------------------------------------

def swing_in_plane(heading, amplitude=0.1, frequency=0.2, duration=50.0, rate=40.0):
    """(t, th, ps) of a swing in the vertical plane at ``heading`` deg."""
    t = np.arange(int(duration * rate) + 1) / rate
    offset = amplitude * np.sin(2 * np.pi * frequency * t)
    u, v = offset * math.cos(math.radians(heading)), offset * math.sin(math.radians(heading))
    th = np.arcsin(u)
    return t, th, np.arcsin(v / np.cos(th))


@pytest.mark.parametrize('heading', [0.0, 30.0, 90.0, -60.0])
def test_a_swing_in_one_plane_has_that_heading_and_no_width(heading):
    t, th, ps = swing_in_plane(heading)
    sway = analysis.orbit(t, th, ps)
    assert sway.heading == pytest.approx(heading if heading > -90 else heading + 180, abs=1e-6)
    assert sway.ellipticity < 1e-6
    assert sway.radius_peak == pytest.approx(math.asin(0.1), rel=1e-9)
    peaks = dict(sway.by_heading)
    along = heading % 180.0
    if along in peaks:
        assert peaks[along] == pytest.approx(math.asin(0.1), rel=1e-6)
        assert peaks[(along + 90.0) % 180.0] < 1e-9       # nothing across the plane
    assert sway.axis_peak['x'] == pytest.approx(
        math.asin(0.1 * abs(math.cos(math.radians(heading)))), abs=1e-9)


def test_a_circular_whirl_has_ellipticity_one_and_a_constant_radius():
    t = np.arange(2001) / 40.0
    w = 2 * np.pi * 0.2
    u, v = 0.08 * np.cos(w * t), 0.08 * np.sin(w * t)
    th = np.arcsin(u)
    sway = analysis.orbit(t, th, np.arcsin(v / np.cos(th)), length=np.full(t.size, 20.0))
    assert sway.ellipticity == pytest.approx(1.0, abs=0.01)   # 2.5 periods in the window
    assert sway.radius_final == pytest.approx(math.asin(0.08), rel=1e-9)
    assert max(a for _, a in sway.by_heading) == pytest.approx(math.asin(0.08), rel=1e-3)
    assert np.hypot(sway.x, sway.y) == pytest.approx(20.0 * 0.08, rel=1e-9)   # metres


def test_a_spatial_bag_analyses_into_axes_radius_and_orbit(tmp_path):
    path = tmp_path / 'spatial'
    syn.write_bag(path, heading=45.0, duration=40.0)
    result = analysis.analyze_bag(path)
    assert result.body('payload_lateral') is not None
    assert result.orbit.heading == pytest.approx(45.0, abs=1e-6)
    assert result.orbit.ellipticity < 1e-6
    x, y = result.orbit.axis_peak['x'], result.orbit.axis_peak['y']
    assert x == pytest.approx(y, rel=1e-3)
    summary = result.to_dict()['orbit']
    assert summary['offset_unit'] == 'm' and len(summary['by_heading']) == 12
    planar = tmp_path / 'planar'
    syn.write_bag(planar, duration=10.0)
    assert analysis.analyze_bag(planar).orbit is None
    assert analysis.analyze_bag(planar).to_dict()['orbit'] is None
