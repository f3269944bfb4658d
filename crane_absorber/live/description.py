"""
The robot description (URDF) of the configured crane, for robot_state_publisher and RViz.

:func:`urdf` turns settings (a config file's values, or the node's complete settings) into a
URDF whose movable joints are exactly the node's ``joint_states`` names (:func:`joint_names`),
with the values it publishes (:data:`JOINT_TELEMETRY`):

- ``bridge`` (y) and ``trolley`` (x): prismatic, from the link ``crane`` to ``suspension``
  (the frames of ``suspension/position`` and of ``payload/position``, REP 103 axes); their
  values are the travel's position (m) and speed (m/s);
- the cable from the suspension point: ``<body>_swing`` about -y (positive towards +x), in
  space after ``<body>_swing_lateral`` about +x (positive towards +y): the model's Cardan
  pair, the cable direction (sin th, cos th sin ps, -cos th cos ps); ``<body>`` is the
  absorber with ``cable`` (Case I: the absorber is the mass at the hub) and the payload
  otherwise;
- ``hoist``: prismatic along the cable, its value the cable length (suspension point to hub);
- the second body, whose published angles are absolute (from the downward vertical): two
  mimic joints first turn the hub's frame back upright (``hub_level``, ``hub_level_lateral``),
  then the body's own swing joints as above: the payload's cable with ``cable``, the hanging
  absorber with ``below``, the tri-pendulum unit(s) with ``tri_pendulum`` (a unit swings in
  its vertical plane at ``absorber.heading``; the second unit in the plane at heading + 90
  deg, ``absorber_swing_lateral`` positive towards the heading + 90 deg);
- a link ``payload`` at the point ``payload/position`` publishes.

Without absorber (``none``) there is no ``absorber_swing``; with one tri-pendulum unit in
space, no ``absorber_swing_lateral``: a joint the crane lacks is neither in the URDF nor in
``joint_states``.

The geometry is the crane's given (``crane``: the node passes the crane in use, its absorber
retuned or moved), else the one the settings configure (the ``description`` command's). The
node publishes the URDF again when the geometry changes and comes to rest (a retune applied,
an absorber length or mass, ``payload_drop``; see :func:`geometry_key`). The visuals are sized
from the configuration (payload and masses as solids of a nominal density). No ROS in here.
"""

import dataclasses
import math
import operator
import xml.etree.ElementTree as ET

from crane_absorber.live.settings import build_crane, complete_settings

ROBOT_NAME = 'crane_absorber'
PAYLOAD_DENSITY = 1000.0
"""kg/m^3: the payload drawn as a cube of this density (cage, hook and load together)."""
MASS_DENSITY = 7850.0
"""kg/m^3: an absorber mass drawn as a steel sphere."""
TRAVEL_LIMIT = 1.0e6
"""m: the trolley's and bridge's joint limits (the simulation bounds neither travel)."""

DOWN = (0.0, 0.0, -1.0)
SWING_AXIS = (0.0, -1.0, 0.0)       # a positive angle swings the body towards +x
LATERAL_AXIS = (1.0, 0.0, 0.0)      # a positive angle swings the body towards +y

PLANAR_JOINTS = ('payload_swing', 'absorber_swing', 'hoist')
"""The swing and hoist joints of the plane, in ``joint_states`` order."""
LATERAL_JOINTS = ('payload_swing_lateral', 'absorber_swing_lateral')
"""The out-of-plane angles of the spatial model (positive towards +y), after the planar."""
TRAVEL_JOINTS = ('trolley', 'bridge')
"""The prismatic travel joints (x, y), last in ``joint_states``."""
JOINT_TELEMETRY = {
    'payload_swing': ('payload_angle', 'payload_rate'),
    'absorber_swing': ('absorber_angle', 'absorber_rate'),
    'hoist': ('cable_length', 'hoist_speed'),
    'payload_swing_lateral': ('payload_lateral', 'payload_lateral_rate'),
    'absorber_swing_lateral': ('absorber_lateral', 'absorber_lateral_rate'),
}
"""The :class:`~crane_absorber.live.outputs.Telemetry` fields (position, velocity) of each
swing and hoist joint; ``trolley`` and ``bridge``: ``LiveSim.travel.position`` and
``.velocity``."""
DESCRIBED_SETTINGS = ('model.spatial', 'payload.cable_length', 'trolley.max_speed',
                      'bridge.max_speed', 'hoist.min_length', 'hoist.max_length',
                      'hoist.max_speed', 'absorber.heading', 'absorber.second_unit')
