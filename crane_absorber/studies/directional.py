r"""
The payload's peak against the heading of the wind: one planar unit, two units, a spherical one.

A tri-pendulum works in its own plane only (the cage does not yaw, see
:mod:`crane_absorber.spatial.model`); wind comes from anywhere. For a horizontal harmonic force
at heading alpha on the payload, the linear response of the spatial model is
cos(alpha) H_x + sin(alpha) H_y (H_x, H_y: the receptances to a force along x and along y), and
the payload's swing amplitude is the length of its two sway angles' complex amplitudes. Its peak
over a frequency band, divided by the same peak of the payload alone (``Crane.baseline()``, the
same payload and cable damping), is the *reduction* (below 1: the absorber helps).

:func:`directional_reduction` evaluates that for any set of spatial configurations, at one or
several cable lengths (a frozen absorber detunes as the cable pays out), each configuration
and length a linear spatial map (:mod:`crane_absorber.studies.spatial_maps`) over the wind
heading and the force frequency (:class:`UnitForcePoints`: the map's chunks and execution
layer, so in process, on local workers or on a cluster alike);
:func:`design_configurations` builds the three compared at a design point: the crane's
tri-pendulum as one unit, as two orthogonal units of half the mass each (the same total
absorber mass, the same unit frequency and damping ratio), and a hanging spherical absorber of
the same total mass tuned by Den Hartog's classical rule.
"""

from dataclasses import dataclass
import math
from typing import ClassVar

from crane_absorber.errors import check_band, check_positive_int, ParameterError
from crane_absorber.model import Crane, HangingAbsorber, SideForce
from crane_absorber.spatial import linear
from crane_absorber.spatial import model as spatial_model
from crane_absorber.studies import spatial_maps
import numpy as np


@dataclass(frozen=True)
class DirectionalReduction:
    """
    Peak payload response against the wind heading (linear, per newton of force).

    Attributes
    ----------
    headings : ndarray, shape (h,)
        Wind headings, rad from the trolley axis x (the heading of the first unit's plane is
        the configuration's own).
    lengths : ndarray, shape (n,)
        Cable lengths, m.
    omega : ndarray, shape (k,)
        The frequencies searched for the peak, rad/s.
    peaks : dict of str to ndarray, shape (n, h)
        Peak payload amplitude of each configuration, rad/N.
    baseline_peak : ndarray, shape (n,)
        The same peak of the payload alone, rad/N (isotropic: one value per length).
    reduction : dict of str to ndarray, shape (n, h)
        ``peaks / baseline_peak``.

    """

    headings: np.ndarray
    lengths: np.ndarray
    omega: np.ndarray
    peaks: dict
    baseline_peak: np.ndarray
    reduction: dict

    def worst(self, name):
        """Return the largest reduction ratio over the headings, per length (shape (n,))."""
        return np.max(self.reduction[name], axis=1)


@dataclass(frozen=True)
class UnitForcePoints:
    """
    A spatial map's builder: one spatial crane under a horizontal force of 1 N.

    Called with ``force_frequency`` (rad/s) it returns ``(params, force)``: the crane as
    given (its units' headings its own) and the force at that frequency; the map's
    ``wind_heading_deg`` (and ``follower``) turn it. :meth:`spatial_batch` builds a whole
    chunk's points at once, the same numbers.
    """

    params: spatial_model.SpatialParams
    case: ClassVar[str] = ''

    def __call__(self, force_frequency):
        """Return ``(params, SideForce(1 N, force_frequency))`` of one point."""
        return self.params, SideForce(1.0, float(force_frequency), 0.0, 'horizontal')

    def spatial_batch(self, inputs, size, baseline):
        """
        Return ``(valid, reasons, params, None)`` of ``size`` points (inputs: arrays).

        As :func:`crane_absorber.studies.spatial_maps.build_spatial_points` one by one.
        """
        given = [n for n in spatial_maps.UNIT_INPUTS if n in inputs]
        if given or baseline:
            name = given[0] if given else 'baseline'
            raise ParameterError(name, inputs[name] if given else baseline,
                                 'none for a builder of spatial cranes (its units are its '
                                 'own; no payload alone to compare with)')

        def column(name, default):
            value = np.asarray(inputs.get(name, default), dtype=float)
            return np.array(np.broadcast_to(value, (size,)))

        fields = {f: np.full(size, float(v))
                  for f, v in zip(spatial_model.SpatialParams._fields, self.params)}
        fields.update(force_amplitude=np.ones(size),
                      force_frequency=column('force_frequency', math.nan),
                      force_phase=np.zeros(size), follower=column('follower', 0.0),
                      force_heading=np.radians(column('wind_heading_deg', 0.0)),
                      spherical=float(self.params.spherical),
                      moving=1.0 if self.params.moving else 0.0)
        return (np.ones(size, dtype=bool), {}, spatial_model.SpatialParams(**fields), None)


