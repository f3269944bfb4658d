"""
The crane on its hoist in space: :class:`SpatialRig`, the spatial twin of the planar rig.

The same engine as :class:`~crane_absorber.live.rig.CraneRig` (hoist, baseline, absorber
geometry moving towards its retune target, the order of a sub-step), with the spatial model of
:mod:`crane_absorber.spatial` in place of the planar one: the state is
(th1, ps1, qa, qb, th1', ps1', qa', qb') (:data:`crane_absorber.spatial.model.STATE_NAMES`),
the extra force and the suspension acceleration have three components in the model's axes
(x trolley, y bridge, z down; the suspension acceleration as (a_x, a_y, a_up)), and a retuned
or moving absorber rebuilds the spatial parameters from the planar crane it gives.

The spatial model has no locked absorber: a rig asked to lock raises
:class:`~crane_absorber.errors.ParameterError` (the live settings refuse ``absorber.locked``
with ``model.spatial`` before it gets here).

The angle helpers below turn the Cardan angles into what the node reports: the swing radius
(the angle of a cable or link from the vertical) and the angles of its projections on the
vertical x-z and y-z planes.
"""

import math

from crane_absorber.errors import ParameterError
from crane_absorber.live.rig import CraneRig
from crane_absorber.spatial import integrate as spatial_integrate
from crane_absorber.spatial import model as spatial_model
from crane_absorber.spatial.pendulum import PendulumStepper


def spatial_rest_state(angle):
    """Return the spatial state at rest, tilted by ``angle`` (rad) in the x-z plane."""
    return (angle, 0.0, angle, 0.0, 0.0, 0.0, 0.0, 0.0)


def swing_radius(th, ps):
    """
    Return the angle of the direction e(th, ps) from the downward vertical, rad (0..pi).

    Equal to |th| when ps = 0 (the planar swing), independent of the swing's heading.
    """
    c = math.cos(th)
    s = math.sin(ps)
    return math.atan2(math.sqrt(math.sin(th) ** 2 + c * c * s * s), c * math.cos(ps))


def axis_angles(th, ps):
    """
    Return the angles of e(th, ps) projected on the x-z and on the y-z plane, rad.

    Model axes (y towards the bridge's +y of the model, z down). The second one is ps itself
    while the cable hangs below the suspension point; the first equals th when ps = 0. A swing
    in the vertical plane at 45 deg gives the same two angles.
    """
    return radius_and_axes(th, ps)[1:]


def radius_and_axes(th, ps):
    """
    Return ``swing_radius(th, ps)`` and ``axis_angles(th, ps)`` as (radius, x_angle, y_angle).

    The radius with the same operations as :func:`swing_radius` (bit for bit the same value,
    tested), the sines and cosines taken once; the axis angles are defined here.
    """
    c = math.cos(th)
    st = math.sin(th)
    sp = math.sin(ps)
    down = c * math.cos(ps)
    return (math.atan2(math.sqrt(st ** 2 + c * c * sp * sp), down), math.atan2(st, down),
            math.atan2(c * sp, down))


class SpatialRig(CraneRig):
    """
    A crane with absorber (and its baseline) in space on one hoist, in fixed sub-steps.

    Parameters are those of :class:`~crane_absorber.live.rig.CraneRig` (``state`` has 8
    components; ``locked`` must be False) and:

    heading : float
        Heading of the tri-pendulum unit's plane, rad from x towards the model's y.
    second_unit : bool
        A second, identical unit at ``heading + pi/2`` (tri-pendulum only).
    force_heading : float
        Heading of the side force, rad from x towards the model's y.

    """

    ZERO_INPUT = (0.0, 0.0, 0.0)

    def __init__(self, crane, force, hoist, *, heading=0.0, second_unit=False,
                 force_heading=0.0, state=spatial_rest_state(0.0), locked=False, **kwargs):
        """Build the spatial model at the hoist's length and time 0."""
        if locked:
            raise ParameterError('locked', locked, 'False: the spatial model has no locked '
                                                   'absorber')
        self.heading = heading
        self.second_unit = second_unit
        self.force_heading = force_heading
        super().__init__(crane, force, hoist, state=state, locked=False, **kwargs)

    @staticmethod
    def _new_stepper(params, state, step):
        """Return the spatial RK4 stepper of one model."""
        return spatial_integrate.Stepper(params, state, step, 0.0)

    def _new_baseline_stepper(self, params, state, step):
        """Return the payload alone's own two-coordinate stepper."""
        return PendulumStepper(params, state, step, 0.0)

    @staticmethod
    def rest_state(angle):
        """Return the spatial state at rest, tilted by ``angle`` (rad) in the x-z plane."""
        return spatial_rest_state(angle)

    def set_locked(self, locked):
        """Refuse to lock: the spatial model has no locked absorber."""
        if locked:
            raise ParameterError('absorber.locked', locked,
                                 'false with model.spatial true (the spatial model has no '
                                 'locked absorber)')

    def lock_rates(self):
        """Do nothing: the spatial model has no locked absorber."""

    @staticmethod
    def _with_motion(p, motion, lever):
        """Return the crane's spatial parameters with body 2's motion and the payload's lever."""
        return spatial_model.with_motion(p, motion)._replace(payload_lever=lever)

    def _make_params(self, t, length, rate, accel):
        """Return the (crane, baseline) spatial parameters for a step from ``t``."""
        common = {'force_heading': self.force_heading, 'ext_force': self.ext_force,
                  'suspension_accel': self.suspension_accel, 'length_rate': rate,
                  'length_accel': accel, 't_ref': t}
        main = spatial_model.make_params(
            self.crane, self.force, heading=self.heading, second_unit=self.second_unit,
            length=length, **common)
        base = spatial_model.make_params(
            self.crane.baseline(), self.force, length=length + self.lever, **common)
        return main, base
