"""
The robot description (crane_absorber/live/description.py) against the engine it describes.

The forward kinematics is yourdfpy's (a third-party URDF library): the URDF with the joint
values the node publishes (``joint_states``: the telemetry's angles and cable length, the
trolley and bridge from ``travel.position``) puts the link ``payload`` where
``payload/position`` says, and the absorber's masses where the markers draw them, while the
crane hoists and travels.
"""

import io
import math
import pathlib

from crane_absorber import cases
from crane_absorber.live.description import urdf
from crane_absorber.live.engine import LiveSim
from crane_absorber.tools import sim as sim_tool
import pytest

yourdfpy = pytest.importorskip('yourdfpy')

CONFIGS = sorted(p.stem for p in (pathlib.Path(__file__).resolve().parents[2] / 'config')
                 .glob('*.yaml'))
VARIANTS = [(kind, spatial, {}) for kind in cases.KINDS for spatial in (False, True)]
VARIANTS += [('tri_pendulum', True, {'absorber.heading': 0.4, 'absorber.second_unit': True}),
             ('tri_pendulum', True, {'absorber.heading': -1.1})]


def joint_values(sim):
    """Return the joint values the node publishes (ros/node.py ``_publish_due``), by name."""
    tel = sim.telemetry()
    values = {'payload_swing': tel.payload_angle, 'absorber_swing': tel.absorber_angle,
              'hoist': tel.cable_length}
    if sim.spatial:
        values.update(payload_swing_lateral=tel.payload_lateral,
                      absorber_swing_lateral=tel.absorber_lateral)
    values['trolley'], values['bridge'] = sim.travel.position
    return values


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
    actuated = set(robot.actuated_joint_names)
    seen = []
    for _ in range(steps):
        sim.run(chunk)
        values = joint_values(sim)
        assert actuated <= set(values), actuated - set(values)
        robot.update_cfg({name: values[name] for name in robot.actuated_joint_names})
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