def map_peaks(params, headings, omega, executor=None):
    """
    Peak over ``omega`` of the payload amplitude for a unit force at each heading, rad/N.

    As :func:`payload_peaks`, through a linear spatial map over the wind heading and the
    force frequency (the map's execution layer: ``executor``); the payload's amplitude is
    the length of its two angles' complex amplitudes, ``hypot(payload_x, payload_y)``.
    """
    headings = np.atleast_1d(np.asarray(headings, dtype=float))
    result = spatial_maps.spatial_map(UnitForcePoints(params),
                                      ('wind_heading_deg', np.degrees(headings)),
                                      ('force_frequency', omega), method='linear',
                                      baseline=False, executor=executor)
    amplitude = np.sqrt(result.linear_payload_x ** 2 + result.linear_payload_y ** 2)
    return np.max(amplitude, axis=0)


def payload_peaks(params, headings, omega):
    """
    Peak over ``omega`` of the payload amplitude for a unit force at each heading, rad/N.

    Directly from the linearised model's receptances (:func:`map_peaks` is the same through
    a map).

    Parameters
    ----------
    params : SpatialParams
        Scalar parameters of one crane.
    headings : array_like, shape (h,)
        Force headings, rad.
    omega : array_like, shape (k,)
        Frequencies, rad/s.

    Returns
    -------
    ndarray, shape (h,)

    """
    lin = linear.linearize(params)
    hx, hy = lin.frf(omega, 0.0), lin.frf(omega, 0.5 * math.pi)
    rows = list(lin.payload_rows)
    hx, hy = hx[:, rows], hy[:, rows]                     # (k, 2) complex
    c, s = np.cos(headings), np.sin(headings)
    response = c[:, None, None] * hx[None] + s[:, None, None] * hy[None]
    amplitude = np.sqrt(np.sum(np.abs(response) ** 2, axis=-1))  # (h, k)
    return np.max(amplitude, axis=1)


def directional_reduction(configurations, baseline, headings, band, lengths=None,
                          points=2001, executor=None):
    """
    Peak payload reduction against the wind heading for several spatial configurations.

    Parameters
    ----------
    configurations : dict of str to SpatialParams
        The cranes compared (see :func:`design_configurations`).
    baseline : SpatialParams
        The payload alone.
    headings : array_like
        Wind headings, rad.
    band : (float, float)
        Frequency band searched for the peak, rad/s.
    lengths : array_like, optional
        Cable lengths, m (default: each configuration's own, which must then agree).
    points : int
        Frequencies in the band (uniform).
    executor : optional
        Where the maps' chunks run (:mod:`crane_absorber.execution`; default: here).

    Returns
    -------
    DirectionalReduction

    """
    low, high = check_band('band', band)
    points = check_positive_int('points', points, 3)
    if not configurations:
        raise ParameterError('configurations', configurations, 'at least one configuration')
    headings = np.atleast_1d(np.asarray(headings, dtype=float))
    if headings.ndim != 1 or not np.all(np.isfinite(headings)):
        raise ParameterError('headings', headings, 'finite angles, rad')
    if lengths is None:
        lengths = np.array([baseline.length])
    lengths = np.atleast_1d(np.asarray(lengths, dtype=float))
    if lengths.ndim != 1 or not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
        raise ParameterError('lengths', lengths, 'cable lengths > 0, m')
    omega = np.linspace(low, high, points)
    base = np.array([map_peaks(baseline._replace(length=float(cable)), [0.0], omega,
                               executor)[0] for cable in lengths])
    peaks = {name: np.array([map_peaks(p._replace(length=float(cable)), headings, omega,
                                       executor) for cable in lengths])
             for name, p in configurations.items()}
    reduction = {name: value / base[:, None] for name, value in peaks.items()}
    return DirectionalReduction(headings, lengths, omega, peaks, base, reduction)


