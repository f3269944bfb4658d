"""
The node's sway estimator: a measured sway topic in, ``estimator/estimate`` out.

With ``estimator.enabled`` the node subscribes to ``estimator.topic`` (a sensor_msgs
JointState whose ``estimator.joint`` position is the payload's swing angle, or an Imu whose
orientation's rotation about y is) through its :class:`~crane_absorber.ros.inbox.Inbox`: the
tick takes what waits (the history keeps 50 messages: half a second of a 100 Hz sensor) and
hands each sample to :class:`crane_absorber.live.estimator.SwayEstimator` (a bin update,
microseconds). A sample that is not finite, not after the last one, or without the joint is
counted and rejected with the node's rejection warning (one a second at most); the
estimator's state is unchanged. The time of a sample is its header stamp (the node's clock
when the stamp is zero).

At ``estimator.publish_rate`` the tick copies the estimator (:meth:`SwayEstimator.snapshot`)
and a worker thread computes the estimate from the copy (and, with an absorber, its own
frequency and coupling from the crane in use: a linearisation), so the loop never waits for
it. The next tick after it is done publishes it as a std_msgs/Float64MultiArray with one
layout dimension whose label lists :data:`FIELDS`, hands the absorber values to the
estimator and, with ``tuning.source: measured``, a usable length (no forced line, standard
deviation at most 1 %: :func:`~crane_absorber.live.estimator.usable_length`) to
:meth:`LiveSim.set_measured_length`, which retunes the absorber the way a hoist command does.

A locked absorber (``absorber.locked``, the ``absorber/lock`` service) leaves the payload one
mode, so the two-mode model does not describe the crane then: while it is locked the samples
are set aside (counted, not fitted), the estimates published are NaN with ``locked`` 1.0 and
no measured length reaches the retune; an estimate under way when the lock came is dropped.
Locking and unlocking each restart the estimator: after the unlock its history starts afresh
(the bins from before the unlock are of another system).
"""

from concurrent.futures import ThreadPoolExecutor
import math
import time

from crane_absorber.live import estimator
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

FIELDS = ('frequency_hz', 'frequency_var', 'damping_ratio', 'damping_var', 'cable_length_m',
          'cable_length_var', 'forced', 'samples', 'locked')
"""The values of ``estimator/estimate``, in order (forced, locked: 1.0 or 0.0; nan: no answer)."""

SWAY_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.BEST_EFFORT,
                      history=HistoryPolicy.KEEP_LAST)
ESTIMATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def start(node):
    """Return the node's :class:`SwayLink` with ``estimator.enabled``, else None."""
    if not node.sim.settings['estimator.enabled']:
        return None
    return SwayLink(node)


