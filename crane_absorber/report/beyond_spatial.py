"""
The studies beyond the paper in both horizontal axes: wind from any heading, whirling.

- :func:`directional_section`: the payload's peak reduction against the heading of the wind
  for one planar tri-pendulum, two orthogonal units of half the mass, and a hanging
  (spherical) absorber of the same mass, at the paper's Case III design point and over the
  cable length (the linear spatial model, :mod:`crane_absorber.studies.directional`);
- :func:`whirling_section`: the payload forced in one plane near resonance, nonlinear, with
  a tiny out-of-plane disturbance: where the planar swing turns into a whirl (the coupling of
  the two axes at large swing), without absorber and with one or two units.
"""

import dataclasses
from dataclasses import dataclass
import math
from typing import ClassVar

from crane_absorber.model import case3_from_groups
from crane_absorber.report import runs
from crane_absorber.report.settings import DEG, Section
from crane_absorber.studies import directional, spatial_maps
from crane_absorber.tuning.rules import corrected_gamma
import numpy as np

DESIGN = {'mu': 0.05, 'eta': 10.0, 'd1': 0.05, 'd2': 0.08, 'length': 20.0}
"""The design point: the paper's Case III groups, the corrected rule's gamma, a bearing damper."""

WHIRL_FORCES = (100.0, 200.0, 300.0, 450.0)
"""Side-force amplitudes of the whirling study, N (the quick run: the last)."""

WHIRL_RATIOS = (0.9, 0.95, 1.0, 1.03)
"""Forcing frequency / the bare pendulum frequency sqrt(g / l) of the whirling study."""

WHIRL_DISTURBANCE = 1e-3
"""Out-of-plane angle at the start, rad: what decides whether it grows or dies."""

WHIRL_THRESHOLD = 0.1
"""Final lateral / in-plane swing above which a run counts as whirling."""


def design_crane():
    """Return the Case III crane of :data:`DESIGN` and its (zero) side force."""
    gamma = corrected_gamma(DESIGN['mu'], DESIGN['eta'])
    crane, force = case3_from_groups(DESIGN['mu'], gamma, DESIGN['eta'], d1=DESIGN['d1'],
                                     d2=DESIGN['d2'], length=DESIGN['length'],
                                     damping_mode='relative')
    return crane, force, gamma


def directional_section(settings, figures):
    """Return the wind-heading study: reduction against heading and against cable length."""
    sec = Section('directional')
    crane, _, gamma = design_crane()
    configurations, baseline = directional.design_configurations(crane)
    omega = math.sqrt(crane.gravity / DESIGN['length'])
    band = (0.6 * omega, 1.4 * omega)
    headings = np.radians(np.arange(0.0, 361.0, 30.0 if settings.quick else 5.0))
    points = 201 if settings.quick else 2001
    at_design = directional.directional_reduction(configurations, baseline, headings, band,
                                                  points=points, executor=settings.executor)
    lengths = np.linspace(10.0, 30.0, 3 if settings.quick else 21)
    quarter = np.radians(np.arange(0.0, 91.0, 45.0 if settings.quick else 15.0))
    over_length = directional.directional_reduction(
        configurations, baseline, quarter, (0.3 * omega, 2.0 * omega), lengths=lengths,
        points=points, executor=settings.executor)
    colours = {'one unit': 'tab:blue', 'two units': 'tab:orange', 'spherical': 'tab:green'}
    plots = runs.plots()
    polar = [{'title': f'payload peak / bare peak at l = {DESIGN["length"]:g} m',
              'curves': [{'theta': headings, 'r': at_design.reduction[name][0],
                          'label': name, 'color': colours[name]}
                         for name in configurations], 'rmax': 1.1}]
    sec.figures.append(plots.polar_figure(polar, figures / 'beyond_wind_heading.png',
                                          title='Wind from any heading (0 deg: the '
                                                "unit's plane)"))
    panels = [{'title': 'worst heading against cable length (designed at 20 m)',
               'xlabel': 'cable length, m', 'ylabel': 'payload peak / bare peak',
               'curves': [{'x': lengths, 'y': over_length.worst(name), 'label': name,
                           'color': colours[name]} for name in configurations]}]
    sec.figures.append(plots.line_figure(panels, figures / 'beyond_wind_lengths.png', ncols=1,
                                         width=6.0))
    hanging = directional.hanging_absorber_den_hartog(crane, crane.absorber.mass).absorber
    rows = []
    for name in configurations:
        values = at_design.reduction[name][0]
        rows.append({'configuration': name, 'along': float(values[0]),
                     'diagonal': float(np.interp(math.pi / 4, headings, values)),
                     'across': float(np.interp(math.pi / 2, headings, values)),
                     'worst': float(np.max(values)), 'best': float(np.min(values)),
                     'worst_over_lengths': float(np.max(over_length.worst(name)))})
    sec.data.update(gamma=gamma, band=list(band), rows=rows,
                    hanging_length=hanging.length, hanging_mass=hanging.mass,
                    lengths=lengths.tolist(),
                    worst_by_length={n: over_length.worst(n).tolist()
                                     for n in configurations})
    return sec


