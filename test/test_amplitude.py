"""Oracles for the swing-amplitude estimators: pure sines, a free pendulum, brute force."""

from collections import deque
import math

from crane_absorber import amplitude
import numpy as np
import pytest

FS = 100.0                                  # sample rate of the documented figures, Hz


def sine(f, duration, amp=0.2, phase=0.3):
    """Sample t (s), angle (rad) and rate (rad/s) of amp * sin(2 pi f t + phase)."""
    t = np.arange(int(round(duration * FS))) / FS
    omega = 2.0 * math.pi * f
    return t, amp * np.sin(omega * t + phase), amp * omega * np.cos(omega * t + phase)


def rk4_free_pendulum(omega0, angle0, dt, steps):
    """Free undamped pendulum angle'' = -omega0**2 sin(angle), classic RK4."""
    def rhs(state):
        return np.array([state[1], -omega0 * omega0 * math.sin(state[0])])
    states = [np.array([angle0, 0.0])]
    for _ in range(steps):
        y = states[-1]
        k1 = rhs(y)
        k2 = rhs(y + 0.5 * dt * k1)
        k3 = rhs(y + 0.5 * dt * k2)
        k4 = rhs(y + dt * k3)
        states.append(y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
    states = np.array(states)
    return dt * np.arange(steps + 1), states[:, 0], states[:, 1]


def settle_time(t, values, target, tolerance):
    """First time after which values stay within tolerance of target."""
    outside = np.flatnonzero(np.abs(values - target) > tolerance)
    return t[0] if outside.size == 0 else t[outside[-1] + 1]


# PeakEnvelope ---------------------------------------------------------------------------

@pytest.mark.parametrize('f', [0.37, 1.3, 4.1])
@pytest.mark.parametrize('phase', [0.0, 1.1])
def test_peak_within_sampling_error_after_one_window(f, phase):
    amp = 0.2
    t, x, _ = sine(f, 12.0 / f, amp, phase)
    values = amplitude.PeakEnvelope(1.0 / f).update_many(t, x)
    settled = values[t >= 1.0 / f]
    assert np.all(settled <= amp + 1e-12)
    assert np.all(settled >= amp * math.cos(math.pi * f / FS) - 1e-12)


@pytest.mark.parametrize('amp_before, amp_after', [(0.1, 0.3), (0.3, 0.1)])
def test_peak_lag_to_amplitude_step_is_at_most_the_window(amp_before, amp_after):
    f, t_step = 0.8, 10.0
    period = 1.0 / f
    t, x, _ = sine(f, 25.0, 1.0, 0.0)
    x *= np.where(t < t_step, amp_before, amp_after)
    values = amplitude.PeakEnvelope(period).update_many(t, x)
    error = amp_after * (1.0 - math.cos(math.pi * f / FS)) + 1e-12
    lag = settle_time(t, values, amp_after, error) - t_step
    if amp_after > amp_before:              # the next swing peak: within half a period
        assert 0.0 <= lag <= 0.5 * period + 1.0 / FS
    else:                                   # the last large peak must age out of the window
        assert 0.5 * period - 1.0 / FS <= lag <= period


# EnergyEnvelope -------------------------------------------------------------------------

@pytest.mark.parametrize('f', [0.05, 0.37, 2.9])
def test_energy_linear_is_exact_for_a_sine_at_omega(f):
    t, x, rate = sine(f, 30.0, 0.25, 0.7)
    estimator = amplitude.EnergyEnvelope(2.0 * math.pi * f, model='linear')
    assert np.max(np.abs(estimator.update_many(t, x, rate) - 0.25)) < 1e-9
    scalar = [amplitude.EnergyEnvelope(2.0 * math.pi * f, 'linear').update(*s)
              for s in zip(t[:50], x[:50], rate[:50])]
    assert np.max(np.abs(np.array(scalar) - 0.25)) < 1e-9


def test_energy_pendulum_is_exact_for_an_integrated_free_pendulum_at_30_degrees():
    omega0, amp = math.sqrt(9.81 / 10.0), math.radians(30.0)
    t, angle, rate = rk4_free_pendulum(omega0, amp, 1.0 / FS, 2000)   # 3 periods
    estimator = amplitude.EnergyEnvelope(omega0)
    values = estimator.update_many(t, angle, rate)
    assert np.max(np.abs(values - amp)) < 1e-9          # RK4 energy error ~1e-11 here
    assert abs(estimator.update(t[-1], angle[-1], rate[-1]) - amp) < 1e-9
    # the linear form is not exact at this amplitude, so the test can tell them apart
    linear = amplitude.energy_amplitude(angle, rate, omega0, model='linear')
    assert np.max(np.abs(linear - amp)) > 1e-3


def test_energy_ripple_off_frequency_spans_amp_and_amp_times_frequency_ratio():
    f, ratio, amp = 0.5, 1.2, 0.1
    t, x, rate = sine(f, 20.0, amp)
    values = amplitude.EnergyEnvelope(2.0 * math.pi * f / ratio, 'linear').update_many(
        t, x, rate)
    assert values.min() >= amp - 1e-12 and values.max() <= amp * ratio + 1e-12
    assert values.min() < amp * 1.001 and values.max() > amp * ratio * 0.999


def test_energy_pendulum_limits():
    omega0 = 2.0
    assert amplitude.energy_amplitude(0.0, 0.0, omega0) == 0.0
    assert amplitude.energy_amplitude(0.0, 10.0 * omega0, omega0) == pytest.approx(math.pi)
    small = amplitude.energy_amplitude(1e-7, 0.0, omega0)
    assert small == pytest.approx(1e-7, rel=1e-12)       # half-angle form keeps precision
    angle = np.array([0.3, -1.0, 2.5])
    rate = np.array([-0.4, 0.2, 0.1])
    assert np.allclose(amplitude.energy_amplitude(angle, rate, omega0),
                       [amplitude.energy_amplitude(a, r, omega0) for a, r in zip(angle, rate)],
                       rtol=1e-14, atol=0.0)


def test_energy_omega0_follows_the_hoist():
    estimator = amplitude.EnergyEnvelope(1.0, 'linear')
    assert estimator.update(0.0, 0.0, 0.5) == pytest.approx(0.5)
    estimator.omega0 = 2.0
    assert estimator.update(0.01, 0.0, 0.5) == pytest.approx(0.25)
    with pytest.raises(ValueError, match='-1'):
        estimator.omega0 = -1.0


# RmsEnvelope ----------------------------------------------------------------------------

@pytest.mark.parametrize('f, window', [(1.0, 1.0), (0.5, 4.0), (0.37, 1 / 0.37),
                                       (0.37, 2.0), (1.3, 3 / 1.3), (2.2, 1.55)])
def test_rms_within_the_derived_bound_after_one_window(f, window):
    amp = 0.2
    t, x, _ = sine(f, window + 10.0 / f, amp)
    estimator = amplitude.RmsEnvelope(window)
    values = estimator.update_many(t, x)
    settled = values[t >= window - 1.0 / FS]
    # N samples of age < window; mean square = amp**2 / 2 * (1 + e),
    # |e| <= |sin(N theta)| / (N sin theta), theta = omega / FS (Dirichlet kernel).
    n = math.ceil(window * FS - 1e-6)
    theta = 2.0 * math.pi * f / FS
    bound = abs(math.sin(n * theta)) / (n * math.sin(theta))
    mean_square_error = (settled / amp) ** 2 - 1.0
    assert np.max(np.abs(mean_square_error)) <= bound + 1e-12
    if bound > 1e-6:                        # the bound is attained as the window slides
        assert np.max(np.abs(mean_square_error)) > 0.9 * bound
    assert estimator.rms == pytest.approx(values[-1] / math.sqrt(2.0))
    assert estimator.ready


def test_rms_exact_for_whole_periods_and_samples():
    t, x, _ = sine(1.0, 5.0, 0.3)
    values = amplitude.RmsEnvelope(2.0).update_many(t, x)
    assert np.max(np.abs(values[t >= 2.0 - 1.0 / FS] - 0.3)) < 1e-12


def test_rms_running_sum_recovers_after_a_large_swing():
    # a running sum alone would keep a rounding residue of ~1e-12 of the large squares,
    # a relative error of ~1e-4 in the small amplitude that follows
    t, x, _ = sine(1.0, 20.0, 1.0)
    x *= np.where(t < 10.0, 100.0, 1e-4)
    values = amplitude.RmsEnvelope(1.0).update_many(t, x)
    assert np.max(np.abs(values[t >= 11.0] / 1e-4 - 1.0)) < 1e-9


def test_rms_lag_to_amplitude_step_is_one_window():
    f, t_step, window = 1.0, 10.0, 2.0
    t, x, _ = sine(f, 20.0, 1.0, 0.0)
    x *= np.where(t < t_step, 0.1, 0.3)
    values = amplitude.RmsEnvelope(window).update_many(t, x)
    lag = settle_time(t, values, 0.3, 1e-9) - t_step
    assert window - 2.0 / FS <= lag <= window
    halfway = values[np.searchsorted(t, t_step + 0.5 * window)]
    assert halfway == pytest.approx(math.sqrt((0.1 ** 2 + 0.3 ** 2) / 2.0), rel=1e-9)


# Bounded memory, O(1) work --------------------------------------------------------------

@pytest.mark.slow
def test_memory_stays_bounded_over_a_million_samples():
    n, bound, chunk = 10 ** 6, 1000, 10 ** 4
    t = np.arange(n) / FS
    x = 1.0 - 0.999 * np.arange(n) / n       # decreasing: every sample stays a peak candidate
    estimators = [amplitude.PeakEnvelope(1e9, max_samples=bound),
                  amplitude.RmsEnvelope(1e9, max_samples=bound)]
    for start in range(0, n, chunk):
        for estimator in estimators:
            estimator.update_many(t[start:start + chunk], x[start:start + chunk])
            assert len(estimator._buffer) <= bound
    peak, rms = estimators
    assert peak.truncated == rms.truncated == n - bound
    assert peak.value == x[n - bound]
    # the running sum did not drift over 10**6 additions and removals
    assert rms.value == pytest.approx(math.sqrt(2.0 * np.mean(x[-bound:] ** 2)), rel=1e-12)


class CountingDeque(deque):
    """A deque that counts every access the estimators make to it."""

    operations = 0

    def _count(self, n=1):
        CountingDeque.operations += n

    def __len__(self):
        self._count()
        return super().__len__()

    def __getitem__(self, index):
        self._count()
        return super().__getitem__(index)

    def __iter__(self):
        for entry in super().__iter__():
            self._count()
            yield entry

    def append(self, entry):
        self._count()
        super().append(entry)

    def pop(self):
        self._count()
        return super().pop()

    def popleft(self):
        self._count()
        return super().popleft()


@pytest.mark.slow
@pytest.mark.parametrize('estimator_type', [amplitude.PeakEnvelope, amplitude.RmsEnvelope])
def test_work_per_sample_is_constant_and_independent_of_the_window(
        monkeypatch, estimator_type):
    monkeypatch.setattr(amplitude, 'deque', CountingDeque)
    n, warm_up = 10000, 5000                # counted samples after a warm-up of >= window
    t = np.arange(warm_up + n) / FS
    ramp = np.arange(t.size) / t.size
    signals = {'rising': ramp, 'falling': 1.0 - ramp, 'sine': np.sin(t),
               'noise': np.random.default_rng(3).standard_normal(t.size)}
    for name, x in signals.items():
        per_sample = []
        for window in (0.1, 10.0, 50.0):    # 10, 1000 and 5000 samples
            estimator = estimator_type(window)
            estimator.update_many(t[:warm_up], x[:warm_up])
            CountingDeque.operations = 0
            for sample in zip(t[warm_up:], x[warm_up:]):
                estimator.update(*sample)
            per_sample.append(CountingDeque.operations / n)
        # each sample is appended once and removed at most once, plus a few peeks; a scan of
        # the window would cost 1000 and 5000 accesses per sample
        assert max(per_sample) <= 16.0, (name, per_sample)
        assert per_sample[2] <= per_sample[1] + 0.1, (name, per_sample)


# Robustness and arguments ---------------------------------------------------------------

@pytest.mark.parametrize('make', [lambda: amplitude.PeakEnvelope(1.3),
                                  lambda: amplitude.RmsEnvelope(1.3),
                                  lambda: amplitude.EnergyEnvelope(2.0)])
def test_non_finite_sample_is_skipped_counted_and_harmless(make):
    t, x, rate = sine(0.7, 5.0)
    dirty_t, dirty_x, dirty_rate = t.copy(), x.copy(), rate.copy()
    dirty_x[120], dirty_rate[200], dirty_t[310] = math.nan, math.inf, math.nan
    dirty = make()
    got = np.array([dirty.update(*sample) for sample in zip(dirty_t, dirty_x, dirty_rate)])
    skipped = [120, 310] + ([200] if isinstance(dirty, amplitude.EnergyEnvelope) else [])
    assert dirty.skipped == len(skipped)            # peak and rms do not use the rate
    for i in skipped:
        assert got[i] == got[i - 1]
    keep = np.ones(t.size, dtype=bool)
    keep[skipped] = False
    clean = make()
    expected = [clean.update(*sample) for sample in zip(t[keep], x[keep], rate[keep])]
    assert np.array_equal(got[keep], expected)


def test_energy_update_many_skips_non_finite_samples():
    estimator = amplitude.EnergyEnvelope(1.0, 'linear')
    values = estimator.update_many([0.0, 0.1, 0.2, 0.3], [math.nan, 0.5, math.nan, 0.0],
                                   [0.0, 0.0, 0.0, math.inf])
    assert math.isnan(values[0]) and list(values[1:]) == [0.5, 0.5, 0.5]
    assert estimator.skipped == 3 and estimator.value == 0.5


def test_reset_restarts_from_nothing():
    t, x, rate = sine(0.9, 6.0)
    for estimator in (amplitude.PeakEnvelope(1.0), amplitude.RmsEnvelope(1.0),
                      amplitude.EnergyEnvelope(2.0)):
        first = estimator.update_many(t, x, rate)
        estimator.update(t[-1] + 1.0, math.nan, 0.0)
        estimator.reset()
        assert math.isnan(estimator.value) and estimator.skipped == 0
        assert not estimator.ready
        assert np.array_equal(estimator.update_many(t, x, rate), first)


@pytest.mark.parametrize('window', [0.0, -1.0, math.nan, math.inf, 'long'])
def test_invalid_window_is_rejected_naming_the_value(window):
    for estimator_type in (amplitude.PeakEnvelope, amplitude.RmsEnvelope):
        with pytest.raises(ValueError, match=f'window.*{window!r}'):
            estimator_type(window)
    with pytest.raises(ValueError, match=f'window.*{window!r}'):
        amplitude.peak_envelope([0.0, 1.0], [0.0, 1.0], window)


def test_invalid_arguments_are_rejected_naming_the_value():
    cases = [
        (lambda: amplitude.PeakEnvelope(1.0, max_samples=0), 'max_samples.*0'),
        (lambda: amplitude.RmsEnvelope(1.0, max_samples=2.5), 'max_samples.*2.5'),
        (lambda: amplitude.EnergyEnvelope(0.0), 'omega0.*0.0'),
        (lambda: amplitude.EnergyEnvelope(1.0, model='spring'), "model.*'spring'"),
        (lambda: amplitude.EnergyEnvelope(1.0).update_many([0.0], [0.0]), 'rate=None'),
        (lambda: amplitude.energy_amplitude(0.1, 0.0, math.nan), 'omega0.*nan'),
        (lambda: amplitude.peak_envelope([0.0, 1.0], [0.0, math.inf], 1.0), r'x\[1\] = inf'),
        (lambda: amplitude.peak_envelope([0.0, 2.0, 1.0], [0.0] * 3, 1.0), r't\[2\] = 1.0'),
        (lambda: amplitude.rms([0.0, 1.0], [0.0]), 'same length'),
        (lambda: amplitude.rms([0.0], [0.0]), 'at least 2'),
        (lambda: amplitude.rms([0.0, 1.0], [0.0, 1.0], t_start=5.0), 't_start = 5.0'),
        (lambda: amplitude.steady_amplitude([0.0, 1.0], [0.0, 1.0]), 'period=None'),
        (lambda: amplitude.steady_amplitude([0.0, 1.0], [0.0, 1.0], period=1.0,
                                            t_start=0.0), 'either'),
        (lambda: amplitude.steady_amplitude([0.0, 1.0], [0.0, 1.0], period=1.0, periods=3),
         'shorter than periods \\* period = 3.0'),
        (lambda: amplitude.steady_amplitude([0.0, 1.0], [0.0, 1.0], period=0.1,
                                            method='mean'), "'mean'"),
        (lambda: amplitude.hilbert_envelope([0.0, math.nan]), r'x\[1\] = nan'),
        (lambda: amplitude.hilbert_envelope([]), 'shape'),
    ]
    for call, message in cases:
        with pytest.raises(ValueError, match=message):
            call()


def test_time_going_back_is_rejected_naming_both_times():
    estimator = amplitude.PeakEnvelope(1.0)
    estimator.update(2.0, 0.1)
    estimator.update(2.0, 0.2)              # a repeated time is accepted
    with pytest.raises(ValueError, match='t = 1.5 s.*2.0 s'):
        estimator.update(1.5, 0.1)


# Offline functions ----------------------------------------------------------------------

def test_offline_peak_envelope_matches_brute_force_and_the_streaming_estimator():
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.choice([0.0, 0.01, 0.013, 0.05], size=700))   # with repeated times
    x = rng.standard_normal(t.size)
    for window in (0.01, 0.07, 0.5, 3.0, 100.0):
        horizon = window * (1.0 - 1e-9)
        brute = np.array([np.max(np.abs(x[:i + 1][t[i] - t[:i + 1] < horizon]))
                          for i in range(t.size)])
        assert np.array_equal(amplitude.peak_envelope(t, x, window), brute)
        assert np.array_equal(amplitude.PeakEnvelope(window).update_many(t, x), brute)


