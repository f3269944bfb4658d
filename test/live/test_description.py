"""
The robot description (crane_absorber/live/description.py) against the engine it describes.

The forward kinematics is yourdfpy's (a third-party URDF library): the URDF with the joint
values the node publishes (``joint_states``: its names and the telemetry fields the node packs,
``description.joint_names`` and ``description.telemetry_getters``, the trolley and bridge from
``travel.position``) puts the link ``payload`` where ``payload/position`` says, and the
absorber's masses where the markers draw them, while the crane hoists and travels; the joints
are exactly the URDF's movable ones; the URDF of the crane in use follows a retuned or re-set
geometry; the ``description`` command writes the file.
"""

import io
import math
import pathlib

from crane_absorber import cases
from crane_absorber.live import description
from crane_absorber.live.description import urdf
from crane_absorber.live.engine import LiveSim
from crane_absorber.tools import description as description_tool
from crane_absorber.tools import sim as sim_tool
import pytest

yourdfpy = pytest.importorskip('yourdfpy')

CONFIGS = sorted(p.stem for p in (pathlib.Path(__file__).resolve().parents[2] / 'config')
                 .glob('*.yaml'))
VARIANTS = [(kind, spatial, {}) for kind in cases.KINDS for spatial in (False, True)]
VARIANTS += [('tri_pendulum', True, {'absorber.heading': 0.4, 'absorber.second_unit': True}),
             ('tri_pendulum', True, {'absorber.heading': -1.1})]


def joint_values(sim):
    """Return the joint positions the node publishes (ros/node.py ``_publish_due``), by name."""
    names = description.joint_names(sim.settings)
    positions, _ = description.telemetry_getters(names)
    return dict(zip(names, positions(sim.telemetry()) + sim.travel.position))


def published_position(sim):
    """Return ``payload/position`` (x, y, z) as the node publishes it."""
    tel = sim.telemetry()
    return (tel.payload_position[0], tel.payload_y, tel.payload_position[1])


def _point3(p):
    return tuple(p) if len(p) == 3 else (p[0], 0.0, p[1])


def check_against_engine(settings, steps=6, chunk=60):
    """Drive the engine hoisting and travelling; compare the URDF's FK at each chunk."""
    text = urdf(settings)
    robot = yourdfpy.URDF.load(io.StringIO(text), load_meshes=False)
    sim = LiveSim(dict(settings, **{'travel.command_timeout': 0.0, 'force.amplitude': 3000.0}))
    sim.submit({'hoist.target_length': sim.settings['hoist.min_length'] + 1.0})
    sim.submit_travel(0.8, -0.6 if sim.spatial else 0.0)
    sim.submit_input('external_force', (4000.0, 2500.0, 0.0))
    assert set(robot.actuated_joint_names) == set(description.joint_names(sim.settings))
    seen = []
    for _ in range(steps):
        sim.run(chunk)
        values = joint_values(sim)
        robot.update_cfg(values)
        payload = robot.get_transform('payload', 'suspension')[:3, 3]
        assert tuple(payload) == pytest.approx(published_position(sim), abs=1e-6)
        suspension = robot.get_transform('suspension', 'crane')[:3, 3]
        assert tuple(suspension) == pytest.approx(sim.travel.position + (0.0,), abs=1e-12)
        masses = [robot.get_transform(link, 'suspension')[:3, 3] for link in robot.link_map
                  if link == 'absorber' or '_mass' in link]
        drawn = [_point3(p) for p in sim.geometry().absorber_masses]
        assert len(masses) == len(drawn)
        for found, point in zip(masses, drawn):
            assert tuple(found) == pytest.approx(point, abs=1e-6)
        seen.append(values)
    return seen


@pytest.mark.parametrize('kind, spatial, extra', VARIANTS)
def test_the_payload_link_is_where_payload_position_says_while_hoisting_and_travelling(
        kind, spatial, extra):
    seen = check_against_engine(dict({'absorber.kind': kind, 'model.spatial': spatial,
                                      'payload.initial_angle': 0.1}, **extra))
    first, last = seen[0], seen[-1]
    assert last['hoist'] < first['hoist'] - 0.1        # it hoisted
    assert last['trolley'] > first['trolley'] + 0.1    # and travelled
    assert max(abs(v['payload_swing']) for v in seen) > 1e-3
    if spatial:
        assert max(abs(v['payload_swing_lateral']) for v in seen) > 1e-3


@pytest.mark.parametrize('name', CONFIGS)
def test_every_config_file_describes_its_crane(name):
    check_against_engine(sim_tool.load_config(sim_tool.find_config(name)), steps=2)


def test_the_joints_are_the_published_names_and_the_description_is_deterministic():
    text = urdf({'absorber.kind': 'cable', 'model.spatial': True})
    assert text == urdf({'absorber.kind': 'cable', 'model.spatial': True})
    robot = yourdfpy.URDF.load(io.StringIO(text), load_meshes=False)
    assert set(robot.actuated_joint_names) == {
        'bridge', 'trolley', 'hoist', 'payload_swing', 'absorber_swing',
        'payload_swing_lateral', 'absorber_swing_lateral'}
    planar = yourdfpy.URDF.load(io.StringIO(urdf({'absorber.kind': 'none'})),
                                load_meshes=False)
    assert set(planar.actuated_joint_names) == {'bridge', 'trolley', 'hoist', 'payload_swing'}
    assert math.isfinite(float(robot.joint_map['hoist'].limit.upper))