@dataclass(frozen=True)
class WhirlPoints:
    """
    The whirling study's map builder: one crane under a horizontal side force along x.

    Called with ``force_amplitude`` (N) and ``frequency_ratio`` (times ``omega``) it returns
    ``(crane, force)``: ``force`` with that amplitude and frequency, horizontal.
    """

    crane: object
    force: object
    omega: float
    case: ClassVar[str] = ''

    def __call__(self, force_amplitude, frequency_ratio):
        """Return ``(crane, force)`` of one point."""
        return self.crane, dataclasses.replace(self.force, amplitude=float(force_amplitude),
                                               frequency=float(frequency_ratio * self.omega),
                                               direction='horizontal')


def whirl_runs(configurations, forces, ratios, omega, periods, step, executor=None):
    """
    Integrate every configuration at every (force, frequency ratio); return the final swings.

    Each configuration is a nonlinear spatial map (:mod:`crane_absorber.studies.
    spatial_maps`) over the frequency ratio and the force (:class:`WhirlPoints`), its points
    started at rest with the out-of-plane angle :data:`WHIRL_DISTURBANCE` and forced along x
    for ``periods`` periods of the lowest forcing frequency (the map's pacer), at about
    ``step`` s a step (a whole number of steps per shortest period). Returns ``{name:
    (along, lateral)}``, each of shape (len(forces), len(ratios)): the payload's swing along
    x and along y over each point's last fifth of ``periods`` of its own forcing period
    (the map's ``payload_x``, ``payload_y``: the crests of th1 and the asin of the cable
    direction's y component), rad. The map's chunks on ``executor`` (default: here); the
    result does not depend on it.
    """
    steps = max(1, round(2.0 * math.pi / (max(ratios) * omega) / step))
    result = {}
    for name, (crane, force, extra) in configurations.items():
        fixed = {key: float(value) for key, value in extra.items()}
        swing = spatial_maps.spatial_map(
            WhirlPoints(crane, force, omega), ('frequency_ratio', list(ratios)),
            ('force_amplitude', list(forces)), fixed, method='nonlinear', baseline=False,
            periods_settle=0.8 * periods, periods_measure=0.2 * periods,
            steps_per_period=steps, executor=executor, start='rest',
            lateral_start=WHIRL_DISTURBANCE)
        result[name] = (np.asarray(swing.payload_x), np.asarray(swing.payload_y))
    return result


def whirling_section(settings, figures):
    """Return the whirling study: in-plane forcing, the out-of-plane swing it grows."""
    sec = Section('whirling')
    crane, force, _ = design_crane()
    halves = crane.with_absorber(arm_mass=0.5 * crane.absorber.arm_mass,
                                 damping=0.5 * crane.absorber.damping)
    configurations = {'payload alone': (crane.baseline(), force, {}),
                      'one unit': (crane, force, {}),
                      'two units': (halves, force, {'second_unit': True})}
    forces = WHIRL_FORCES[-1:] if settings.quick else WHIRL_FORCES
    ratios = WHIRL_RATIOS[2:3] if settings.quick else WHIRL_RATIOS
    omega = math.sqrt(crane.gravity / DESIGN['length'])
    periods, step = (20, 0.08) if settings.quick else (100, 0.04)
    result = whirl_runs(configurations, forces, ratios, omega, periods, step,
                        executor=settings.executor)
    rows = []
    for name, (along, lateral) in result.items():
        ratio = np.where(along > 0, lateral / np.where(along > 0, along, 1.0), 0.0)
        for i, f in enumerate(forces):
            rows.append({'configuration': name, 'force': f,
                         'along_deg': [float(v * DEG) for v in along[i]],
                         'lateral_ratio': [float(v) for v in ratio[i]]})
        whirls = ratio > WHIRL_THRESHOLD
        onset = [float(forces[i]) for i in range(len(forces)) if whirls[i].any()]
        sec.data.setdefault('onset', {})[name] = onset[0] if onset else None
    plots = runs.plots()
    panels = [{'title': f'{name}: lateral / in-plane swing at the end',
               'xlabel': 'forcing frequency / sqrt(g / l)', 'ylabel': 'ratio',
               'curves': [{'x': list(ratios), 'y': [r for row in rows
                                                    if row['configuration'] == name
                                                    and row['force'] == f
                                                    for r in row['lateral_ratio']],
                           'label': f'{f:g} N', 'marker': 'o'} for f in forces],
               'ylim': (-0.05, 1.6)} for name in configurations]
    sec.figures.append(plots.line_figure(panels, figures / 'beyond_whirling.png', ncols=3,
                                         width=4.6))
    sec.data.update(forces=list(forces), ratios=list(ratios), periods=periods, step=step,
                    rows=rows,
                    threshold=WHIRL_THRESHOLD, disturbance=WHIRL_DISTURBANCE)
    return sec