@pytest.mark.parametrize('f', [0.37, 1.3])
def test_steady_amplitude_uses_the_end_of_the_record(f):
    amp = 0.2
    t, x, _ = sine(f, 30.0 / f, amp)
    x = x + np.where(t < 20.0 / f, 0.3 * np.sin(7.0 * t), 0.0)             # transient
    lower = amp * math.cos(math.pi * f / FS) - 1e-12
    for method in ('max_abs', 'half_range'):
        value = amplitude.steady_amplitude(t, x, period=1.0 / f, periods=3, method=method)
        assert lower <= value <= amp + 1e-12
        value = amplitude.steady_amplitude(t, x, t_start=25.0 / f, method=method)
        assert lower <= value <= amp + 1e-12
    assert amplitude.steady_amplitude(t, x, period=1.0 / f, periods=25) > amp + 0.1
    offset = amplitude.steady_amplitude(t, x + 0.05, period=1.0 / f, method='half_range')
    assert lower <= offset <= amp + 1e-12


def test_rms_is_exact_for_whole_periods():
    t, x, _ = sine(0.5, 8.0 + 1.0 / FS, 0.3)                       # t from 0 to 8 s
    assert amplitude.rms(t, x) == pytest.approx(0.3 / math.sqrt(2.0), rel=1e-12)
    assert amplitude.steady_amplitude(t, x, period=2.0, periods=2, method='rms') == (
        pytest.approx(0.3, rel=1e-12))
    assert amplitude.rms(t, np.full(t.size, -2.0), t_start=3.0) == pytest.approx(2.0)


