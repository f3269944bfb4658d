"""
The studies beyond the paper: damping conventions, broadband excitation, a design chart.

Each function returns a :class:`~crane_absorber.report.settings.Section` with its figures and
the data :mod:`crane_absorber.report.markdown` writes into ``beyond_the_paper.md``:

- :func:`conventions`: relative (hub bearing) against absolute (the paper's) absorber damping,
  for the tri-pendulum and the absorber below the payload;
- :func:`broadband_section`: the realistic crane under a wind gust and a sea state, Monte
  Carlo on the batch integrator against the linear spectral prediction, and where that
  prediction stops holding;
- :func:`design_section`: the design chart, frozen against retuned over the cable length.
"""

import math
import time

from crane_absorber import model, tuning
from crane_absorber.errors import DivergenceError
from crane_absorber.report import runs
from crane_absorber.report.paper_cable_below import case2
from crane_absorber.report.settings import case_name, DEG, Section
from crane_absorber.studies import broadband
from crane_absorber.studies import design
import numpy as np

BROADBAND_SEED = 20210556
"""Seed of the Monte Carlo of both spectra."""

INTENSITY_SEED = 7
"""Seed of the Monte Carlo of the intensity sweep."""

CRANE_NAMES = ('payload alone', 'tri-pendulum (H-inf)')
"""The two cranes of the broadband study."""


# --------------------------------------------------------------------------------------------
# Relative against absolute damping


def convention_row(name, mode, result, comparison):
    """Return the table row of one case and damping convention (degrees)."""
    opt, dh = result.optimal, result.den_hartog
    return {'case': name, 'mode': mode,
            'dh_peak_deg': dh.performance.payload_peak * DEG,
            'dh_d2': dh.groups['d2'],
            'opt_geometry': opt.groups.get('gamma', opt.groups.get('eta')),
            'opt_d2': opt.groups['d2'],
            'opt_peak_deg': opt.performance.payload_peak * DEG,
            'opt_stroke_deg': opt.performance.relative_peak * DEG,
            'critical_d2': result.critical_d2,
            'gust_rms_deg': result.rms_optimal.payload_rms * DEG,
            'baseline_peak_deg': comparison.baseline_peak * DEG,
            'baseline_rms_deg': comparison.baseline_rms * DEG}


def conventions(settings, figures):
    """Return the comparison of the absolute and relative absorber damping conventions."""
    sec = Section('conventions')
    compared = {f'{case_name("tri_pendulum")} (mu 0.05, eta 10)':
                tuning.corrected_den_hartog(0.05, 10.0).crane,
                f'{case_name("below")} (mu 0.05, eta 1)': case2(0.05, 1.0, 0.1)[0]}
    panels, table = [], []
    d2 = np.geomspace(0.005, 1.0, 12 if settings.quick else 40)
    for name, crane in compared.items():
        comp = design.damping_conventions(crane, d2_values=d2)
        curves = []
        for mode, color in (('absolute', 'tab:blue'), ('relative', 'tab:red')):
            r = comp.results[mode]
            curves.append({'x': r.d2, 'y': r.payload_peak * DEG, 'color': color,
                           'label': f'{mode}: payload'})
            curves.append({'x': r.d2, 'y': r.stroke_peak * DEG / 10.0, 'color': color,
                           'style': '--', 'label': f'{mode}: stroke / 10'})
            table.append(convention_row(name, mode, r, comp))
        panels.append({'title': name, 'curves': curves, 'logx': True,
                       'xlabel': 'd2 = c2/(J Omega)', 'ylabel': 'band peak, deg (f1 = 0.002)',
                       'hlines': [(comp.baseline_peak * DEG, 'payload alone', 'k')]})
    path = runs.plots().line_figure(panels, figures / 'beyond_damping_conventions.png',
                                    title='Absolute (paper) against relative (hub bearing) '
                                    'absorber damping, Den Hartog geometry')
    sec.figures.append(path)
    sec.data['table'] = table
    return sec