"""The settings the URDF reads besides the crane (the two absorber ones where the kind has
them): with the crane's geometry, what :func:`geometry_key` compares."""

COLORS = {'steel': (0.55, 0.57, 0.6, 1.0), 'cable': (0.15, 0.15, 0.15, 1.0),
          'payload': (0.9, 0.6, 0.1, 1.0), 'absorber': (0.1, 0.4, 0.85, 1.0)}


def _text(values):
    """Return numbers as URDF attribute text (each as ``repr``: exact)."""
    return ' '.join(repr(float(v)) for v in values)


class _Builder:
    """The URDF's elements, link by link and joint by joint."""

    def __init__(self, name):
        self.robot = ET.Element('robot', name=name)
        for material, rgba in COLORS.items():
            ET.SubElement(ET.SubElement(self.robot, 'material', name=material), 'color',
                          rgba=_text(rgba))

    def link(self, name, shape=None, origin=(0.0, 0.0, 0.0), material='steel'):
        """Add a link; ``shape``: ('box', (x, y, z)), ('sphere', r), ('cylinder', r, length)."""
        link = ET.SubElement(self.robot, 'link', name=name)
        if shape is not None:
            visual = ET.SubElement(link, 'visual')
            ET.SubElement(visual, 'origin', xyz=_text(origin), rpy='0.0 0.0 0.0')
            geometry = ET.SubElement(visual, 'geometry')
            if shape[0] == 'box':
                ET.SubElement(geometry, 'box', size=_text(shape[1]))
            elif shape[0] == 'sphere':
                ET.SubElement(geometry, 'sphere', radius=_text(shape[1:]))
            else:
                ET.SubElement(geometry, 'cylinder', radius=_text(shape[1:2]),
                              length=_text(shape[2:]))
            ET.SubElement(visual, 'material', name=material)
        return name

    def joint(self, name, kind, parent, child, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0),
              axis=None, limit=None, mimic=None):
        """Add a joint; ``limit``: (lower, upper, velocity); ``mimic``: (joint, multiplier)."""
        joint = ET.SubElement(self.robot, 'joint', name=name, type=kind)
        ET.SubElement(joint, 'parent', link=parent)
        ET.SubElement(joint, 'child', link=child)
        ET.SubElement(joint, 'origin', xyz=_text(xyz), rpy=_text(rpy))
        if axis is not None:
            ET.SubElement(joint, 'axis', xyz=_text(axis))
        if limit is not None:
            ET.SubElement(joint, 'limit', lower=repr(float(limit[0])),
                          upper=repr(float(limit[1])), effort='0.0',
                          velocity=repr(float(limit[2])))
        if mimic is not None:
            ET.SubElement(joint, 'mimic', joint=mimic[0], multiplier=repr(float(mimic[1])),
                          offset='0.0')

    def text(self):
        """Return the URDF document."""
        ET.indent(self.robot, space='  ')
        return '<?xml version="1.0"?>\n' + ET.tostring(self.robot, encoding='unicode') + '\n'


def _cube(mass, density):
    """Return the side of a cube of ``mass`` kg at ``density`` kg/m^3."""
    return (mass / density) ** (1.0 / 3.0)


def _sphere(mass, density):
    """Return the radius of a sphere of ``mass`` kg at ``density`` kg/m^3."""
    return (3.0 * mass / (4.0 * math.pi * density)) ** (1.0 / 3.0)


def _swing(b, body, parent, spatial, cable=None, radius=0.0):
    """
    Add ``body``'s swing joint(s) from ``parent``; return the swung link.

    ``cable``: the length of a cylinder drawn down the swung link (none if None).
    """
    if spatial:
        lateral = b.link(f'{body}_lateral')
        b.joint(f'{body}_swing_lateral', 'continuous', parent, lateral, axis=LATERAL_AXIS)
        parent = lateral
    shape = None if cable is None else ('cylinder', radius, cable)
    swung = b.link(f'{body}_cable', shape, (0.0, 0.0, -0.5 * (cable or 0.0)), 'cable')
    b.joint(f'{body}_swing', 'continuous', parent, swung, axis=SWING_AXIS)
    return swung