def test_hilbert_envelope_is_exact_for_whole_periods():
    t = np.arange(2000) / FS                                        # 20 s
    carrier = np.sin(2.0 * math.pi * 1.5 * t + 0.4)
    assert np.max(np.abs(amplitude.hilbert_envelope(0.2 * carrier) - 0.2)) < 1e-12
    modulation = 1.0 + 0.5 * np.cos(2.0 * math.pi * 0.1 * t)      # spectra apart: Bedrosian
    assert np.max(np.abs(amplitude.hilbert_envelope(modulation * carrier)
                         - modulation)) < 1e-12


def test_hilbert_end_effects_decay_as_derived():
    # The periodic extension jumps by J <= 2 A; its leakage at distance d from an end is
    # about J / (pi omega d): at most A / (pi**2 k) at k periods from either end.
    rng = np.random.default_rng(11)
    for _ in range(40):
        f, phase, periods = rng.uniform(0.1, 5.0), rng.uniform(0.0, 6.3), rng.uniform(8, 20)
        t = np.arange(int(periods / f * FS)) / FS
        envelope = amplitude.hilbert_envelope(np.sin(2.0 * math.pi * f * t + phase))
        for k in (1, 2, 3):
            inner = (t >= k / f) & (t <= t[-1] - k / f)
            assert np.max(np.abs(envelope[inner] - 1.0)) <= 1.0 / (math.pi ** 2 * k)


