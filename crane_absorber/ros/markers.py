"""
The node's ``markers`` topic: the cable, the payload, the absorber's masses and arms.

:class:`Markers` packs the ``visualization_msgs/MarkerArray`` of the crane's geometry
(:meth:`crane_absorber.live.engine.LiveSim.geometry`) as CDR bytes from a
:class:`.wire.Template`, made again when the geometry's shape (number of points) or the frame
id changes. Planar markers have their points in x and z, spatial ones in x, y and z.
"""

from builtin_interfaces.msg import Time
from crane_absorber.ros import wire
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

NAMESPACE = 'crane_absorber'
"""The markers' ``ns``."""


def point2(p):
    """Return the Point of a planar marker point (x, z)."""
    return Point(x=p[0], z=p[1])


def point3(p):
    """Return the Point of a spatial marker point (x, y, z)."""
    return Point(x=p[0], y=p[1], z=p[2])


class Markers:
    """
    The MarkerArray of the crane, packed from a template.

    Parameters
    ----------
    spatial : bool
        Points in three dimensions (``model.spatial``), else in x and z.
    frame_id : str
        The markers' frame.

    """

    def __init__(self, spatial, frame_id):
        self.spatial = spatial
        self._frame_id = frame_id
        self._template = None       # (shape, Template)

    @property
    def frame_id(self):
        """Return the markers' frame (set: the template is made again at the next message)."""
        return self._frame_id

    @frame_id.setter
    def frame_id(self, frame_id):
        self._frame_id = frame_id
        self._template = None

    def pack(self, geometry, sec, nanosec):
        """Return the CDR bytes of the MarkerArray of ``geometry`` stamped (sec, nanosec)."""
        links = [p for link in geometry.absorber_links for p in link]
        shape = (len(geometry.cable), len(geometry.absorber_masses), len(links))
        if self._template is None or self._template[0] != shape:
            self._template = shape, self.template(geometry, links)
        numbers = [sec, nanosec]
        for p in geometry.cable:
            numbers.extend(p)
        numbers += (sec, nanosec)
        numbers.extend(geometry.payload)
        if geometry.absorber_masses:
            numbers += (sec, nanosec)
            for p in geometry.absorber_masses:
                numbers.extend(p)
        if links:
            numbers += (sec, nanosec)
            for p in links:
                numbers.extend(p)
        return self._template[1].pack(*numbers)

    def template(self, geometry, links):
        """
        Return the :class:`.wire.Template` of the markers of ``geometry``'s shape.

        Its numbers: each marker's stamp then its points' coordinates (x, z in the plane; the
        payload's position for the payload's cube), in the order of the markers.
        """
        cable, payload, masses, links_marker = self.new_markers()
        dims = 3 if self.spatial else 2
        codes = []

        def numbers(count):
            first = len(codes)
            codes.extend('d' * count)
            return [wire.sentinel('d', first + i) for i in range(count)]

        def stamp(marker):
            marker.header.stamp = Time(sec=wire.sentinel('i', len(codes)),
                                       nanosec=wire.sentinel('I', len(codes) + 1))
            codes.extend('iI')

        def points(count):
            values = numbers(dims * count)
            point = point3 if self.spatial else point2
            return [point(values[i:i + dims]) for i in range(0, len(values), dims)]

        stamp(cable)
        cable.points = points(len(geometry.cable))
        stamp(payload)
        position = payload.pose.position
        if self.spatial:
            position.x, position.y, position.z = numbers(3)
        else:
            position.x, position.z = numbers(2)
        array = MarkerArray(markers=[cable, payload])
        if geometry.absorber_masses:
            stamp(masses)
            masses.points = points(len(geometry.absorber_masses))
            array.markers.append(masses)
        if links:
            stamp(links_marker)
            links_marker.points = points(len(links))
            array.markers.append(links_marker)
        return wire.Template(array, ''.join(codes))

    def new_markers(self):
        """Return new (cable, payload, absorber masses, absorber arms) markers, no points."""
        def marker(marker_id, kind, color, scale):
            m = Marker(id=marker_id, type=kind, action=Marker.ADD, ns=NAMESPACE)
            m.header.frame_id = self._frame_id
            m.pose.orientation.w = 1.0
            m.scale.x = m.scale.y = m.scale.z = scale
            m.color = ColorRGBA(r=color[0], g=color[1], b=color[2], a=1.0)
            return m

        return (marker(0, Marker.LINE_STRIP, (0.8, 0.8, 0.8), 0.05),
                marker(1, Marker.CUBE, (0.95, 0.6, 0.1), 1.2),
                marker(2, Marker.SPHERE_LIST, (0.2, 0.5, 0.95), 0.4),
                marker(3, Marker.LINE_LIST, (0.3, 0.3, 0.9), 0.06))


__all__ = ['Markers', 'NAMESPACE', 'point2', 'point3']
