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

With ``description.state_publisher`` set (a node name, e.g. ``robot_state_publisher``, relative
to the node's namespace) every URDF published is also set as that node's ``robot_description``
parameter through its ``set_parameters`` service (:class:`StatePublisherSync`):
robot_state_publisher then parses it again and sends the fixed joints' TF (the absorber's arms)
of the crane in use. Nothing waits for it in the loop: the tick looks, while a URDF is to be
handed on, whether the service is there (a graph lookup of a few microseconds), sends the
request (``call_async``) and reads its answer in a done callback. A service not there within
:data:`SERVICE_WAIT`, a request not answered within :data:`ANSWER_WAIT`, or a refusal give one
WARN line (at most one per :data:`WARN_PERIOD`, with the count of those left out); that URDF
is then dropped, and the next publication tries again.
"""

import threading
import time

from crane_absorber.errors import cut, shown
from crane_absorber.live import description
from crane_absorber.ros.commands import RejectionLog
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from std_msgs.msg import String

JOIN_TIMEOUT = 2.0
"""Longest wait, s, for a URDF being built when the node closes."""
SERVICE_WAIT = 5.0
"""Longest wait, s of wall-clock time, for the state publisher's service after a publication."""
ANSWER_WAIT = 5.0
"""Longest wait, s of wall-clock time, for the answer to a ``set_parameters`` request."""
WARN_PERIOD = 10.0
"""Least time, s, between two warnings of the state publisher's parameter."""
PARAMETER = 'robot_description'
"""robot_state_publisher's parameter that holds the URDF."""


class StatePublisherSync:
    """
    Set each URDF published as another node's ``robot_description`` parameter, off the loop.

    Parameters
    ----------
    node : rclpy.node.Node
        Creates the ``set_parameters`` client and logs.
    name : str
        The node to set (``description.state_publisher``: relative to the node's namespace,
        or absolute).
    clock : callable
        Monotonic clock, s.

    """

    def __init__(self, node, name, clock=time.monotonic):
        """Create the client of ``<name>/set_parameters``."""
        self.service = node.resolve_service_name(f'{name}/set_parameters')
        """The service's full name."""
        self._client = node.create_client(SetParameters, self.service)
        self._logger = node.get_logger()
        self._warnings = RejectionLog(WARN_PERIOD, clock)
        self._clock = clock
        self._lock = threading.Lock()
        self._offer = None             # (text, deadline): the URDF to hand on next
        self._future = None            # the request in flight
        self._sent_at = 0.0
        self._closed = False
        self.busy = False
        """True while a URDF waits for the service or its answer (the tick polls then)."""
        self.sent = 0
        """Requests sent."""
        self.accepted = 0
        """Requests the state publisher accepted."""
        self.warnings = 0
        """URDFs not handed on (no service, no answer, refused), each warned or counted."""

    def offer(self, text):
        """Hand ``text`` on at the next polls (any thread); a newer text replaces an older one."""
        with self._lock:
            if self._closed:
                return
            self._offer = (text, self._clock() + SERVICE_WAIT)
            self.busy = True

    def poll(self):
        """Send the URDF offered once the service is there, or give it up (the tick; no wait)."""
        now = self._clock()
        with self._lock:
            future = self._future
            if future is not None:
                if future.done() or now - self._sent_at <= ANSWER_WAIT:
                    return              # one request at a time: its answer comes first
                self._future = None     # given up: its answer, if any, is ignored
            offer = self._offer
            ready = offer is not None and self._client.service_is_ready()
            taken = offer is not None and (ready or now > offer[1])
            if taken:
                self._offer = None
            self.busy = self._offer is not None
        if future is not None:
            self._client.remove_pending_request(future)
            future.cancel()
            self._warn(f'{self.service} did not answer within {ANSWER_WAIT:g} s')
        if not taken:
            return                      # nothing offered, or the service not there yet
        if not ready:
            self._warn(f'no service {self.service} within {SERVICE_WAIT:g} s')
            return
        request = SetParameters.Request(
            parameters=[Parameter(PARAMETER, value=offer[0]).to_parameter_msg()])
        future = self._client.call_async(request)
        with self._lock:
            self._future, self._sent_at = future, now
            self.busy = True
        self.sent += 1
        future.add_done_callback(self._answered)

    def _answered(self, future):
        """Done callback: count the answer; warn of a refusal."""
        with self._lock:
            if future is not self._future:
                return                  # given up already
            self._future = None
            self.busy = self._offer is not None
        if future.cancelled():
            return
        error = future.exception()
        if error is not None:
            self._warn(f'{self.service} failed: {cut(str(error), 200)}')
            return
        results = future.result().results
        if len(results) == 1 and results[0].successful:
            self.accepted += 1
            return
        reason = results[0].reason if results else 'no result'
        self._warn(f'{self.service} refused it: {shown(reason)}')

    def _warn(self, what):
        self.warnings += 1
        suppressed = self._warnings.admit('state_publisher')
        if suppressed is None:
            return
        more = f' (and {suppressed} more since the last warning)' if suppressed else ''
        self._logger.warning(
            f'description.state_publisher: {what}: its {PARAMETER} stays the URDF it had '
            f'(tried again at the next robot_description){more}')

    def close(self):
        """Hand nothing more on."""
        with self._lock:
            self._closed = True
            self._offer = None
        self.busy = False


class DescriptionPublisher:
    """
    Publish the URDF of ``sim``'s crane on ``robot_description`` and follow its geometry.

    With ``sim.settings['description.state_publisher']`` set, each URDF published is also
    handed to that node's ``robot_description`` parameter (:attr:`sync`).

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
        target = sim.settings.get('description.state_publisher', '')
        self.sync = StatePublisherSync(node, target) if target else None
        """The :class:`StatePublisherSync` of ``description.state_publisher``, or None."""
        crane, settings = sim.rig.crane, sim.settings
        self._crane, self._settings = crane, settings
        self._key = description.geometry_key(settings, crane)
        self.text = description.urdf(settings, crane)
        """The URDF published last."""
        self._publish(self.text)

    def _publish(self, text):
        self._publisher.publish(String(data=text))
        self.published += 1
        if self.sync is not None:
            self.sync.offer(text)

    def check(self, sim):
        """Hand the crane to the worker if its geometry changed and is at rest (per tick)."""
        sync = self.sync
        if sync is not None and sync.busy:
            sync.poll()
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
        if self.sync is not None:
            self.sync.close()