# --------------------------------------------------------------------------------------------
# Broadband excitation


def realistic_crane():
    """
    Return the live node's default payload and absorber size, H-infinity tuned.

    5000 kg payload on 20 m, tri-pendulum 3 x 300 kg, h2 = 2 m, relative damping, with the
    payload alone damped at zeta = 0.025 (the node's config/default.yaml: about 0.01).
    """
    payload = model.Payload(5000.0, 20.0, design.payload_damping(5000.0, 20.0, 0.025))
    crane = model.Crane(payload, model.TriPendulum(300.0, 2.79, 2.0, 180.0, 'relative'))
    return tuning.hinf_optimum(crane).crane


def spectrum_study(cranes, spectrum, settings):
    """
    Return the Monte Carlo of ``cranes`` under ``spectrum`` against the linear prediction.

    Returns
    -------
    result : dict
        The rows (crane, output, linear and Monte Carlo RMS in degrees, z) and the payload
        reductions, as the report's data.
    mc : broadband.MonteCarlo
        The run (for its first realisation's history).

    """
    band = broadband.default_band(cranes[1])
    begin = time.perf_counter()
    mc = broadband.monte_carlo(cranes, spectrum, duration=settings.mc_duration,
                               count=settings.mc_count, seed=BROADBAND_SEED,
                               amplitudes='rayleigh', band=band, keep_history=1,
                               executor=settings.executor)
    mc_seconds = time.perf_counter() - begin
    lin = [broadband.spectral_response(c, spectrum, band) for c in cranes]
    rows = []
    for i, name in enumerate(CRANE_NAMES):
        for output in (('payload',) if i == 0 else broadband.OUTPUTS):
            pred = lin[i].rms(output)
            got = float(mc.rms(output)[i])
            err = float(mc.rms_error(output)[i])
            rows.append({'crane': name, 'output': output, 'linear_deg': pred * DEG,
                         'mc_deg': got * DEG, 'mc_error_deg': err * DEG,
                         'z': (got - pred) / err if err > 0 else math.nan})
    ratio = mc.payload_mean_square[0] / mc.payload_mean_square[1]
    reduction_mc = math.sqrt(float(np.mean(mc.payload_mean_square[0]))
                             / float(np.mean(mc.payload_mean_square[1])))
    result = {'spectrum': spectrum.describe(), 'band': band, 'rows': rows,
              'reduction_linear': lin[0].payload_rms / lin[1].payload_rms,
              'reduction_mc': reduction_mc,
              'reduction_spread': float(np.std(np.sqrt(ratio))),
              'duration_s': mc.duration, 'count': mc.count, 'step_s': mc.step,
              'seconds': mc_seconds}
    return result, mc


def spectrum_panels(cranes, spectrum, band, mc, label):
    """Return the response spectra panel and the one-realisation panel of one input."""
    crane = cranes[1]
    w = np.geomspace(band[0], band[1], 600)
    curves = []
    for c, name, color in zip(cranes, CRANE_NAMES, ('k', 'tab:blue')):
        lm = broadband.input_model(c, spectrum.input)
        h = broadband.receptances(lm, w)
        curves.append({'x': w, 'y': np.abs(h[0]) ** 2 * spectrum.density(w) * DEG ** 2,
                       'label': f'{name}: payload', 'color': color})
    lm = broadband.input_model(crane, spectrum.input)
    curves.append({'x': w, 'y': np.abs(broadband.receptances(lm, w)[2]) ** 2
                   * spectrum.density(w) * DEG ** 2, 'label': 'absorber stroke',
                   'color': 'tab:orange', 'style': '--'})
    title = ('Davenport gust, U10 = 15 m/s, Cd A = 10 m^2' if label == 'gust' else
             'JONSWAP Hs = 2 m, Tp = 8 s, boom tip 0.1 m/m')
    top = max(float(np.nanmax(c['y'])) for c in curves)
    t = mc.history_t
    keep = t <= min(t[-1], 600.0)
    return [{'title': title, 'curves': curves, 'logx': True, 'logy': True,
             'xlabel': 'omega, rad/s', 'ylabel': 'response PSD, deg^2 s/rad',
             'ylim': (top * 1e-7, top * 3.0)},
            {'title': f'{label}: one realisation (Monte Carlo, nonlinear)',
             'curves': [{'x': t[keep], 'y': mc.history[i, 0, 0][keep] * DEG,
                         'label': n, 'color': col, 'width': 0.8}
                        for i, (n, col) in enumerate(zip(CRANE_NAMES, ('k', 'tab:blue')))],
             'xlabel': 't, s', 'ylabel': 'payload swing, deg'}]


