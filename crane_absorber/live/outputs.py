"""
What the live simulation reports: telemetry, marker geometry, diagnostic statuses.

Coordinates follow REP 103 relative to the suspension point: x forward (the swing plane's
+x, the model's positive angle), y left (out of plane, always 0), z up. No ROS in here: the
node turns these tuples into messages.
"""

import math
import os
import time
from typing import NamedTuple

from crane_absorber import kernels
from crane_absorber.live.rig import ERROR, OK, WARN


class Telemetry(NamedTuple):
    """
    A snapshot of the live simulation (SI units, REP 103 coordinates: x forward, z up).

    Angles are absolute, from the downward vertical.
    """

    t: float                    # simulated time, s
    payload_angle: float        # rad
    payload_rate: float         # rad/s
    absorber_angle: float       # rad (0 without absorber)
    absorber_rate: float        # rad/s
    cable_length: float         # suspension point to hub, m
    hoist_speed: float          # m/s
    payload_position: tuple     # (x, z), m
    payload_amplitude: float    # rad (nan until the estimator has a sample)
    absorber_amplitude: float   # rad
    baseline_amplitude: float   # rad, the payload alone under the same inputs
    # The spatial model's out-of-plane values (the defaults are the planar model's):
    payload_lateral: float = 0.0          # rad, payload sway towards +y (REP 103)
    payload_lateral_rate: float = 0.0     # rad/s
    absorber_lateral: float = 0.0         # rad, see docs/ros_interface.md
    absorber_lateral_rate: float = 0.0    # rad/s
    payload_y: float = 0.0                # m, payload position along y
    payload_axes: tuple = (math.nan, math.nan)    # rad, swing envelope along x and along y
    baseline_axes: tuple = (math.nan, math.nan)   # rad, the same for the baseline


class Geometry(NamedTuple):
    """
    Points of the crane for markers, m relative to the suspension point.

    (x, z) with the planar model, (x, y, z) with the spatial one (REP 103 axes).
    """

    cable: tuple                # polyline from the suspension point along the cable
    hub: tuple
    payload: tuple
    absorber_masses: tuple      # the absorber's point masses
    absorber_links: tuple       # (start, end) segments: arms or the absorber's cable


def _along(origin, angle, distance):
    """Return the point ``distance`` m from ``origin`` along a cable at ``angle`` rad."""
    return (origin[0] + distance * math.sin(angle), origin[1] - distance * math.cos(angle))


def crane_points(crane, two_body, state, cable_length):
    """Return the :class:`Geometry` of a crane in ``state`` at ``cable_length`` (m)."""
    th1, th2 = state[0], state[1]
    hub = (cable_length * math.sin(th1), -cable_length * math.cos(th1))
    absorber = crane.absorber
    kind = crane.kind
    if kind == 'cable':
        payload = _along(hub, th2, absorber.payload_drop)
        return Geometry(((0.0, 0.0), hub, payload), hub, payload, (hub,), ())
    if kind == 'below':
        mass = _along(hub, th2, absorber.length)
        return Geometry(((0.0, 0.0), hub), hub, hub, (mass,), ((hub, mass),))
    if kind == 'tri_pendulum':
        offset = two_body.offset
        masses = tuple(_along(hub, th2 - offset + arm.angle, arm.distance)
                       for arm in absorber.arms())
        return Geometry(((0.0, 0.0), hub), hub, hub, masses, tuple((hub, m) for m in masses))
    return Geometry(((0.0, 0.0), hub), hub, hub, (), ())


def kernels_fallback():
    """
    Return why the crane is stepped without the compiled kernels ('' when it has them).

    Without numba (or with ``CRANE_ABSORBER_JIT=0``) the live stepper is the generated
    Python RK4 (:mod:`crane_absorber.integrate`), several times slower per sub-step.
    """
    if kernels.available():
        return ''
    value = os.environ.get(kernels.ENV_JIT, '').strip()
    cause = f'{kernels.ENV_JIT}={value}' if value else 'numba is not installed'
    return f'no compiled kernels ({cause}): the Python RK4 steps the crane, slower'


def simulation_status(sim, tel, loop):
    """
    Return the 'simulation' status: time, steps, and the loop figures of the driver.

    WARN (at least) without the compiled kernels (:func:`kernels_fallback`), the reason
    added to the message.
    """
    loop = dict(loop or {})
    level = loop.pop('level', OK)
    message = loop.pop('message', 'running')
    fallback = kernels_fallback()
    values = [('sim_time', f'{tel.t:.6f}'), ('steps', str(sim.steps)),
              ('step', f"{sim.settings['step']:g}"), ('absorber_kind', sim.kind),
              ('compiled_kernels', fallback or f'numba {kernels.numba_version()}')]
    values += [(k, str(v)) for k, v in loop.items()]
    if fallback:
        message = fallback if level == OK else f'{message}; {fallback}'
        level = max(level, WARN)
    return ('simulation', level, message, values)


