"""
:func:`identify`: modes, harmonics, cable length and the two-mode estimate of one record.

The steps: :func:`~crane_absorber.identification.record.prepare` (the checks; resampling
when the sampling is not uniform); decimation to about :data:`SAMPLES_PER_PERIOD` samples
per period of the highest spectral peak (``scipy.signal.decimate``, an order-8 Chebyshev
anti-alias filter run forwards and backwards, in stages of at most 10); the forced
harmonics found and subtracted (:mod:`~crane_absorber.identification.harmonics`); the method
chosen; the modes; the cable length of the dominant mode; the two-mode estimate.

``method='auto'`` chooses the free-decay fit when the envelope (the RMS over each period of
the dominant sway) falls after its peak steadily (Spearman rank correlation with time at most
:data:`DECAY_RANK`) to at most :data:`DECAY_DROP` of the peak and stays below that for the
rest of the record: a decay after a stop, a push, or at the start. It also chooses it when
the envelope from its largest value on is *smooth*: its logarithm departs from a straight line
(an exponential decay, however slow) by an RMS of at most :data:`SMOOTH_LOG` over at least
:data:`SMOOTH_PERIODS` periods, as a lightly damped free swing's does while it barely decays.
A randomly excited sway's envelope fluctuates instead (Rayleigh-like: its logarithm spreads by
about 0.5 once the record is longer than the decay time 1 / (zeta omega)). Otherwise, when
the sway keeps being excited (wind, operation), it fits a free decay to the whole record and
keeps it when the fit leaves noise only (modes that beat and barely decay), else it chooses
SSI-cov. A free-decay fit whose residual still holds a line at the mode with
:data:`RESIDUAL_SHARE` of the variance is refused for SSI in every case.
"""

import math

from crane_absorber.errors import IdentificationError, shown
from crane_absorber.identification import free_decay, harmonics, pendulum, ssi
from crane_absorber.identification.record import (dominant_peak, lines, PEAK_TO_FLOOR,
                                                  prepare, Prepared, welch)
from crane_absorber.identification.results import Identification
import numpy as np
import scipy.signal
import scipy.stats

METHODS = ('auto', 'free_decay', 'ssi')
SAMPLES_PER_PERIOD = 8
"""Least samples per period of the highest spectral peak kept by the decimation."""
DECAY_RANK = -0.7
DECAY_DROP = 0.5
SMOOTH_LOG = 0.05
"""Largest RMS of the log envelope about its straight line for a smooth (free) envelope."""
SMOOTH_PERIODS = 10
"""Fewest periods the smooth-envelope rule judges an envelope over."""
RESIDUAL_SHARE = 0.02
"""Least share of the variance a free-decay fit leaves, in a line at the mode, for 'auto' to
take the sway as randomly excited (and use SSI) after all.
"""
LINE_SHARE = 1e-3
"""A spectral peak counts for the band when its PSD is at least this share of the largest."""
GRAVITY = 9.81
ROW_PERIODS = 6.0
"""SSI block rows: this many periods of the slowest spectral line."""


def _lines(freq, psd, share=LINE_SHARE):
    """Frequencies of the spectral lines above ``share`` of the largest."""
    return freq[lines(freq, psd, PEAK_TO_FLOOR, share)]