@pytest.mark.parametrize('n', [1, 2, 7, 64])
def test_hilbert_envelope_matches_scipy(n):
    signal = pytest.importorskip('scipy.signal')
    x = np.random.default_rng(n).standard_normal(n)
    assert np.allclose(amplitude.hilbert_envelope(x), np.abs(signal.hilbert(x)),
                       rtol=0.0, atol=1e-12)


def test_hermite_peak_on_arrays_and_on_floats_agree():
    """The array peak finder and its float fast path share the interpolant."""
    omega, h = 2.0 * math.pi, 0.1
    starts = np.linspace(0.16, 0.25, 7)         # every step holds the crest at t = 0.25
    ta, tb = starts, starts + h
    args = (np.sin(omega * ta), omega * np.cos(omega * ta), np.sin(omega * tb),
            omega * np.cos(omega * tb))
    peaks = amplitude.hermite_peak(*args, h)
    floats = [amplitude.hermite_peak_float(*(float(a[i]) for a in args), h)
              for i in range(starts.size)]
    np.testing.assert_allclose(peaks, floats, rtol=1e-15)
    assert np.all(np.abs(peaks - 1.0) < 2e-3)
    # Exact for a cubic: p(s) = s - s^3 on [0, 1] peaks at s = 1/sqrt(3).
    exact = 2.0 / (3.0 * math.sqrt(3.0))
    cubic = amplitude.hermite_peak_float(0.0, 1.0, 0.0, -2.0, 1.0)
    assert cubic == pytest.approx(exact, rel=1e-12)
    assert amplitude.hermite_peak(np.array(0.0), np.array(1.0), np.array(0.0),
                                  np.array(-2.0), 1.0) == pytest.approx(exact, rel=1e-12)
