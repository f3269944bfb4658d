"""
The spatial model behind the live engine (``model.spatial``, issue 11 item 5).

In the plane (no out-of-plane input, state or heading) the spatial engine must give the planar
engine's trajectory to rounding for every absorber it can simulate, through hoisting, trolley
travel, inputs and a retuning absorber whose masses move; out of the plane the signs follow
REP 103 (y left, z up), checked against the quasi-static tilt of a constant acceleration and
force; what the spatial model cannot do (a locked absorber) and what the planar model cannot
do (headings, a second unit) is refused with the name and the reason, the state unchanged.
"""

import math

from crane_absorber import model
from crane_absorber.errors import ParameterError
from crane_absorber.live.engine import LiveSim
from crane_absorber.live.spatial_rig import axis_angles, swing_radius
import pytest

G = model.GRAVITY
KINDS = ('none', 'cable', 'below', 'tri_pendulum')


class FakeRetune:
    """A retune rule with an easy answer (the real ones are tested elsewhere)."""

    def __call__(self, crane, mode, cable_length):
        if crane.kind == 'below':
            return crane.with_absorber(length=0.8 * cable_length, damping=50.0 + cable_length)
        return crane.with_absorber(arm_length=2.2 + 0.05 * cable_length,
                                   damping=100.0 + cable_length)


def scripted(kind, spatial, retune):
    """Run one scripted scenario; return the in-plane trajectory and the out-of-plane one."""
    settings = {'absorber.kind': kind, 'payload.initial_angle': 0.25, 'model.spatial': spatial,
                'force.amplitude': 900.0, 'tuning.mass_speed': 0.2}
    if retune:
        settings['tuning.mode'] = 'den_hartog'
    sim = LiveSim(settings, retune=FakeRetune())
    sim.submit({'hoist.target_length': 26.0})
    sim.submit_input('external_force', (400.0, 0.0, -150.0), at=1.0)
    sim.submit_input('suspension_acceleration', (0.3, 0.0, 0.2), at=2.0)
    sim.submit_travel(0.9, 0.0, at=3.0)
    sim.submit({'hoist.target_length': 12.0}, at=9.0)
    sim.submit_input('suspension_acceleration', (0.0, 0.0, 0.0), at=11.0)
    plane, out = [], []
    for _ in range(150):
        sim.run(20)
        x = sim.state
        tel = sim.telemetry()
        if spatial:
            plane.append((x[0], x[2], x[4], x[6], sim.baseline_state[0], tel.payload_amplitude,
                          tel.absorber_amplitude, tel.baseline_amplitude) +
                         tel.payload_position)
            out.append((x[1], x[3], x[5], x[7], sim.baseline_state[1], tel.payload_lateral,
                        tel.payload_y, tel.payload_axes[1]))
        else:
            plane.append(tuple(x) + (sim.baseline_state[0], tel.payload_amplitude,
                                     tel.absorber_amplitude, tel.baseline_amplitude) +
                         tel.payload_position)
    return sim, plane, out


@pytest.mark.parametrize('kind', KINDS)
def test_in_the_plane_the_spatial_engine_is_the_planar_engine(kind):
    retune = kind in ('below', 'tri_pendulum')
    planar, plane_p, _ = scripted(kind, False, retune)
    spatial, plane_s, out = scripted(kind, True, retune)
    assert spatial.hoist.length == planar.hoist.length < 24.0      # up, then down again
    assert spatial.travel.position == planar.travel.position
    if retune:
        assert spatial.absorber_state == planar.absorber_state
        assert spatial.absorber_state != LiveSim({'absorber.kind': kind}).absorber_state
    worst = max(abs(a - b) for row_p, row_s in zip(plane_p, plane_s)
                for a, b in zip(row_p, row_s) if not (math.isnan(a) and math.isnan(b)))
    assert worst < 1e-12, worst
    assert max(abs(v) for row in out for v in row if not math.isnan(v)) == 0.0
    # The swing was real: large, and the payload travelled.
    assert max(abs(row[0]) for row in plane_s) > 0.2


def test_a_locked_absorber_is_refused_by_the_spatial_model():
    with pytest.raises(ParameterError, match='absorber.locked.*spatial model has no locked'):
        LiveSim({'model.spatial': True, 'absorber.locked': True})
    sim = LiveSim({'model.spatial': True, 'payload.initial_angle': 0.1})
    sim.run(100)
    before = (sim.state, dict(sim.settings), dict(sim.pending))
    with pytest.raises(ParameterError, match='absorber.locked.*no locked absorber'):
        sim.submit({'absorber.locked': True})
    assert (sim.state, dict(sim.settings), dict(sim.pending)) == before
    sim.run(10)
    assert not sim.locked