def hanging_absorber_den_hartog(crane, absorber_mass):
    """
    Hang a Den Hartog-tuned (Case II) absorber of ``absorber_mass`` under the crane's payload.

    Linearised, payload and absorber are the classical two-mass absorber in horizontal
    displacement: main mass m on the stiffness (m + m_a) g / l, absorber m_a on the stiffness
    m_a g / L2, a dashpot on the relative displacement L2 th2 (an *absolute* angular damper
    c2 = c L2^2). Den Hartog: mass ratio eps = m_a / m, frequency ratio 1 / (1 + eps), damping
    ratio sqrt(3 eps / (8 (1 + eps)^3)).
    """
    m, cable = crane.payload.mass, crane.payload.cable_length
    eps = absorber_mass / m
    omega_main = math.sqrt((m + absorber_mass) * crane.gravity / (m * cable))
    omega_absorber = omega_main / (1.0 + eps)
    drop = crane.gravity / omega_absorber ** 2
    zeta = math.sqrt(3.0 * eps / (8.0 * (1.0 + eps) ** 3))
    damping = 2.0 * zeta * absorber_mass * omega_absorber * drop ** 2
    return Crane(crane.payload, HangingAbsorber(absorber_mass, drop, damping, 'absolute'),
                 crane.gravity)


def design_configurations(crane, heading=0.0):
    """
    Return the three absorbers compared at a design point, and the baseline, in space.

    Parameters
    ----------
    crane : Crane
        A crane with a ``tri_pendulum`` absorber (the design point).
    heading : float
        Heading of the (first) unit's plane, rad.

    Returns
    -------
    configurations : dict
        ``'one unit'``, ``'two units'`` (half the arm mass and half the damping each, at
        ``heading`` and ``heading + pi/2``), ``'spherical'`` (see
        :func:`hanging_absorber_den_hartog`, same total mass).
    baseline : SpatialParams
        The payload alone (``crane.baseline()``).

    """
    if not isinstance(crane, Crane) or crane.kind != 'tri_pendulum':
        raise ParameterError('crane', crane, 'a Crane with a tri_pendulum absorber')
    a = crane.absorber
    halves = crane.with_absorber(arm_mass=0.5 * a.arm_mass, damping=0.5 * a.damping)
    configurations = {
        'one unit': spatial_model.make_params(crane, heading=heading),
        'two units': spatial_model.make_params(halves, heading=heading, second_unit=True),
        'spherical': spatial_model.make_params(hanging_absorber_den_hartog(crane, a.mass)),
    }
    return configurations, spatial_model.make_params(crane.baseline())


def main():
    """Print the reduction table at the paper's Case III design point (relative damping)."""
    from crane_absorber.model import case3_from_groups
    from crane_absorber.tuning.rules import corrected_gamma

    gamma = corrected_gamma(0.05, 10.0)
    crane, _ = case3_from_groups(0.05, gamma, 10.0, d1=0.05, d2=0.08, length=20.0,
                                 damping_mode='relative')
    configurations, baseline = design_configurations(crane)
    omega = math.sqrt(crane.gravity / 20.0)
    headings = np.radians(np.arange(0.0, 91.0, 15.0))
    lengths = (15.0, 20.0, 25.0)
    result = directional_reduction(configurations, baseline, headings, (0.6 * omega,
                                                                        1.4 * omega),
                                   lengths=lengths)
    hanging = hanging_absorber_den_hartog(crane, crane.absorber.mass).absorber
    print(f'Case III design point: mu 0.05, gamma {gamma:.4f} (corrected rule), eta 10 at '
          'l1 20 m, d1 0.05, d2 0.08 (relative)')
    print(f'spherical: a hanging absorber of the same mass ({hanging.mass:.0f} kg), Den Hartog, '
          f'{hanging.length:.1f} m below the payload')
    print('payload peak / bare payload peak over 0.6...1.4 Omega1, wind heading from the '
          "unit's plane")
    print(f'{"configuration":14s} {"l, m":>5s} ' + ' '.join(f'{h:6.0f}°' for h in
                                                            np.degrees(headings)))
    for name in configurations:
        for i, length in enumerate(lengths):
            print(f'{name:14s} {length:5.0f} ' + ' '.join(f'{v:7.4f}'
                                                          for v in result.reduction[name][i]))


if __name__ == '__main__':
    main()
