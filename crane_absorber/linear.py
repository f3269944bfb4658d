"""
Linear analysis of the two-body crane model, linearised from :mod:`dynamics` itself.

Nothing here is a retyped formula: the stiffness, damping and input matrices are the
Jacobians of the nonlinear generalised forces at the hanging equilibrium, by central
differences of :func:`crane_absorber.dynamics.accelerations` multiplied back by the mass
matrix, so the linear model is the tangent of exactly the model that is integrated.

With x = (th1, th2) and a side force F e^{i omega t} on the payload::

    M x'' + C x' + K x = B F

The complex FRF H(omega) = (K - omega^2 M + i omega C)^-1 B is in rad per N.
"""

from dataclasses import dataclass
import math

from crane_absorber import dynamics
from crane_absorber import model
from crane_absorber.errors import ParameterError
import numpy as np
import scipy.linalg

_STEP = 1e-6

SMALL_ANGLE_LIMIT = math.radians(30.0)
"""Largest swing amplitude, rad, that a linear result is read at (30 deg: there sin(theta)
is 4.5 % below theta). A linear amplitude beyond it is outside the small-angle model: the
figures draw it dashed or clip it and the commands print :data:`BEYOND_SMALL_ANGLE` by it."""

BEYOND_SMALL_ANGLE = 'beyond the small-angle model'
"""The flag by a linear amplitude above :data:`SMALL_ANGLE_LIMIT`, in text and JSON."""


def beyond_small_angle(amplitude):
    """Return whether linear amplitudes (rad, any shape) exceed :data:`SMALL_ANGLE_LIMIT`."""
    return np.abs(np.asarray(amplitude, dtype=float)) > SMALL_ANGLE_LIMIT


@dataclass(frozen=True)
class LinearModel:
    """M x'' + C x' + K x = B F of a crane at rest (SI: kg m^2, N m s/rad, N m/rad, m)."""

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    force_input: np.ndarray
    has_body2: bool
    payload_on_body2: bool

    @property
    def dof(self):
        """1 for the payload alone, 2 with an absorber."""
        return 2 if self.has_body2 else 1

    def _reduced(self):
        n = self.dof
        return (self.mass[:n, :n], self.damping[:n, :n], self.stiffness[:n, :n],
                self.force_input[:n])

    def frf(self, omega):
        """
        Complex receptance of (th1, th2) to the side force, rad/N.

        Parameters
        ----------
        omega : float or array_like
            Forcing frequency, rad/s.

        Returns
        -------
        ndarray, shape (len(omega), 2), complex
            Column 1 is zero without an absorber.

        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        m, c, k, b = self._reduced()
        dyn = (k[None] - (w ** 2)[:, None, None] * m[None]
               + 1j * w[:, None, None] * c[None])
        sol = np.linalg.solve(dyn, np.broadcast_to(b, (len(w), len(b)))[..., None])[..., 0]
        out = np.zeros((len(w), 2), dtype=complex)
        out[:, :sol.shape[1]] = sol
        return out

    def payload_frf(self, omega):
        """Receptance of the payload's swing angle, rad/N."""
        return self.frf(omega)[:, 1 if self.payload_on_body2 else 0]

    def absorber_frf(self, omega):
        """Receptance of the absorber's swing angle, rad/N (zero without an absorber)."""
        if not self.has_body2:
            return np.zeros(np.atleast_1d(omega).shape, dtype=complex)
        return self.frf(omega)[:, 0 if self.payload_on_body2 else 1]

    def modes(self):
        """
        Undamped natural frequencies (rad/s, ascending) and mode shapes (columns).

        Mode shapes are scaled so that their largest component is 1.
        """
        m, _, k, _ = self._reduced()
        eigval, eigvec = scipy.linalg.eigh(k, m)
        freqs = np.sqrt(np.clip(eigval, 0.0, None))
        shapes = eigvec / eigvec[np.argmax(np.abs(eigvec), axis=0), range(eigvec.shape[1])]
        return freqs, shapes

    def damped_modes(self):
        """Complex eigenvalues of the damped system (rad/s), sorted by |imag|."""
        m, c, k, _ = self._reduced()
        n = len(m)
        minv = np.linalg.inv(m)
        a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ c]])
        eig = np.linalg.eigvals(a)
        eig = eig[eig.imag >= 0]
        return eig[np.argsort(np.abs(eig.imag))]


