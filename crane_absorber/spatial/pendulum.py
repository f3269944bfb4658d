r"""
The payload alone in space (a spherical pendulum on the hoist), integrated cheaply.

The live engine steps a baseline (the payload without absorber) beside every crane. In the
spatial model that baseline is the general 4-coordinate system with two placeholders; this
module integrates its two active coordinates (th1, ps1) with their closed-form rows (the
"payload alone" rows of docs/model.md, Spatial model)::

    th'' = (m g_e + F) . (cos th, -sin th sin ps, -sin th cos ps) / (m l)
           - sin th cos th ps'^2 - 2 (l'/l) th' - c1 th' / (m l^2)
    ps'' = (m g_e + F) . (0, cos ps, -sin ps) / (m l cos th)
           + 2 tan th th' ps' - 2 (l'/l) ps' - c1 ps' / (m l^2)

with g_e = (-a_x, -a_y, g + a_up) and F the side force (horizontal, or follower at its heading
in the frame of the cable) plus the extra force, from the same
:class:`~crane_absorber.spatial.model.SpatialParams` as the general model. The RK4 is the
spatial stepper's scheme on the same stages. It agrees with the general model to rounding
(``test/spatial/test_spatial_pendulum.py``), at about a quarter of its cost.
"""

from crane_absorber.spatial.integrate import Stepper
# The payload alone's float step, where the compiled one is generated from (re-exported).
from crane_absorber.spatial.steps import payload_accelerations as accelerations  # noqa: F401
from crane_absorber.spatial.steps import payload_rk4_floats as rk4_floats


class PendulumStepper(Stepper):
    """
    Fixed-step RK4 of the payload alone: the spatial ``Stepper`` with this module's step.

    The state has the spatial model's eight components; qa and qb (placeholders) are carried
    as they are, with zero rates. Compiled: :func:`crane_absorber.spatial.kernels.
    pendulum_stepper`, generated from :func:`rk4_floats`.
    """

    KERNEL = 'pendulum_stepper'
    rk4 = staticmethod(rk4_floats)
