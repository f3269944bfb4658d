"""
Linear analysis of the spatial crane, linearised from :mod:`crane_absorber.spatial.dynamics`.

As the planar :mod:`crane_absorber.linear`: the stiffness, damping and input matrices are
central differences of the nonlinear accelerations at the hanging rest, multiplied back by the
mass matrix, so the linear model is the tangent of exactly the model that is integrated::

    M q'' + C q' + K q = B (Fx, Fy)

q = (th1, ps1, qa, qb); the placeholders (qa, qb without a body) are left out of the analysis.
"""

from dataclasses import dataclass

from crane_absorber.errors import check_finite
from crane_absorber.spatial import dynamics
import numpy as np
import scipy.linalg

_STEP = 1e-6


@dataclass(frozen=True)
class SpatialLinearModel:
    """
    M q'' + C q' + K q = B F of a spatial crane at rest (SI), on its active coordinates.

    Attributes
    ----------
    mass, damping, stiffness : ndarray, shape (n, n)
    force_input : ndarray, shape (n, 2)
        Columns: a horizontal force of 1 N on the payload along x and along y.
    coordinates : tuple of int
        Which of (th1, ps1, qa, qb) the n rows are.
    payload_rows : (int, int)
        Rows of the payload's two sway angles.

    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    force_input: np.ndarray
    coordinates: tuple
    payload_rows: tuple

    def modes(self):
        """Undamped natural frequencies (rad/s, ascending) and mode shapes (columns)."""
        eigval, eigvec = scipy.linalg.eigh(self.stiffness, self.mass)
        return np.sqrt(np.clip(eigval, 0.0, None)), eigvec

    def frf(self, omega, heading=0.0):
        """
        Complex receptance of the active coordinates to a horizontal force, rad/N.

        Parameters
        ----------
        omega : float or array_like
            Forcing frequency, rad/s.
        heading : float
            Direction of the force, rad from x towards y.

        Returns
        -------
        ndarray, shape (len(omega), n), complex

        """
        heading = check_finite('heading', heading, 'a finite angle, rad')
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        b = self.force_input @ np.array([np.cos(heading), np.sin(heading)])
        dyn = (self.stiffness[None] - (w ** 2)[:, None, None] * self.mass[None]
               + 1j * w[:, None, None] * self.damping[None])
        return np.linalg.solve(dyn, np.broadcast_to(b, (len(w), len(b)))[..., None])[..., 0]

    def payload_amplitude(self, omega, heading=0.0):
        """Amplitude of the payload's swing, rad/N: |(th, ps)| of the complex response."""
        h = self.frf(omega, heading)
        rows = list(self.payload_rows)
        return np.sqrt(np.sum(np.abs(h[:, rows]) ** 2, axis=1))


def linearize(params):
    """
    Linearise the spatial model about the hanging rest (t = 0, no input).

    Parameters
    ----------
    params : SpatialParams
        Scalar parameters; their forces and suspension motion are ignored (B is the input).

    Returns
    -------
    SpatialLinearModel

    """
    base = params._replace(force_amplitude=0.0, ext_fx=0.0, ext_fy=0.0, ext_fz=0.0,
                           accel_x=0.0, accel_y=0.0, accel_up=0.0, length_rate=0.0,
                           length_accel=0.0, t_ref=0.0)
    zero = np.zeros(8)
    m = dynamics.equations(0.0, zero, base)[0]

    def forces(x, p):
        return dynamics.equations(0.0, x, p)[1]

    jac = np.zeros((4, 8))
    for j in range(8):
        dx = np.zeros(8)
        dx[j] = _STEP
        jac[:, j] = (forces(zero + dx, base) - forces(zero - dx, base)) / (2 * _STEP)
    stiffness, damping = -jac[:, :4], -jac[:, 4:]
    b = np.zeros((4, 2))
    for k, (fx, fy) in enumerate(((1.0, 0.0), (0.0, 1.0))):
        pushed = base._replace(ext_fx=fx, ext_fy=fy)     # f is affine in the force: exact
        b[:, k] = forces(zero, pushed) - forces(zero, base)
    active = [0, 1] + ([2] if base.has_a else []) + ([3] if base.has_b else [])
    ix = np.ix_(active, active)
    payload = (2, 3) if base.payload_on_body2 else (0, 1)
    rows = tuple(active.index(c) for c in payload)
    return SpatialLinearModel(m[ix], damping[ix], stiffness[ix], b[active], tuple(active), rows)