def linearize(crane, force=None, length=None):
    """
    Linearise a crane about the hanging equilibrium.

    Parameters
    ----------
    crane : Crane, (Crane, SideForce) or TwoBody
        The crane (reduced here), the pair the ``*_from_groups`` constructors and
        :func:`crane_absorber.cases.from_fields` return, or the reduced model itself
        (:meth:`~crane_absorber.model.Crane.reduce`).
    force : SideForce or {'horizontal', 'follower'}, optional
        The side force, or only its direction (the two give the same B; kept so that the
        choice is explicit); default: the pair's force, else 'horizontal'.
    length : float, optional
        Cable length, m (defaults to the model's).

    Returns
    -------
    LinearModel

    Raises
    ------
    ParameterError
        ``crane`` is none of the three forms, or ``force`` neither a SideForce nor a
        direction.

    """
    two_body, direction = _linear_input(crane, force)
    base = dynamics.make_params(two_body, length=length)
    base = base._replace(follower=1.0 if direction == 'follower' else 0.0)
    m = dynamics.mass_matrix((0.0, 0.0, 0.0, 0.0), base)

    def forces(state, p):
        a1, a2 = dynamics.accelerations(0.0, state[0], state[1], state[2], state[3], p,
                                        math.sin, math.cos)
        return m @ np.array([a1, a2])

    zero = np.zeros(4)
    jac = np.zeros((2, 4))
    for j in range(4):
        dx = np.zeros(4)
        dx[j] = _STEP
        jac[:, j] = (forces(zero + dx, base) - forces(zero - dx, base)) / (2 * _STEP)
    # Force input: a constant force of 1 N (phase pi/2 gives sin = 1 at t = 0).
    unit = base._replace(force_amplitude=_STEP, force_frequency=0.0, force_phase=math.pi / 2)
    b = (forces(zero, unit) - forces(zero, base)) / _STEP
    stiffness, damping = -jac[:, :2], -jac[:, 2:]
    if not two_body.has_body2:
        # th2 is a placeholder without body 2: keep its row out of the analysis.
        stiffness[1, :] = stiffness[:, 1] = 0.0
        damping[1, :] = damping[:, 1] = 0.0
    return LinearModel(m, damping, stiffness, b, two_body.has_body2, two_body.payload_on_body2)


_FORMS = ('a Crane, a (Crane, SideForce) pair (what the *_from_groups constructors return) '
          'or a TwoBody (Crane.reduce())')


def _linear_input(crane, force):
    """Return ``(TwoBody, direction)`` of :func:`linearize`'s inputs (ParameterError)."""
    if isinstance(crane, model.TwoBody):
        two_body = crane
    else:
        crane, force = model.crane_and_force(crane, force, forms=_FORMS)
        two_body = crane.reduce()
    if force is None:
        return two_body, 'horizontal'
    if isinstance(force, model.SideForce):
        return two_body, force.direction
    if isinstance(force, str) and force in model.FORCE_DIRECTIONS:
        return two_body, force
    allowed = 'a SideForce or a direction: ' + ' or '.join(map(repr, model.FORCE_DIRECTIONS))
    if not isinstance(force, str):
        allowed += f', not {model.described(force)}'
    raise ParameterError('force', force, allowed)


def linearize_crane(crane, force=None, length=None):
    """:func:`linearize` (its older name, kept for callers)."""
    return linearize(crane, force, length)
