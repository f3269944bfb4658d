"""
The figure of ``identify``: the spectrum with the fitted modes and the forced harmonics.

Below it the SSI stabilisation diagram (SSI) or the free-decay fit over the record (free
decay); with a hoisting record, the identified effective length of each stretch against its
commanded one.
"""

import math

from crane_absorber.plotting import pyplot, save
import numpy as np


def _spectrum(ax, result, units):
    spectrum = result.spectrum
    freq, psd = np.asarray(spectrum.get('frequency', [])), np.asarray(spectrum.get('psd', []))
    if len(freq) > 1:
        ax.semilogy(freq[1:], np.maximum(psd[1:], 1e-300), color='0.3', lw=1.0, label='PSD')
    for k, mode in enumerate(result.modes):
        ax.axvline(mode.frequency, color=f'C{k}', lw=1.2,
                   label=f'mode {mode.frequency:.4g} Hz, zeta {mode.damping_ratio:.3g}')
        ax.axvspan(*mode.frequency_ci, color=f'C{k}', alpha=0.2)
    for h in result.harmonics:
        ax.axvline(h.frequency, color='k', ls='--', lw=1.0,
                   label=f'forced harmonic {h.frequency:.4g} Hz')
    top = max([m.frequency for m in result.modes] + [h.frequency for h in result.harmonics]
              + [0.0])
    if top > 0:
        ax.set_xlim(0.0, min(3.0 * top, freq[-1] if len(freq) else 3.0 * top))
    ax.set_xlabel('frequency [Hz]')
    ax.set_ylabel(f'PSD [{units}^2/Hz]')
    ax.set_title('spectrum, fitted modes (band: 95 % interval) and harmonics')
    ax.legend(fontsize=7, loc='upper right')


def _stabilisation(ax, result):
    st = result.stabilisation
    order, freq = np.asarray(st['order']), np.asarray(st['frequency'])
    stable = np.asarray(st['stable'], dtype=bool)
    ax.plot(freq[~stable], order[~stable], 'x', color='0.6', ms=3, label='pole')
    ax.plot(freq[stable], order[stable], 'o', color='C0', ms=3, label='stable pole')
    for k, mode in enumerate(result.modes):
        ax.axvline(mode.frequency, color=f'C{k}', lw=1.0)
    top = max([m.frequency for m in result.modes] + [0.0])
    if top > 0:
        ax.set_xlim(0.0, 3.0 * top)
    ax.set_xlabel('frequency [Hz]')
    ax.set_ylabel('model order')
    ax.set_title('SSI-cov stabilisation diagram')
    ax.legend(fontsize=7, loc='upper right')


def _fit(ax, result, units):
    fit = result.fit
    t = np.asarray(fit['time'])
    ax.plot(t, fit['values'], color='0.5', lw=0.8, label='record (mean and harmonics removed)')
    ax.plot(t, fit['model'], color='C1', lw=0.8, ls='--', label='free-decay fit')
    ax.set_xlabel('time [s]')
    ax.set_ylabel(units)
    ax.set_title('free-decay fit')
    ax.legend(fontsize=7, loc='upper right')


def _lengths(ax, segments):
    commanded = [s['commanded_length'] for s in segments]
    found = [s.get('cable_length') for s in segments]
    ci = [s.get('cable_length_ci') or (math.nan, math.nan) for s in segments]
    x = np.arange(len(segments))
    ax.plot(x, commanded, 's', color='0.3', label='commanded (hoist)')
    for i, (value, (lo, hi)) in enumerate(zip(found, ci)):
        if value is None:
            continue
        lo = value if lo is None else lo
        hi = value if hi is None else hi
        ax.errorbar([i], [value], yerr=[[value - lo], [hi - value]], fmt='o', color='C0',
                    label='identified (95 %)' if i == 0 else None)
    ax.set_xticks(x, [f'{s["start"]:.0f}-{s["end"]:.0f} s' for s in segments], fontsize=7)
    ax.set_ylabel('cable length [m]')
    ax.set_title('effective length of each stretch of constant cable length')
    ax.legend(fontsize=7)


def identification_figure(result, path, title, units='rad', segments=None):
    """
    Write the figure of one identification to ``path`` (PNG); return the path.

    ``result``: an :class:`~crane_absorber.identification.Identification`; ``segments``: the
    JSON-ready dicts of the stretches of a hoisting record (``commanded_length``,
    ``cable_length``, ``cable_length_ci``, ``start``, ``end``), or None.
    """
    plt = pyplot()
    panels = 3 if segments else 2
    figure, axes = plt.subplots(panels, 1, figsize=(8.0, 3.2 * panels))
    _spectrum(axes[0], result, units)
    if result.stabilisation is not None:
        _stabilisation(axes[1], result)
    elif result.fit is not None:
        _fit(axes[1], result, units)
    else:
        axes[1].set_axis_off()
    if segments:
        _lengths(axes[2], segments)
    figure.suptitle(title, fontsize=9)
    return save(figure, path)