class SwayLink:
    """The estimator of one node: subscription, worker, publication (module docstring)."""

    def __init__(self, node):
        """Subscribe, create the publisher and the worker thread."""
        s = node.sim.settings
        self.node = node
        self.sim = node.sim
        self.estimator = estimator.for_settings(s, self.sim.kind)
        self.topic = s['estimator.topic']
        self.joint = s['estimator.joint']
        self.period = 1.0 / s['estimator.publish_rate']
        self.rejected = {}              # reason -> count
        self.accepted = 0
        self.published = 0
        self.used = 0                   # estimates handed to the retune
        self.locked = False             # the absorber locked: samples set aside, no estimate
        self.set_aside = 0              # samples that came while it was locked
        self.restarts = 0               # lock or unlock: the estimator started afresh
        self._generation = 0            # of the estimator the estimate under way came from
        self.last = estimator.nothing()
        self._crane = None
        self._coupling = None
        self._future = None
        self._next = time.monotonic()
        if self.estimator.modes == 2:    # the absorber known from the start (not on the loop)
            self._set_coupling(*self._coupling_of(self.sim.rig.crane))
        msg_type = Imu if s['estimator.message_type'] == 'Imu' else JointState
        take = self._on_imu if msg_type is Imu else self._on_joints
        node._subs.subscribe(msg_type, self.topic, take, SWAY_QOS)
        self.publisher = node.create_publisher(Float64MultiArray, 'estimator/estimate',
                                               ESTIMATE_QOS)
        self._pool = ThreadPoolExecutor(1, thread_name_prefix='sway-estimate')

    # -- samples (the tick) -----------------------------------------------------------------

    def _time(self, stamp):
        if stamp.sec == 0 and stamp.nanosec == 0:
            return self.node.get_clock().now().nanoseconds * 1e-9
        return stamp.sec + stamp.nanosec * 1e-9

    def _locked_now(self):
        """Return whether the absorber is locked; restart the estimator when that changed."""
        locked = bool(self.sim.settings.get('absorber.locked', False))
        if locked != self.locked:
            self.locked = locked
            self._restart()
        return locked

    def _restart(self):
        """Start the estimator afresh (no bin kept) with the absorber values known."""
        self.estimator = estimator.for_settings(self.sim.settings, self.sim.kind)
        self._generation += 1
        self.restarts += 1
        self.last = estimator.nothing()
        if self.estimator.modes == 2 and self._coupling is not None:
            self._set_coupling(*self._coupling)

    def _add(self, stamp, angle):
        if self._locked_now():
            self.set_aside += 1
            return
        reason = self.estimator.add(self._time(stamp), angle)
        if not reason:
            self.accepted += 1
            return
        self._reject(reason, f'a sample with angle {angle!r}')

    def _reject(self, reason, what):
        self.rejected[reason] = self.rejected.get(reason, 0) + 1
        self.node._reject(self.topic, f'{what}: {reason} (expected a finite swing angle, rad, '
                                      'stamped after the last sample); not used')

    def _on_joints(self, msg):
        try:
            index = list(msg.name).index(self.joint)
            angle = float(msg.position[index])
        except (ValueError, IndexError):
            self._reject('missing joint', f'a JointState without a position of '
                                          f'{self.joint!r}')
            return
        self._add(msg.header.stamp, angle)

    def _on_imu(self, msg):
        q = msg.orientation
        self._add(msg.header.stamp, estimator.imu_angle(q.x, q.y, q.z, q.w))

    # -- estimates (a worker) ---------------------------------------------------------------

    def _coupling_of(self, crane):
        """Return (Omega2, kappa, zeta2) of ``crane`` (cached on the crane in use)."""
        if crane is not self._crane:
            self._crane, self._coupling = crane, estimator.absorber_coupling(crane)
        return self._coupling

    def _set_coupling(self, omega2, kappa, zeta2):
        if omega2 > 0.0 and 0.0 <= kappa < 1.0 and 0.0 <= zeta2 < 1.0:
            self.estimator.set_absorber(omega2, kappa, zeta2)

    def _compute(self, snapshot, crane, generation):
        coupling = self._coupling_of(crane) if snapshot.modes == 2 else None
        return snapshot.estimate(), coupling, generation

    def tick(self, now=None):
        """Publish a finished estimate; start the next one when due (never waits)."""
        locked = self._locked_now()
        future = self._future
        if future is not None and future.done():
            self._future = None
            estimate, coupling, generation = future.result()
            if coupling is not None:
                self._set_coupling(*coupling)
            if generation == self._generation:      # else: from before a lock or an unlock
                self._finish(estimate)
        now = time.monotonic() if now is None else now
        if self._future is None and now >= self._next:
            self._next = max(self._next + self.period, now)
            if locked:
                self._publish(self.last, locked=True)
            else:
                self._future = self._pool.submit(self._compute, self.estimator.snapshot(),
                                                 self.sim.rig.crane, self._generation)

    def _publish(self, estimate, locked=False):
        values = (estimate.frequency, estimate.frequency_var, estimate.damping_ratio,
                  estimate.damping_var, estimate.cable_length, estimate.cable_length_var,
                  1.0 if estimate.forced else 0.0, float(estimate.samples),
                  1.0 if locked else 0.0)
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label=','.join(FIELDS), size=len(FIELDS),
                                              stride=len(FIELDS))]
        msg.data = [float(v) for v in values]
        self.publisher.publish(msg)
        self.published += 1

    def _finish(self, estimate):
        self.last = estimate
        self._publish(estimate)
        if self.sim.settings['tuning.source'] != 'measured':
            return
        length = estimator.usable_length(estimate, self.estimator.h)
        if length is not None and math.isfinite(length):
            self.sim.set_measured_length(length)
            self.used += 1

    def close(self):
        """Stop the worker (an estimate under way is finished, not published)."""
        self._pool.shutdown(wait=True)