def inputs_status(sim, tel, fresh):
    """Return the 'inputs' status: rejections (``fresh`` since the last report), inputs."""
    total = sum(sim.rejected.values())
    values = [('rejected_commands', str(total))]
    values += [(f'rejected.{k}', str(v)) for k, v in sorted(sim.rejected.items())]
    inputs = sim.inputs
    values += [('last_rejection', sim.last_rejection),
               ('external_force', ' '.join(f'{v:.6g}' for v in inputs['external_force'])),
               ('suspension_acceleration',
                ' '.join(f'{v:.6g}' for v in inputs['suspension_acceleration'])),
               ('hoist_target', f'{sim.hoist.target:.4f}'),
               ('cable_length', f'{tel.cable_length:.4f}'),
               ('hoist_speed', f'{tel.hoist_speed:.4f}')]
    return ('inputs', WARN if fresh else OK,
            f'{fresh} command(s) rejected since the last report' if fresh else
            'inputs accepted', values)


def amplitude_status(sim, tel):
    """Return the 'amplitude' status: the swing amplitudes against their limits."""
    s = sim.settings
    limits = []
    if tel.payload_amplitude > s['limits.payload_amplitude']:
        limits.append('payload amplitude {:.4f} rad above limit {:.4f} rad'.format(
            tel.payload_amplitude, s['limits.payload_amplitude']))
    if tel.absorber_amplitude > s['limits.absorber_amplitude']:
        limits.append('absorber amplitude {:.4f} rad above limit {:.4f} rad'.format(
            tel.absorber_amplitude, s['limits.absorber_amplitude']))
    values = [('payload_amplitude', f'{tel.payload_amplitude:.6f}'),
              ('absorber_amplitude', f'{tel.absorber_amplitude:.6f}'),
              ('baseline_amplitude', f'{tel.baseline_amplitude:.6f}'),
              ('reduction', f'{sim.reduction():.4f}'),
              ('limit.payload_amplitude', f"{s['limits.payload_amplitude']:g}"),
              ('limit.absorber_amplitude', f"{s['limits.absorber_amplitude']:g}")]
    return ('amplitude', WARN if limits else OK,
            '; '.join(limits) if limits else 'within limits', values)


def numerics_status(sim, recent):
    """Return the 'numerics' status: divergences (ERROR while ``recent``), largest rate."""
    values = [('divergences', str(sim.divergences)),
              ('baseline_divergences', str(sim.baseline_divergences)),
              ('last_divergence', sim.last_divergence),
              ('max_angle_rate', f'{sim.max_angle_rate:.6g}'),
              ('state_finite', str(all(math.isfinite(v) for v in sim.state)))]
    return ('numerics', ERROR if recent else OK,
            f'diverged {sim.last_divergence}; reset to rest' if recent else 'healthy', values)


def tuning_status(sim):
    """
    Return the 'tuning' status: the mode, the absorber in use and its target.

    WARN when the last retune failed, and while the background worker's child process is
    degraded (:meth:`~crane_absorber.live.retune.RetuneWorker.degraded`: it died, how, and
    what happens instead).
    """
    mode = sim.settings['tuning.mode']
    values = [('mode', mode), ('locked', str(sim.locked)),
              ('moving', str(sim.geometry_moving)), ('retunes', str(sim.retunes)),
              ('retune_failures', str(sim.retune_failures)),
              ('last_retune_error', sim.last_retune_error),
              ('computing', str(sim.retune_waiting))]
    notes = [sim.last_retune_error] if sim.last_retune_error and mode != 'manual' else []
    worker = sim.retune_worker
    if worker is not None:
        values += [('retune_process', worker.fallback),
                   ('retune_process_deaths', str(worker.process_failures)),
                   ('retune_process_last_death', worker.last_death)]
        if worker.degraded():
            ago = time.monotonic() - worker.died_at
            notes.append(f'{worker.last_death} ({ago:.0f} s ago; now: {worker.fallback})')
    values += [(f'absorber.{k}', f'{v:.6g}' if isinstance(v, float) else str(v))
               for k, v in sim.absorber_state.items()]
    values += [(f'target.{k}', f'{v:.6g}') for k, v in sim.target_geometry.items()]
    return ('tuning', WARN if notes else OK, '; '.join(notes) if notes else f'mode {mode}',
            values)