def _level(b, first, spatial):
    """Add the mimic joints that turn the hub's frame back upright; return the upright link."""
    upright = b.link('hub_level')
    if spatial:
        half = b.link('hub_level_half')
        b.joint('hub_level', 'continuous', 'hub', half, axis=SWING_AXIS,
                mimic=(f'{first}_swing', -1.0))
        b.joint('hub_level_lateral', 'continuous', half, upright, axis=LATERAL_AXIS,
                mimic=(f'{first}_swing_lateral', -1.0))
    else:
        b.joint('hub_level', 'continuous', 'hub', upright, axis=SWING_AXIS,
                mimic=(f'{first}_swing', -1.0))
    return upright


def _units(settings, spatial):
    """
    Return ``(joint, yaw, axis)`` of each tri-pendulum unit.

    ``yaw``: the REP 103 heading (from +x towards +y) of the unit plane's axis along which
    the model's angle swings the unit; the second unit's is the heading - 90 deg (the model's
    +90 deg in its own y, which is REP 103's -y), and its published angle is minus the
    model's (positive towards the heading + 90 deg): hence its joint turns about +y.
    """
    heading = settings.get('absorber.heading', 0.0) if spatial else 0.0
    units = [('absorber_swing', heading, SWING_AXIS)]
    if spatial and settings.get('absorber.second_unit', False):
        units.append(('absorber_swing_lateral', heading - 0.5 * math.pi, (0.0, 1.0, 0.0)))
    return units


def joint_names(settings):
    """
    Return the movable (non-mimic) joints of the URDF of ``settings``, in ``joint_states`` order.

    ``payload_swing``, ``absorber_swing`` (with an absorber), ``hoist``; with ``model.spatial``
    then ``payload_swing_lateral`` and ``absorber_swing_lateral`` (``cable``, ``below``, or two
    tri-pendulum units); last ``trolley`` and ``bridge``. Fixed for a run: the settings it
    reads (``absorber.kind``, ``model.spatial``, ``absorber.second_unit``) are read-only.
    """
    settings = complete_settings(settings)
    kind = settings['absorber.kind']
    names = [n for n in PLANAR_JOINTS if kind != 'none' or n != 'absorber_swing']
    if settings['model.spatial']:
        names.append('payload_swing_lateral')
        if kind in ('cable', 'below') or settings.get('absorber.second_unit', False):
            names.append('absorber_swing_lateral')
    return tuple(names) + TRAVEL_JOINTS


def telemetry_getters(names):
    """
    Return ``(positions, velocities)``: each maps a Telemetry to the tuple of its joints' values.

    ``names``: :func:`joint_names` (at least ``payload_swing`` and ``hoist``); the swing and
    hoist joints' (:data:`JOINT_TELEMETRY`), in that order, without ``trolley`` and ``bridge``
    (last in ``names``: their values follow, from the travel).
    """
    fields = [JOINT_TELEMETRY[n] for n in names if n not in TRAVEL_JOINTS]
    return (operator.attrgetter(*(p for p, _ in fields)),
            operator.attrgetter(*(v for _, v in fields)))


def geometry_key(settings, crane):
    """
    Return what :func:`urdf` of ``settings`` and ``crane`` reads: equal keys, equal URDFs.

    The :data:`DESCRIBED_SETTINGS`, the payload's mass and cable length, the absorber's fields
    but its damping (a new damping moves nothing).
    """
    absorber = crane.absorber
    fields = tuple((f.name, getattr(absorber, f.name)) for f in dataclasses.fields(absorber)
                   if not f.name.startswith('damping'))
    return (tuple(settings.get(n) for n in DESCRIBED_SETTINGS), crane.kind,
            crane.payload.mass, crane.payload.cable_length, type(absorber), fields)