def joint_rates(sim):
    """Return the joint velocities the node publishes, by name."""
    names = description.joint_names(sim.settings)
    _, velocities = description.telemetry_getters(names)
    return dict(zip(names, velocities(sim.telemetry()) + sim.travel.velocity))


@pytest.mark.parametrize('kind, spatial, extra', VARIANTS)
def test_each_published_velocity_is_the_rate_of_its_position(kind, spatial, extra):
    """Over one sub-step, (p1 - p0) / h is the mean of the published velocities."""
    sim = LiveSim(dict({'absorber.kind': kind, 'model.spatial': spatial,
                        'payload.initial_angle': 0.1, 'travel.command_timeout': 0.0},
                       **extra))
    sim.submit({'hoist.target_length': sim.settings['hoist.min_length'] + 1.0})
    sim.submit_travel(0.8, -0.6 if sim.spatial else 0.0)
    sim.run(300)                          # hoisting and travelling at speed
    before, rates = joint_values(sim), joint_rates(sim)
    sim.run(1)
    after, later = joint_values(sim), joint_rates(sim)
    assert list(before) == list(rates) == list(description.joint_names(sim.settings))
    for name in before:
        mean = 0.5 * (rates[name] + later[name])
        assert (after[name] - before[name]) / sim.step == pytest.approx(mean, abs=1e-5), name
    assert abs(rates['hoist']) > 0.1 and abs(rates['trolley']) > 0.1


@pytest.mark.parametrize('kind, spatial, extra', VARIANTS)
def test_joint_names_are_the_urdf_s_movable_joints_in_a_fixed_order(kind, spatial, extra):
    settings = dict({'absorber.kind': kind, 'model.spatial': spatial}, **extra)
    robot = yourdfpy.URDF.load(io.StringIO(urdf(settings)), load_meshes=False)
    names = description.joint_names(settings)
    assert sorted(names) == sorted(robot.actuated_joint_names)
    order = (description.PLANAR_JOINTS + description.LATERAL_JOINTS
             + description.TRAVEL_JOINTS)
    assert list(names) == [n for n in order if n in names]
    assert names[-2:] == ('trolley', 'bridge')
    assert ('absorber_swing' in names) == (kind != 'none')


def body_points(text, sim):
    """Return the FK of the absorber's mass links and the payload at the sim's joints."""
    robot = yourdfpy.URDF.load(io.StringIO(text), load_meshes=False)
    robot.update_cfg(joint_values(sim))
    return [tuple(robot.get_transform(link, 'suspension')[:3, 3]) for link in robot.link_map
            if link in ('absorber', 'payload') or '_mass' in link]


def drawn_points(sim):
    """Return where the engine has the absorber's masses and the payload (link order)."""
    return [_point3(p) for p in sim.geometry().absorber_masses] + [published_position(sim)]


@pytest.mark.parametrize('kind, change', [
    ('below', {'absorber.length': 17.5}),
    ('cable', {'absorber.payload_drop': 1.25}),
    ('tri_pendulum', {'absorber.arm_length': 2.5}),
    ('tri_pendulum', {'tuning.mode': 'optimal'}),
])
def test_the_crane_in_use_is_described_after_its_geometry_moved(kind, change):
    """``urdf(settings, crane)``: FK of the moved geometry; the geometry key sees the move."""
    sim = LiveSim({'absorber.kind': kind, 'payload.initial_angle': 0.1,
                   'tuning.mass_speed': 5.0, 'tuning.mass_acceleration': 50.0},
                  background=False)
    start = urdf(sim.settings, sim.rig.crane)
    assert start == urdf(sim.settings)              # at start: the configured crane
    key = description.geometry_key(sim.settings, sim.rig.crane)
    sim.submit(change)
    sim.run(1000)
    assert not sim.geometry_moving
    crane = sim.rig.crane
    assert description.geometry_key(sim.settings, crane) != key
    now = urdf(sim.settings, crane)
    drawn = drawn_points(sim)
    found = sorted(body_points(now, sim))
    assert len(found) == len(drawn) > 1
    for point, expected in zip(found, sorted(drawn)):
        assert point == pytest.approx(expected, abs=1e-6)
    stale = sorted(body_points(start, sim))
    assert max(math.dist(a, b) for a, b in zip(stale, sorted(drawn))) > 1e-3


def test_a_new_damping_keeps_the_geometry_key_and_the_urdf():
    sim = LiveSim({'absorber.kind': 'below'}, background=False)
    crane = sim.rig.crane
    key = description.geometry_key(sim.settings, crane)
    sim.submit({'absorber.damping': 2.0 * sim.settings['absorber.damping']})
    sim.run(20)
    assert sim.rig.crane is not crane and sim.rig.crane.absorber != crane.absorber
    assert description.geometry_key(sim.settings, sim.rig.crane) == key
    assert urdf(sim.settings, sim.rig.crane) == urdf(sim.settings, crane)


@pytest.mark.parametrize('option', ['-o', '--output', '--out'])
def test_the_description_command_writes_the_urdf_to_a_file(tmp_path, option, capsys):
    path = tmp_path / 'crane.urdf'
    assert description_tool.main(['--config', 'case2', option, str(path)]) == 0
    assert capsys.readouterr().out == ''
    text = path.read_text(encoding='utf-8')
    assert text == urdf(sim_tool.load_config(sim_tool.find_config('case2')))
    robot = yourdfpy.URDF.load(str(path), load_meshes=False)
    assert sorted(robot.actuated_joint_names) == sorted(
        description.joint_names({'absorber.kind': 'below'}))
