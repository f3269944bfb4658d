"""Every bad record of the identification: one message, what is wrong and what would do."""

import math

from crane_absorber.errors import CraneAbsorberError, IdentificationError
from crane_absorber.identification import identify, prepare, Record
import numpy as np
import pytest


def sway(t, f=0.11, zeta=0.01, amplitude=0.1):
    """Return a free decay at ``f`` Hz."""
    w = 2 * math.pi * f
    return amplitude * np.exp(-zeta * w * t) * np.cos(w * t)


T = np.arange(0.0, 200.0, 0.1)


def test_a_good_record_passes_without_notes():
    prep = prepare(Record(T, sway(T), 'payload_swing'))
    assert prep.notes == [] and prep.rate == pytest.approx(10.0)
    assert prep.dominant_frequency == pytest.approx(0.11, rel=0.02)


def test_too_short():
    t = np.arange(0.0, 25.0, 0.1)
    with pytest.raises(IdentificationError, match=r'periods of its .* at least 5 periods'):
        prepare(Record(t, sway(t), 'payload_swing'))


def test_nan():
    y = sway(T)
    y[[100, 101, 500]] = np.nan
    with pytest.raises(IdentificationError, match=r'3 of 2000 values are not finite.*t = 10 s'):
        prepare(Record(T, y))


def test_gap():
    keep = (T < 80) | (T > 95)
    with pytest.raises(IdentificationError, match=r'1 gap\(s\).*longest part'):
        prepare(Record(T[keep], sway(T)[keep]))


def test_non_uniform_sampling_is_resampled_and_said():
    rng = np.random.default_rng(2)
    t = T + rng.uniform(-0.02, 0.02, len(T))
    prep = prepare(Record(t, sway(t)))
    assert len(prep.notes) == 1 and prep.notes[0].startswith('resampled:')
    assert np.allclose(np.diff(prep.time), np.median(np.diff(t)))
    result = identify(Record(t, sway(t)), max_modes=1)
    assert any(n.startswith('resampled:') for n in result.notes)
    assert result.modes[0].frequency == pytest.approx(0.11, rel=0.01)


def test_time_going_back():
    t = T.copy()
    t[50] = t[48]
    with pytest.raises(IdentificationError, match='time does not increase at sample 50'):
        prepare(Record(t, sway(T)))


def test_clipping():
    y = np.clip(sway(T), -0.06, 0.06)
    with pytest.raises(IdentificationError, match=r'clipped: it stays at its largest value 0\.06'):
        prepare(Record(T, y, 'payload_swing'))


def test_a_quantised_smooth_record_is_not_clipping():
    y = np.round(sway(T) / 1e-3) * 1e-3
    assert prepare(Record(T, y)).notes == []


def test_no_oscillation():
    rng = np.random.default_rng(1)
    with pytest.raises(IdentificationError, match='no oscillation'):
        prepare(Record(T, rng.standard_normal(len(T))))
    with pytest.raises(IdentificationError, match='constant'):
        prepare(Record(T, np.full(len(T), 0.2)))


def test_a_forced_harmonic_only():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 600.0, 0.1)
    y = 0.05 * np.sin(2 * math.pi * 0.2 * t) + 0.001 * rng.standard_normal(len(t))
    with pytest.raises(IdentificationError, match=r'only a forced harmonic \(0\.2 Hz'):
        identify(Record(t, y, 'payload_swing'))


@pytest.mark.parametrize('kwargs, match', [
    ({'method': 'prony'}, "method = 'prony'"),
    ({'max_modes': 0}, 'max_modes = 0'),
    ({'gravity': -1.0}, 'gravity = -1.0'),
    ({'band': (0.3, 0.1)}, 'band = '),
])
def test_options_refused(kwargs, match):
    with pytest.raises(IdentificationError, match=match):
        identify(Record(T, sway(T)), **kwargs)


def test_a_message_is_bounded_and_an_error_of_the_package():
    with pytest.raises(CraneAbsorberError) as info:
        identify(Record(T, sway(T)), method='x' * 10000)
    assert len(str(info.value)) < 200
    with pytest.raises(IdentificationError, match='Record'):
        prepare((T, sway(T)))
