"""
The node's ``robot_description``: the URDF of the crane in use, again when its geometry changes.

Published at start (reliable, transient local, depth 1, as robot_state_publisher does: a late
subscriber gets the last one) from the crane the simulation steps, and again when that crane's
geometry comes to rest at a new value: a retune applied, an absorber length or mass,
``payload_drop``, a joint limit (:func:`crane_absorber.live.description.geometry_key`). While
the masses move (``LiveSim.geometry_moving``) nothing is published: the markers show them
moving; the description follows once they arrive. A change that moves nothing (a damping, a
hoist target) publishes nothing.

:meth:`DescriptionPublisher.check` runs once per tick and compares two object identities (the
crane in use and the settings dict, both replaced, never changed in place, when they change);
only when one changed does it compare the geometry key, and only a new key hands the URDF to a
worker thread: building the text (about 1 ms) never runs in the loop.
"""

import threading

from crane_absorber.live import description
from std_msgs.msg import String

JOIN_TIMEOUT = 2.0
"""Longest wait, s, for a URDF being built when the node closes."""


class DescriptionPublisher:
    """
    Publish the URDF of ``sim``'s crane on ``robot_description`` and follow its geometry.

    Parameters
    ----------
    node : rclpy.node.Node
        Creates the publisher (topic relative to its namespace).
    sim : crane_absorber.live.engine.LiveSim
        The simulation whose crane in use (``sim.rig.crane``) is described.
    qos : rclpy.qos.QoSProfile
        The topic's profile (transient local).

    """

    def __init__(self, node, sim, qos):
        """Create the publisher and publish the URDF of the crane in use now."""
        self._publisher = node.create_publisher(String, 'robot_description', qos)
        self._lock = threading.Lock()
        self._pending = None
        self._thread = None
        self._closed = False
        self.published = 0
        """How many URDFs were published (the first at start)."""
        crane, settings = sim.rig.crane, sim.settings
        self._crane, self._settings = crane, settings
        self._key = description.geometry_key(settings, crane)
        self.text = description.urdf(settings, crane)
        """The URDF published last."""
        self._publish(self.text)

    def _publish(self, text):
        self._publisher.publish(String(data=text))
        self.published += 1

    def check(self, sim):
        """Hand the crane to the worker if its geometry changed and is at rest (per tick)."""
        rig = sim.rig
        crane, settings = rig.crane, sim.settings
        if crane is self._crane and settings is self._settings:
            return
        if rig.geometry_moving:
            return                              # again once the masses have arrived
        self._crane, self._settings = crane, settings
        key = description.geometry_key(settings, crane)
        if key == self._key:
            return
        self._key = key
        described = {n: settings[n] for n in description.DESCRIBED_SETTINGS if n in settings}
        with self._lock:
            if self._closed:
                return
            self._pending = (described, crane)   # the latest wins
            if self._thread is None:
                self._thread = threading.Thread(target=self._build, name='robot_description',
                                                daemon=True)
                self._thread.start()

    def _build(self):
        """Worker: build and publish the URDF of each pending crane until none is left."""
        ended = False
        try:
            while True:
                with self._lock:
                    job, self._pending = self._pending, None
                    if job is None or self._closed:
                        self._thread = None      # in the lock: check() starts the next one
                        ended = True
                        return
                text = description.urdf(*job)
                if text != self.text:     # close() waits for this publication to end
                    self.text = text
                    self._publish(text)
        finally:
            if not ended:                 # raised: the next change starts a new worker
                with self._lock:
                    self._thread = None

    def wait(self, timeout=JOIN_TIMEOUT):
        """Wait until no URDF is being built; return True if none is."""
        with self._lock:
            thread = self._thread
        if thread is not None:
            thread.join(timeout)
            return not thread.is_alive()
        return True

    def close(self):
        """Publish nothing more; wait for a URDF being built (before the node is destroyed)."""
        with self._lock:
            self._closed = True
        self.wait()