@pytest.mark.parametrize('name, value', [('force.heading', 0.5), ('absorber.heading', 0.3),
                                         ('absorber.second_unit', True)])
def test_the_planar_model_refuses_what_only_the_spatial_one_has(name, value):
    with pytest.raises(ParameterError, match=f'{name}.*model.spatial false'):
        LiveSim({name: value})
    LiveSim({name: value, 'model.spatial': True})
    planar = LiveSim()
    if name == 'force.heading':          # the only one of them that is not read-only
        state = planar.state
        with pytest.raises(ParameterError, match='model.spatial false'):
            planar.submit({name: value})
        assert planar.state == state and planar.settings[name] == 0.0
    with pytest.raises(ParameterError, match='model.spatial.*read-only'):
        LiveSim().submit({'model.spatial': True})


def test_bad_spatial_inputs_are_rejected_with_the_state_unchanged():
    sim = LiveSim({'model.spatial': True, 'payload.initial_angle': 0.1,
                   'limits.external_force': 1000.0})
    sim.run(50)
    before = (sim.state, sim.inputs, dict(sim.settings))
    with pytest.raises(ParameterError, match=r'external_force\.y.*finite'):
        sim.submit_input('external_force', (0.0, math.nan, 0.0))
    with pytest.raises(ParameterError, match='magnitude <= limits.external_force'):
        sim.submit_input('external_force', (0.0, 999.0, 100.0))
    with pytest.raises(ParameterError, match=r'force\.heading'):
        sim.submit({'force.heading': 100.0})
    with pytest.raises(ParameterError, match=r'cmd_vel\.linear\.y'):
        sim.submit_travel(0.0, math.inf)
    sim.run(50)
    after = LiveSim({'model.spatial': True, 'payload.initial_angle': 0.1,
                     'limits.external_force': 1000.0})
    after.run(100)
    assert (sim.state, sim.inputs) == (after.state, before[1])
    assert sim.settings == before[2]


def quasi_static(settings, command):
    """Payload alone, heavily damped, no side force: settle under one input; the telemetry."""
    sim = LiveSim(dict({'absorber.kind': 'none', 'model.spatial': True,
                        'force.amplitude': 0.0, 'payload.damping': 2.0e6}, **settings))
    command(sim)
    sim.run_for(120.0)
    return sim, sim.telemetry()


def test_a_constant_suspension_acceleration_along_y_tilts_the_payload_towards_minus_y():
    sim, tel = quasi_static({}, lambda s: s.submit_input('suspension_acceleration',
                                                         (0.0, 1.2, 0.0)))
    assert tel.payload_lateral == pytest.approx(-math.atan(1.2 / G), abs=1e-7)
    assert tel.payload_y < 0.0 and abs(tel.payload_angle) < 1e-9
    assert tel.payload_y == pytest.approx(-20.0 * math.sin(math.atan(1.2 / G)), rel=1e-6)


def test_a_constant_force_along_y_pushes_the_payload_towards_plus_y():
    force = 5000.0 * G * 0.1                  # a tenth of the weight
    sim, tel = quasi_static({}, lambda s: s.submit_input('external_force', (0.0, force, 0.0)))
    assert tel.payload_lateral == pytest.approx(math.atan(0.1), abs=1e-7)
    assert tel.payload_y > 0.0


def test_the_bridge_moves_the_suspension_along_y_and_the_payload_lags_behind():
    sim = LiveSim({'absorber.kind': 'none', 'model.spatial': True, 'force.amplitude': 0.0,
                   'travel.command_timeout': 0.0})
    sim.submit_travel(0.0, 0.5)
    sim.run_for(0.5)                  # accelerating at bridge.max_acceleration along +y
    tel = sim.telemetry()
    assert sim.travel.bridge.speed > 0.0
    assert tel.payload_lateral < 0.0 and tel.payload_lateral_rate < 0.0
    assert abs(tel.payload_angle) < 1e-12


def test_a_force_at_45_degrees_swings_the_payload_alone_equally_in_x_and_y():
    sim = LiveSim({'absorber.kind': 'none', 'model.spatial': True, 'force.heading': math.pi / 4,
                   'force.amplitude': 2000.0})
    along = []
    for _ in range(300):
        sim.run(20)
        x = sim.state
        ax, ay = axis_angles(x[0], x[1])
        along.append((ax, -ay))
    tel = sim.telemetry()
    x_amp, y_amp = tel.payload_axes
    assert x_amp > 0.02                     # a real swing, near resonance
    assert x_amp == pytest.approx(y_amp, rel=1e-9)
    assert max(abs(a - b) for a, b in along) < 1e-9 * x_amp   # in the vertical plane at 45 deg
    # In the 45 deg plane tan(radius) = sqrt(2) tan(angle on each axis), sample by sample.
    assert tel.payload_amplitude == pytest.approx(math.atan(math.sqrt(2.0) * math.tan(x_amp)),
                                                  rel=1e-8)
    assert tel.payload_amplitude >= swing_radius(*sim.state[:2])     # the last sample is in it
    assert tel.payload_y == pytest.approx(tel.payload_position[0], rel=1e-8, abs=1e-12)