def urdf(settings, crane=None):
    """
    Return the URDF (text) of the crane of ``settings``.

    Parameters
    ----------
    settings : dict
        Settings by name (``absorber.kind``, ``payload.cable_length``, ...), as a config file
        gives them; the missing ones take their defaults. Checked as the node checks them
        (:class:`~crane_absorber.errors.ParameterError` for a bad one). With ``crane``: the
        complete settings (only the :data:`DESCRIBED_SETTINGS` are read).
    crane : crane_absorber.model.Crane, optional
        The crane to describe (the node's in use: its absorber possibly retuned); by default
        the one the settings configure.

    """
    if crane is None:
        settings = complete_settings(settings)
        crane, _ = build_crane(settings)
    settings = {n: settings[n] for n in DESCRIBED_SETTINGS if n in settings}
    spatial = bool(settings['model.spatial'])
    kind = crane.kind
    absorber = crane.absorber
    length = settings['payload.cable_length']
    scale = 0.01 * length                          # cable radius, carriage sizes
    b = _Builder(ROBOT_NAME)
    b.link('crane')
    b.link('bridge_carriage', ('box', (4.0 * scale, 20.0 * scale, 2.0 * scale)))
    b.joint('bridge', 'prismatic', 'crane', 'bridge_carriage', axis=(0.0, 1.0, 0.0),
            limit=(-TRAVEL_LIMIT, TRAVEL_LIMIT, settings['bridge.max_speed']))
    b.link('suspension', ('box', (10.0 * scale, 6.0 * scale, 3.0 * scale)))
    b.joint('trolley', 'prismatic', 'bridge_carriage', 'suspension', axis=(1.0, 0.0, 0.0),
            limit=(-TRAVEL_LIMIT, TRAVEL_LIMIT, settings['trolley.max_speed']))
    first = 'absorber' if kind == 'cable' else 'payload'
    swung = _swing(b, first, 'suspension', spatial, length, scale)
    b.link('hub')
    b.joint('hoist', 'prismatic', swung, 'hub', axis=DOWN,
            limit=(settings['hoist.min_length'], settings['hoist.max_length'],
                   settings['hoist.max_speed']))
    side = _cube(crane.payload.mass, PAYLOAD_DENSITY)
    payload_shape = ('box', (side, side, side))
    if kind == 'none':
        b.link('payload', payload_shape, material='payload')
        b.joint('payload_mount', 'fixed', 'hub', 'payload')
        return b.text()
    upright = _level(b, first, spatial)
    if kind == 'cable':
        b.link('absorber', ('sphere', _sphere(absorber.mass, MASS_DENSITY)),
               material='absorber')
        b.joint('absorber_mount', 'fixed', 'hub', 'absorber')
        drop = absorber.payload_drop
        lower = _swing(b, 'payload', upright, spatial, drop, scale)
        b.link('payload', payload_shape, material='payload')
        b.joint('payload_mount', 'fixed', lower, 'payload', xyz=(0.0, 0.0, -drop))
        return b.text()
    b.link('payload', payload_shape, material='payload')
    b.joint('payload_mount', 'fixed', 'hub', 'payload')
    if kind == 'below':
        arm = _swing(b, 'absorber', upright, spatial, absorber.length, scale)
        b.link('absorber', ('sphere', _sphere(absorber.mass, MASS_DENSITY)),
               material='absorber')
        b.joint('absorber_mount', 'fixed', arm, 'absorber', xyz=(0.0, 0.0, -absorber.length))
        return b.text()
    offset = crane.reduce().offset
    for u, (name, yaw, axis) in enumerate(_units(settings, spatial), start=1):
        plane = b.link(f'absorber_unit{u}_plane')
        b.joint(f'absorber_unit{u}_heading', 'fixed', upright, plane, rpy=(0.0, 0.0, yaw))
        hub = b.link(f'absorber_unit{u}')
        b.joint(name, 'continuous', plane, hub, axis=axis)
        for k, a in enumerate(absorber.arms(), start=1):
            # About -y by the arm's angle from the unit's reference axis (rpy's pitch is +y).
            arm = b.link(f'absorber_unit{u}_arm{k}', ('cylinder', 0.5 * scale, a.distance),
                         (0.0, 0.0, -0.5 * a.distance))
            b.joint(f'absorber_unit{u}_arm{k}_mount', 'fixed', hub, arm,
                    rpy=(0.0, offset - a.angle, 0.0))
            mass = b.link(f'absorber_unit{u}_mass{k}', ('sphere', _sphere(a.mass, MASS_DENSITY)),
                          material='absorber')
            b.joint(f'absorber_unit{u}_mass{k}_mount', 'fixed', arm, mass,
                    xyz=(0.0, 0.0, -a.distance))
    return b.text()