def intensity_sweep(crane, gust, settings):
    """
    Return the Monte Carlo over the linear RMS of ``crane`` under a scaled ``gust``.

    The scales of the settings, in order, until the integration diverges; the data of the
    report (scales, payload and stroke ratios, linear RMS at scale 1 in degrees).
    """
    ok_scales, ratio_p, ratio_s = [], [], []
    lin = broadband.spectral_response(crane, gust)
    for scale in np.array(settings.mc_scales):
        try:
            mc = broadband.monte_carlo(crane, gust, duration=settings.mc_duration / 2,
                                       count=max(2, settings.mc_count // 4),
                                       seed=INTENSITY_SEED, scales=[scale], settle=0.0,
                                       executor=settings.executor)
        except DivergenceError:
            break
        ok_scales.append(float(scale))
        ratio_p.append(float(mc.rms('payload')[0]) / (scale * lin.payload_rms))
        ratio_s.append(float(mc.rms('relative')[0]) / (scale * lin.relative_rms))
    return {'scales': ok_scales, 'payload': ratio_p, 'stroke': ratio_s,
            'linear_payload_deg': lin.payload_rms * DEG,
            'linear_stroke_deg': lin.relative_rms * DEG}


def broadband_section(settings, figures):
    """Return the broadband study: gust and sea state, and the intensity sweep."""
    sec = Section('broadband')
    crane = realistic_crane()
    cranes = [crane.baseline(), crane]
    gust = broadband.DavenportGust(15.0, 10.0)
    sea = broadband.JonswapSea(2.0, 8.0, motion_gain=0.1)
    results, psd_panels = {}, []
    for label, spectrum in (('gust', gust), ('sea', sea)):
        results[label], mc = spectrum_study(cranes, spectrum, settings)
        psd_panels += spectrum_panels(cranes, spectrum, results[label]['band'], mc, label)
    plots = runs.plots()
    path = plots.line_figure(psd_panels, figures / 'beyond_broadband.png',
                             title='Broadband response: linear spectra and Monte Carlo')
    sec.figures.append(path)
    # Intensity sweep: where the linear prediction stops holding.
    intensity = intensity_sweep(crane, gust, settings)
    panels = [{'title': 'Monte Carlo / linear RMS under a scaled gust (tri-pendulum)',
               'curves': [{'x': intensity['scales'], 'y': intensity['payload'],
                           'label': 'payload', 'marker': 'o', 'style': '-',
                           'color': 'tab:blue'},
                          {'x': intensity['scales'], 'y': intensity['stroke'],
                           'label': 'absorber stroke', 'marker': 's', 'style': '-',
                           'color': 'tab:orange'}],
               'xlabel': 'gust intensity factor (force x factor)', 'ylabel': 'ratio',
               'logx': True, 'hlines': [(1.0, None, 'k')]}]
    path = plots.line_figure(panels, figures / 'beyond_broadband_intensity.png', ncols=1)
    sec.figures.append(path)
    sec.data.update(results=results, intensity=intensity, crane=describe_crane(crane))
    return sec


def describe_crane(crane):
    """Return the tri-pendulum crane's SI values and groups, for the JSON and the text."""
    g = crane.groups()
    a = crane.absorber
    return {'payload_mass_kg': crane.payload.mass, 'cable_length_m': crane.payload.cable_length,
            'payload_damping_Nms': crane.payload.damping, 'arm_mass_kg': a.arm_mass,
            'h1_m': a.arm_length, 'h2_m': a.side_arm_length, 'c2_Nms': a.damping,
            'damping_mode': a.damping_mode, 'mu': g['mu'], 'gamma': g['gamma'],
            'eta': g['eta'], 'd2': g['d2']}


# --------------------------------------------------------------------------------------------
# Design chart


def chart_curves(chart, lengths, j):
    """Return the peak, gust-RMS and arm-length curves of size ``j`` of the design chart."""
    curves_peak, curves_rms, curves_geom = [], [], []
    for i, mass in enumerate(chart.absorber_masses):
        p = chart.points[i][j]
        col = runs.COLORS[i % len(runs.COLORS)]
        for curve, style in ((p.retuned, '-'), (p.frozen, '--')):
            label = (f'{mass:g} kg retuned' if curve.strategy == 'retuned'
                     else f'{mass:g} kg frozen at {curve.design_length:.1f} m')
            curves_peak.append({'x': lengths, 'y': curve.peak_reduction, 'color': col,
                                'style': style, 'label': label})
            curves_rms.append({'x': lengths, 'y': curve.rms_reduction, 'color': col,
                               'style': style, 'label': label})
        curves_geom.append({'x': lengths, 'y': p.retuned.geometry, 'color': col,
                            'label': f'{mass:g} kg: h1 (h2 = {p.side_arm_length:.2f} m)'})
    return curves_peak, curves_rms, curves_geom


def design_section(settings, figures):
    """Return the design chart of a 5 t payload: frozen against retuned, 10-60 m."""
    sec = Section('design')
    lengths = np.geomspace(10.0, 60.0, settings.design_lengths)
    chart = design.design_chart(5000.0, lengths, settings.design_masses, settings.design_sizes,
                                executor=settings.executor)
    j = len(settings.design_sizes) // 2
    curves_peak, curves_rms, curves_geom = chart_curves(chart, lengths, j)
    size = chart.sizes[j]
    common = {'xlabel': 'cable length, m', 'logx': True, 'minor_labels': True}
    reduction = 'payload alone / with absorber'
    panels = [dict(common, title=f'harmonic peak reduction, size h1 <= {size:g} m',
                   curves=curves_peak, ylabel=reduction),
              dict(common, title='gust RMS reduction (Davenport 15 m/s)', curves=curves_rms,
                   ylabel=reduction),
              dict(common, title='retuned arm length h1', curves=curves_geom, ylabel='h1, m')]
    worst_r = chart.worst('retuned', 'peak')
    worst_f = chart.worst('frozen', 'peak')
    plots = runs.plots()
    path = plots.line_figure(panels, figures / 'beyond_design_chart.png', ncols=3,
                             width=5.0, title='Design chart: 5 t payload, tri-pendulum, '
                             'cable 10-60 m, payload damping ratio 2.5 %, relative damper')
    sec.figures.append(path)
    if worst_r.size > 1:
        panels = [{'title': f'{strategy}: worst peak reduction over 10-60 m',
                   'x': chart.sizes, 'y': chart.absorber_masses, 'z': w, 'log': False,
                   'xlabel': r'size $h_1$ allowed, m', 'ylabel': 'absorber mass, kg',
                   'zlabel': 'reduction (one scale: compare the two)', 'levels': 12,
                   'share': 'reduction'}
                  for strategy, w in (('retuned', worst_r), ('frozen', worst_f))]
        path = plots.map_figure(panels, figures / 'beyond_design_worst.png')
        sec.figures.append(path)
    sec.data.update(chart=chart.to_dict(), worst_retuned=worst_r.tolist(),
                    worst_frozen=worst_f.tolist(),
                    worst_retuned_rms=chart.worst('retuned', 'rms').tolist(),
                    worst_frozen_rms=chart.worst('frozen', 'rms').tolist())
    sec.data['chart_object'] = chart
    return sec