def _decimate(t, y, rate, top, notes):
    """Decimate to at least SAMPLES_PER_PERIOD samples per period of ``top`` Hz."""
    factor = int(rate // (SAMPLES_PER_PERIOD * top))
    if factor < 2:
        return t, y, rate
    done = 1
    while factor // done >= 2:
        q = min(10, factor // done)
        y = scipy.signal.decimate(y, q, ftype='iir', zero_phase=True)
        done *= q
    notes.append(f'decimated by {done} to {rate / done:.6g} Hz (anti-alias filter: '
                 f'Chebyshev order 8, zero phase) for a highest line at {top:.4g} Hz')
    return t[0] + np.arange(len(y)) * done / rate, y, rate / done


def _envelope(y, rate, dominant):
    """RMS over each whole period of the dominant sway, and the samples per period."""
    win = max(2, int(round(rate / dominant)))
    m = len(y) // win
    return np.sqrt(np.mean((y[:m * win] - y.mean()).reshape(m, win) ** 2, axis=1)), win


def decay_span(y, rate, dominant):
    """
    Return ``(start, stop, why)`` samples of a free decay in ``y``, or ``(None, None, why)``.

    See the module docstring for the criterion.
    """
    env, win = _envelope(y, rate, dominant)
    if len(env) < 5:
        return None, None, f'only {len(env)} periods to follow the envelope over'
    # The last period within 10 % of the largest: where a steady forcing stopped, or past
    # the first beat of two modes; a decay from the first periods on is fitted from 0.
    peak = int(np.flatnonzero(env >= 0.9 * env.max())[-1])
    if peak <= 2 and env[0] >= 0.5 * env.max():
        peak = 0
    after = env[peak:]
    below = np.flatnonzero(after < 0.05 * after[0])
    end = int(below[0]) + 1 if len(below) else len(after)
    span = after[:end]
    rank = scipy.stats.spearmanr(np.arange(len(span)), span)[0] if len(span) >= 5 else 1.0
    drop = float(span[-1] / span[0])
    later = float(after[end:].max() / after[0]) if end < len(after) else 0.0
    where = f'after its peak at t = {peak * win / rate:.4g} s'
    if len(span) >= 5 and rank <= DECAY_RANK and drop <= DECAY_DROP and later <= DECAY_DROP:
        start = 0 if peak == 0 else (peak + 1) * win
        return start, min(len(y), (peak + end) * win), (
            f'the envelope decays {where} to {drop:.2g} of it in {len(span)} periods (rank '
            f'correlation {rank:.2f}) and stays down: a free decay')
    first = int(np.argmax(env))
    smooth = env[first:]
    rough = math.inf
    if len(smooth) >= SMOOTH_PERIODS and smooth.min() > 0:
        logs = np.log(smooth)
        steps = np.arange(len(logs))
        rough = float(np.std(logs - np.polyval(np.polyfit(steps, logs, 1), steps)))
        if rough <= SMOOTH_LOG:
            return (first * win, len(y), (
                f'the envelope is smooth from t = {first * win / rate:.4g} s on (its log '
                f'departs from a straight line by an RMS of {rough:.2g} over {len(smooth)} '
                f'periods; it falls to {smooth[-1] / smooth[0]:.2g} of its start): a free '
                'swing that decays slowly'))
    return None, None, (
        f'the envelope does not decay and stay down {where} (to {drop:.2g} of it, rank '
        f'correlation {rank:.2f}, later {later:.2g}) and is not smooth (log RMS about a '
        f'straight line {rough:.2g}, above {SMOOTH_LOG:g}): a sway that keeps being excited')


def _check_options(method, max_modes, gravity, band):
    if method not in METHODS:
        raise IdentificationError(f'method = {shown(method)}: one of '
                                  + ', '.join(map(repr, METHODS)) + ' would do')
    if not isinstance(max_modes, int) or isinstance(max_modes, bool) or not 1 <= max_modes <= 8:
        raise IdentificationError(f'max_modes = {shown(max_modes)}: an integer 1 .. 8 would do')
    if not (isinstance(gravity, (int, float)) and math.isfinite(gravity) and gravity > 0):
        raise IdentificationError(f'gravity = {shown(gravity)}: a positive number (m/s^2) '
                                  'would do')
    if band is not None:
        ok = (len(band) == 2 and all(isinstance(b, (int, float)) and math.isfinite(b)
                                     for b in band) and 0 <= band[0] < band[1])
        if not ok:
            raise IdentificationError(f'band = {shown(band)}: (low, high) Hz with '
                                      '0 <= low < high would do')


def identify(record, method='auto', max_modes=2, gravity=GRAVITY, band=None,
             absorber_frequency=None, payload_frequency=None, mass_ratio=None,
             min_periods=5.0):
    """
    Identify the modes of a measured sway record.

    Parameters
    ----------
    record : Record or Prepared
        The channel (checked by :func:`prepare` unless already prepared).
    method : {'auto', 'free_decay', 'ssi'}
        The method, or the automatic choice (module docstring).
    max_modes : int
        Most modes reported.
    gravity : float
        g, m/s^2 (the cable length).
    band : (float, float), optional
        Frequencies a mode may have, Hz (default: all below 0.45 x the working rate).
    absorber_frequency, payload_frequency, mass_ratio : float, optional
        At most one: what the two-mode estimate takes as known (see
        :mod:`crane_absorber.identification.pendulum`).
    min_periods : float
        Fewest periods of the dominant sway in the record.

    Returns
    -------
    Identification

    Raises
    ------
    IdentificationError
        A record :func:`prepare` refuses, a forced harmonic only, no mode found, or an
        option outside what is allowed.

    """
    _check_options(method, max_modes, gravity, band)
    prep = record if isinstance(record, Prepared) else prepare(record, min_periods)
    notes = list(prep.notes)
    y = prep.values - np.mean(prep.values)
    freq, psd = welch(y, prep.rate)
    lines = _lines(freq, psd)
    top = band[1] if band is not None else float(lines.max()) if len(lines) else \
        prep.dominant_frequency
    t, y, rate = _decimate(prep.time, y, prep.rate, top, notes)
    freq, psd = welch(y, rate)
    found, rest = harmonics.detect(t, y, freq, psd, PEAK_TO_FLOOR)
    if found:
        notes.append('forced harmonic(s) at ' + ', '.join(f'{h.frequency:.5g} Hz'
                                                          for h in found)
                     + ' subtracted before the modes were identified')
        dominant, ratio = dominant_peak(*welch(rest, rate), low=1.0 / prep.duration)
        if ratio < PEAK_TO_FLOOR:
            raise IdentificationError(
                f'{prep.label}: only a forced harmonic (' + ', '.join(
                    f'{h.frequency:.5g} Hz, amplitude {h.amplitude:.4g} {prep.units}'
                    for h in found) + '): steady amplitude and phase, no free sway left to '
                'identify a mode from; a record with a free decay (after a stop or a '
                'push) or with broadband excitation (wind) would do')
    else:
        dominant = prep.dominant_frequency
    lo, hi = band if band is not None else (0.0, 0.45 * rate)
    start, stop, why = decay_span(rest, rate, dominant)
    auto = method == 'auto'
    if auto:
        method = 'free_decay' if start is not None else 'ssi'
        reason = 'auto: ' + why
    else:
        reason = 'asked for'
    fit = stabilisation = None
    if auto and start is None:
        # Neither envelope rule: modes that beat and barely decay still fit as free ones.
        refits = []
        modes, model = _free_decay(t, rest, rate, max_modes, refits)
        if modes and _still_excited(rest, model, rate, modes) is None:
            method, start, stop = 'free_decay', 0, len(rest)
            reason += ('; but a free-decay fit of the whole record leaves no line at the mode '
                       '(noise only): a free swing of beating modes')
    if method == 'free_decay':
        if start is None:
            start, stop = 0, len(rest)
        span = slice(start, stop)
        refits = []
        modes, model = _free_decay(t[span], rest[span], rate, max_modes, refits)
        excited = _still_excited(rest[span], model, rate, modes) if auto and modes else None
        if excited:
            method, reason = 'ssi', f'{reason}; but {excited}: SSI instead'
        else:
            notes += refits
            if start > 0:
                notes.append(f'the free decay is fitted from t = {t[start]:.6g} s (the '
                             'envelope peak); the samples before it are not used')
            fit = {'time': t[span], 'values': rest[span], 'model': model}
    if method == 'ssi':
        rest_lines = _lines(*welch(rest, rate), share=1e-2)
        low_line = float(rest_lines.min()) if len(rest_lines) else dominant
        # Block rows: correlations over 6 periods of the slowest line (fewer split a weak
        # mode, more add noise), at least 20 and at most 300.
        rows = int(min(300, max(20, math.ceil(ROW_PERIODS * rate / low_line))))
        modes, stabilisation = ssi.identify(rest, rate, max_modes,
                                            band=(max(lo, 0.25 * low_line), hi), rows=rows)
    kept = [m for m in modes if lo <= m.frequency <= hi and not any(
        abs(m.frequency - h.frequency) <= 0.01 * h.frequency for h in found)]
    if len(kept) < len(modes):
        notes.append(f'{len(modes) - len(kept)} pole(s) outside the band or at a harmonic '
                     'left out')
    if not kept:
        raise IdentificationError(f'{prep.label}: no mode found by {method} (dominant line '
                                  f'{dominant:.4g} Hz); a longer record, or the other '
                                  'method, would do')
    kept.sort(key=lambda m: -m.amplitude)
    length = pendulum.cable_length(kept[0], _swing(kept[0], method, fit, prep), gravity)
    pair = None
    if len(kept) >= 2:
        pair = pendulum.two_mode(kept, gravity, absorber_frequency, payload_frequency,
                                 mass_ratio)
        if pair is None:
            notes.append('two modes, but the given absorber_frequency / payload_frequency / '
                         'mass_ratio is not between what they allow: no two-mode estimate')
    return Identification(kept, found, length, pair, method, reason, notes, rate,
                          {'frequency': freq, 'psd': psd}, stabilisation, fit)


def _free_decay(t, y, rate, max_modes, notes):
    """Fit the free decay; fewer modes while two are closer than the span resolves."""
    modes, model = free_decay.fit(t, y, rate, max_modes)
    resolution = 1.0 / (t[-1] - t[0])
    while len(modes) >= 2 and _unresolved(modes, resolution):
        notes.append(f'{len(modes)} modes within {resolution:.3g} Hz (1 / the '
                     'fitted span) of each other cannot be told apart in this record (a '
                     'frequency that drifts with the amplitude, or one mode split): fitted '
                     f'again with {len(modes) - 1}')
        modes, model = free_decay.fit(t, y, rate, len(modes) - 1)
    return modes, model


def _still_excited(y, model, rate, modes):
    """
    Return why the residual of a free-decay fit shows a sway that keeps being excited, or None.

    A free decay's residual is the sensor noise (no line at the mode); a randomly excited
    sway's holds what the decaying sinusoids cannot follow, its random amplitude and phase: a
    spectral line at the mode (at least PEAK_TO_FLOOR times the residual's median) that
    carries at least :data:`RESIDUAL_SHARE` of the span's variance.
    """
    residual = y - model
    share = float(np.var(residual) / np.var(y)) if np.var(y) > 0 else 0.0
    if share < RESIDUAL_SHARE:
        return None
    freq, psd = welch(residual, rate)
    floor = float(np.median(psd[1:]))
    k = int(np.argmin(np.abs(freq - modes[0].frequency)))
    peak = float(psd[max(k - 2, 0):k + 3].max())
    if floor > 0 and peak >= PEAK_TO_FLOOR * floor:
        return (f'the fit leaves {share:.0%} of the variance, a line at the mode '
                f'{peak / floor:.3g} times the median of its spectrum (a free decay leaves '
                'noise)')
    return None


def _unresolved(modes, resolution):
    """Return True if two of ``modes`` are closer in frequency than ``resolution`` Hz."""
    freqs = sorted(m.frequency for m in modes)
    return any(b - a < resolution for a, b in zip(freqs, freqs[1:]))


def _swing(mode, method, fit, prep):
    """Return the swing amplitude (rad) the cable length is corrected for; None for no angle."""
    if prep.to_rad is None:
        return None
    if method == 'free_decay':
        span = fit['time'][-1] - fit['time'][0]
        decay = math.exp(-2.0 * mode.damping_ratio * mode.omega * span)
        # The fit weights each sample by its squared amplitude: theta0^2 is the mean of
        # A(t)^4 over the mean of A(t)^2, A0^2 (1 + exp(-2 sigma T)) / 2.
        return mode.amplitude * prep.to_rad * math.sqrt(0.5 * (1.0 + decay))
    return mode.amplitude * prep.to_rad