BASELINE_SETTLED = 5.0
"""Time constants of the baseline's build-up after which the status line drops its note."""

TUNED_FIELDS = ('length', 'payload_drop', 'arm_length', 'side_arm_length', 'damping')
"""The absorber fields the status line shows (those a retune changes), when the kind has them."""
TUNED_UNITS = {'length': 'm', 'payload_drop': 'm', 'arm_length': 'm', 'side_arm_length': 'm',
               'damping': 'N m s/rad'}
"""Their units, as the settings table gives them."""


def baseline_time_constant(crane):
    """
    Return the time constant of the payload-alone baseline's swing, s (inf when undamped).

    ``1 / (zeta omega) = 2 m d^2 / c``: the pendulum of the payload's mass ``m`` at its
    distance ``d`` below the suspension (:meth:`crane_absorber.model.Crane.baseline`), damped
    by the suspension damping ``c``. A forced swing builds up (and a transient dies out) as
    ``exp(-t / tau)``: within 1 % after :data:`BASELINE_SETTLED` of them.
    """
    payload = crane.baseline().payload
    if payload.damping <= 0.0:
        return math.inf
    return 2.0 * payload.mass * payload.cable_length ** 2 / payload.damping


def baseline_note(tau, t, forced, real_time_factor):
    """
    Return the status line's note while the baseline builds up, or ''.

    Parameters
    ----------
    tau : float
        :func:`baseline_time_constant`, s.
    t : float
        Simulated time since the start (or the last reset), s.
    forced : bool
        A harmonic force drives the payload (without it nothing builds up).
    real_time_factor : float
        Simulated seconds per wall-clock second.

    """
    settled = BASELINE_SETTLED * tau
    if not forced or not math.isfinite(settled) or t >= settled:
        return ''
    wall = (settled - t) / max(real_time_factor, 1e-9)
    left = f'~{wall:.0f} s' if wall < 90.0 else f'~{wall / 60.0:.0f} min'
    return (f'baseline building up: time constant ~{tau:.0f} s simulated, steady in '
            f'{left} at real_time_factor {real_time_factor:g}; raise '
            'real_time_factor to get there sooner')


def tuning_text(mode, absorber):
    """Return ``tuning <mode>: field value, ...`` of the absorber fields in use (or '')."""
    shown = [f'{k} {absorber[k]:.4g} {TUNED_UNITS[k]}' for k in TUNED_FIELDS if k in absorber]
    return f'tuning {mode}: ' + ', '.join(shown) if shown else ''


def _to_rep(point):
    """Return a model point (x, y, z down) in REP 103 axes (x, y left, z up)."""
    return (point[0], 0.0 - point[1], 0.0 - point[2])


def _unit_direction(angle, heading):
    """Return the model direction of an arm at ``angle`` in the unit's plane at ``heading``."""
    s = math.sin(angle)
    return (s * math.cos(heading), s * math.sin(heading), math.cos(angle))


def spatial_points(crane, two_body, state, cable_length, params):
    """
    Return the :class:`Geometry` of a spatial crane, (x, y, z) points in REP 103 axes.

    ``state`` is the spatial state, ``params`` its :class:`~crane_absorber.spatial.model.
    SpatialParams` (the unit's heading, the second unit).
    """
    from crane_absorber.spatial.model import cable_direction

    th1, ps1, qa, qb = state[0], state[1], state[2], state[3]
    e1 = cable_direction(th1, ps1)
    hub_m = tuple(cable_length * v for v in e1)
    hub = _to_rep(hub_m)
    origin = (0.0, 0.0, 0.0)
    absorber = crane.absorber
    kind = crane.kind

    def along(direction, distance):
        return _to_rep(tuple(h + distance * d for h, d in zip(hub_m, direction)))

    if kind == 'cable':
        payload = along(cable_direction(qa, qb), absorber.payload_drop)
        return Geometry((origin, hub, payload), hub, payload, (hub,), ())
    if kind == 'below':
        mass = along(cable_direction(qa, qb), absorber.length)
        return Geometry((origin, hub), hub, hub, (mass,), ((hub, mass),))
    if kind == 'tri_pendulum':
        offset = two_body.offset
        units = [(qa, params.heading)]
        if params.has_b:
            units.append((qb, params.heading + 0.5 * math.pi))
        masses = tuple(along(_unit_direction(q - offset + arm.angle, heading), arm.distance)
                       for q, heading in units for arm in absorber.arms())
        return Geometry((origin, hub), hub, hub, masses, tuple((hub, m) for m in masses))
    return Geometry((origin, hub), hub, hub, (), ())
