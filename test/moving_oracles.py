"""
Energy balance of moving absorber masses, from point-mass kinematics alone.

The masses of body 2 move along their arms on a prescribed smooth schedule h(t). Nothing
here uses the code's equations: the energy E = sum 1/2 m v^2 + V of the point masses (their
own 1/2 m h'^2 included) comes from the oracles' positions, and the work of the actuators that
push the masses along their arms from the masses' inertial accelerations along the
trajectory: each mass feels gravity, a force across its arm and the actuator's force along it,
so F_i = m_i (a_i - g) . e_i and the actuators' power is sum F_i h_i'. The trajectory is the
code's (integrated at tight tolerance with the parameters of every instant); the test asks
whether E(t) - E(0) equals the actuators' work W(t).
"""

from crane_absorber import model
import numpy as np
from scipy.integrate import solve_ivp
from test_dynamics import si_cranes


def schedule(crane, amplitude=0.25, rate=0.6):
    """
    Smooth arm motions: {field: (h(t), h'(t), h''(t))}, out and back about the set geometry.

    Each moving field of the crane swings as h0 + A sin(w t + phase) with its own w, A and
    phase (the tri-pendulum's upper pair less, and slower, than its lower mass, so h1 > h2).
    """
    out = {}
    for k, (name, _, _) in enumerate(model.moving_masses(crane)):
        h0 = getattr(crane.absorber, name)
        amp = amplitude * h0 / (1.0 + 2.0 * k)
        w = rate / (1.0 + 0.4 * k)
        phase = 0.3 + 1.1 * k
        out[name] = (lambda t, h0=h0, a=amp, w=w, f=phase: h0 + a * np.sin(w * t + f),
                     lambda t, a=amp, w=w, f=phase: a * w * np.cos(w * t + f),
                     lambda t, a=amp, w=w, f=phase: -a * w * w * np.sin(w * t + f))
    return out


def motion_at(crane, motion, t):
    """Return the :class:`~crane_absorber.model.Body2Motion` of the schedule at ``t``."""
    masses = model.moving_masses(crane)
    return model.body2_motion(masses, {n: float(f[0](t)) for n, f in motion.items()},
                              {n: float(f[1](t)) for n, f in motion.items()},
                              {n: float(f[2](t)) for n, f in motion.items()})


def integrate(rhs_at, x0, t_end, samples):
    """Integrate ``x' = rhs_at(t, x)`` at tight tolerance; return the dense solution, times."""
    t = np.linspace(0.0, t_end, samples)
    sol = solve_ivp(rhs_at, (0.0, t_end), np.asarray(x0, float), method='DOP853',
                    rtol=1e-12, atol=1e-13, dense_output=True)
    assert sol.success, sol.message
    return sol, t


def energy_balance(oracle, sol, t, gravity, motion):
    """
    Return (E(t) - E(0), W(t)) at the even samples of ``t``, from the point masses.

    Parameters
    ----------
    oracle : PointMasses or SpatialPointMasses
        Built with the positions of ``motion``; its point 0 is the hub.
    sol : OdeSolution
        Dense solution of the states (q, q').
    t : ndarray
        Sample times, an odd count, evenly spaced (Simpson's rule over pairs).
    gravity : ndarray
        The gravity vector (down: +y in the plane, +z in space).
    motion : dict
        The :func:`schedule`.

    """
    n = len(sol.sol(t[0])) // 2
    delta = 1e-3
    moving = [(i, name) for i, name in enumerate(oracle.fields) if name in motion]

    def velocities(time):
        x = sol.sol(time)
        return oracle.velocities(tuple(x[:n]), tuple(x[n:]), time)

    power = np.zeros_like(t)
    energy = np.zeros_like(t)
    for k, time in enumerate(t):
        x = sol.sol(time)
        energy[k] = oracle.energy(x, time)
        at = [velocities(time + j * delta) for j in (-2, -1, 1, 2)]
        points = oracle.positions(tuple(x[:n]), time)
        for index, name in moving:
            v = [np.asarray(a[index]) for a in at]
            accel = (8.0 * (v[2] - v[1]) - (v[3] - v[0])) / (12.0 * delta)
            arm = np.asarray(points[index]) - np.asarray(points[0])
            direction = arm / np.linalg.norm(arm)
            force = oracle.masses[index] * np.dot(accel - gravity, direction)
            power[k] += force * float(motion[name][1](time))
    h = t[1] - t[0]
    pairs = h / 3.0 * (power[:-2:2] + 4.0 * power[1:-1:2] + power[2::2])
    work = np.concatenate([[0.0], np.cumsum(pairs)])
    return energy[::2] - energy[0], work


# The rig: its arm motion, and the point masses stepped along it

STEP = 0.005
"""The rig tests' sub-step, s."""


def crane_and_force():
    """Return the tri-pendulum of the rig tests, damped, and its side force."""
    crane = si_cranes(damping=300.0, mode='relative')['case3']
    return crane, model.SideForce(600.0, 0.7, 0.2, 'horizontal')


def run_retune(rig, target, steps):
    """Move h1 to ``target``; return per step (t_ref, h1, h1', h1'') and the states after."""
    arm = rig.crane.absorber
    mass, h2 = arm.arm_mass, arm.side_arm_length
    rig.set_crane(rig.reference.with_absorber(arm_length=target))
    plan, states = [], []
    for _ in range(steps):
        rig.step()
        p = rig.params
        # Only h1 moves: S = M (h1 - h2), S' = M h1', S'' = M h1''.
        plan.append((p.t_ref, p.first_moment / mass + h2, p.first_moment_rate / mass,
                     p.first_moment_accel / mass))
        states.append(rig.state)
    return plan, np.array(states)


def oracle_rk4(oracle, x0, plan, frozen=False):
    """RK4 of the point-mass Lagrangian at the rig's sub-steps along the rig's arm motion."""
    x = np.array(x0, float)
    out = []
    for t0, h, v, a in plan:
        if frozen:      # the quasi-static update: the step's geometry, the masses held
            oracle.motion['arm_length'] = lambda t, h=h: h + 0.0 * t
        else:
            oracle.motion['arm_length'] = (
                lambda t, t0=t0, h=h, v=v, a=a: h + v * (t - t0) + 0.5 * a * (t - t0) ** 2)
        n = len(x) // 2

        def f(t, y, oracle=oracle, n=n):
            return np.concatenate([y[n:], oracle.accelerations(y, t)])
        k1 = f(t0, x)
        k2 = f(t0 + STEP / 2, x + STEP / 2 * k1)
        k3 = f(t0 + STEP / 2, x + STEP / 2 * k2)
        k4 = f(t0 + STEP, x + STEP * k3)
        x = x + STEP / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.array(out)