def test_the_force_heading_turns_at_run_time():
    sim = LiveSim({'absorber.kind': 'none', 'model.spatial': True, 'force.amplitude': 2000.0})
    sim.run_for(20.0)
    assert sim.state[1] == 0.0
    sim.submit({'force.heading': math.pi / 2})
    sim.run_for(20.0)
    assert sim.rig.force_heading == -math.pi / 2
    assert abs(sim.telemetry().payload_axes[1]) > 0.01


def test_one_unit_leaves_the_cross_wind_to_the_payload_two_units_take_it():
    common = {'model.spatial': True, 'force.heading': math.pi / 2, 'force.amplitude': 300.0}
    one = LiveSim(common)
    two = LiveSim(dict(common, **{'absorber.second_unit': True}))
    for sim in (one, two):
        sim.run_for(120.0)
    assert one.telemetry().absorber_lateral == 0.0 and one.state[3] == 0.0
    assert abs(one.state[2]) < 1e-12                    # unit a sees nothing across its plane
    assert two.telemetry().absorber_amplitude > 3.0 * two.telemetry().payload_amplitude
    assert abs(two.telemetry().absorber_lateral) > 0.0
    assert two.telemetry().payload_amplitude < one.telemetry().payload_amplitude


def test_spatial_markers_are_three_dimensional_points_on_the_swing():
    sim = LiveSim({'model.spatial': True, 'absorber.second_unit': True,
                   'force.heading': 0.6, 'force.amplitude': 3000.0})
    sim.run_for(30.0)
    geometry = sim.geometry()
    tel = sim.telemetry()
    hub = geometry.hub
    assert len(hub) == 3 and len(geometry.absorber_masses) == 6
    assert hub[0] == pytest.approx(tel.payload_position[0], abs=1e-12)
    assert hub[1] == pytest.approx(tel.payload_y, abs=1e-12)
    assert hub[2] == pytest.approx(tel.payload_position[1], abs=1e-12)
    assert math.sqrt(sum(v * v for v in hub)) == pytest.approx(tel.cable_length, rel=1e-12)
    assert abs(hub[1]) > 1e-3


def test_a_spatial_divergence_resets_to_rest_with_the_inputs_cleared():
    sim = LiveSim({'model.spatial': True, 'limits.max_swing_angle': 0.1, 'force.heading': 1.2,
                   'force.amplitude': 0.0})
    sim.submit_input('external_force', (0.0, 5000.0 * G, 0.0))      # 45 deg towards +y
    sim.submit_input('suspension_acceleration', (0.0, -1.0, 0.0))
    sim.submit_travel(0.3, 0.3)
    for _ in range(200):
        sim.run(10)
        if sim.divergences:
            break
    assert sim.divergences == 1
    assert 'beyond limits.max_swing_angle' in sim.last_divergence
    assert sim.state == (0.0,) * 8
    assert sim.inputs == {'external_force': (0.0, 0.0, 0.0),
                          'suspension_acceleration': (0.0, 0.0, 0.0)}
    assert not sim.travel.moving
    sim.run(100)
    assert sim.divergences == 1 and sim.state[1] == 0.0


def test_the_swing_radius_is_at_most_the_sum_of_the_two_angles():
    """The engine skips the radius below the limit on this bound (engine._RADIUS_MARGIN)."""
    import random

    from crane_absorber.live import engine

    rng = random.Random(11)
    for _ in range(200_000):
        th = rng.uniform(-3.2, 3.2) * rng.choice((1.0, 1e-3, 1e-9))
        ps = rng.uniform(-3.2, 3.2) * rng.choice((1.0, 1e-3, 1e-9, 0.0))
        bound = abs(th) + abs(ps)
        radius = swing_radius(th, ps)
        assert radius <= bound * (1.0 + 1e-14)       # rounding: far below the margin
    assert engine._RADIUS_MARGIN < 1.0 - 1e-12


def test_radius_and_axes_are_bit_for_bit_the_two_functions():
    import random

    from crane_absorber.live.spatial_rig import radius_and_axes

    rng = random.Random(12)
    for _ in range(100_000):
        th = rng.uniform(-3.2, 3.2) * rng.choice((1.0, 1e-3, 1e-9, 0.0))
        ps = rng.uniform(-3.2, 3.2) * rng.choice((1.0, 1e-3, 1e-9, 0.0))
        expected = (swing_radius(th, ps),) + axis_angles(th, ps)
        assert repr(radius_and_axes(th, ps)) == repr(expected)
