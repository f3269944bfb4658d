"""
Trolley and bridge travel: the suspension point driven by velocity commands.

A crane stack drives the trolley (along x, the swing plane of the planar model) and the
bridge (along y) with velocity commands; each axis follows its command at no more than its
acceleration and speed limits, like a drive with a ramp. The acceleration is constant over a
sub-step, so position and speed are exact within the step, and that acceleration of the
suspension point is what the dynamics see. A command holds for ``command_timeout`` s of
simulated time; after that both axes brake to a stop (a lost command stream stops the crane,
as a drive watchdog does). No ROS in here.
"""

import math


class TravelAxis:
    """
    One axis of travel: position, speed and the acceleration planned for the sub-step.

    Parameters
    ----------
    max_speed, max_acceleration : float
        m/s, m/s^2.

    """

    def __init__(self, max_speed, max_acceleration):
        """Stand still at 0 m."""
        self.position = 0.0
        self.speed = 0.0
        self.acceleration = 0.0
        self.target_speed = 0.0
        self.max_speed = float(max_speed)
        self.max_acceleration = float(max_acceleration)

    @property
    def moving(self):
        """Return True while the axis moves or has not reached its commanded speed."""
        return self.speed != 0.0 or self.target_speed != 0.0

    def plan(self, h):
        """Choose the acceleration of the next step of ``h`` s towards the target speed."""
        target = max(-self.max_speed, min(self.max_speed, self.target_speed))
        a_max = self.max_acceleration
        self.acceleration = max(-a_max, min(a_max, (target - self.speed) / h))
        return self.acceleration

    def advance(self, h):
        """Move along the planned step of ``h`` s."""
        a = self.acceleration
        self.position += self.speed * h + 0.5 * a * h * h
        target = max(-self.max_speed, min(self.max_speed, self.target_speed))
        speed = self.speed + a * h
        # The step that reaches the target speed lands on it exactly (no rounding creep).
        self.speed = target if abs(speed - target) <= 1e-12 * max(1.0, abs(target)) else speed

    def stop(self):
        """Stop at once where the axis is (after a divergence)."""
        self.speed = self.acceleration = self.target_speed = 0.0


class Travel:
    """
    The trolley (x) and the bridge (y) of the suspension point.

    Parameters
    ----------
    trolley, bridge : tuple of float
        ``(max_speed, max_acceleration)`` of each axis, m/s and m/s^2.
    command_timeout : float
        Simulated seconds a velocity command holds; 0: until the next command.

    """

    def __init__(self, trolley, bridge, command_timeout):
        """Stand still at the origin."""
        self.trolley = TravelAxis(*trolley)
        self.bridge = TravelAxis(*bridge)
        self.command_timeout = float(command_timeout)
        self._commanded_at = -math.inf
        self.timeouts = 0
        self.idle = True
        """True while nothing moves and nothing is to move: a sub-step has nothing to plan."""

    @property
    def axes(self):
        """Return (trolley, bridge)."""
        return self.trolley, self.bridge

    @property
    def moving(self):
        """Return True while either axis moves or has a speed to reach."""
        return self.trolley.moving or self.bridge.moving

    @property
    def position(self):
        """Return (x, y) of the suspension point, m from where it started."""
        return self.trolley.position, self.bridge.position

    @property
    def velocity(self):
        """Return (vx, vy), m/s."""
        return self.trolley.speed, self.bridge.speed

    @property
    def acceleration(self):
        """Return the (ax, ay) of the sub-step planned last, m/s^2."""
        return self.trolley.acceleration, self.bridge.acceleration

    def command(self, vx, vy, t):
        """Set the speeds to reach (m/s; beyond a speed limit: the limit) at time ``t`` s."""
        self.trolley.target_speed = float(vx)
        self.bridge.target_speed = float(vy)
        self._commanded_at = t
        self.idle = False

    def set_limits(self, trolley, bridge, command_timeout):
        """Change the limits (they apply from the next sub-step)."""
        self.trolley.max_speed, self.trolley.max_acceleration = map(float, trolley)
        self.bridge.max_speed, self.bridge.max_acceleration = map(float, bridge)
        self.command_timeout = float(command_timeout)
        self.idle = False                   # a lower speed limit may have to be ramped to

    def plan(self, h, t):
        """Plan the sub-step of ``h`` s from ``t``; return the suspension's (ax, ay), m/s^2."""
        timeout = self.command_timeout
        if timeout > 0.0 and t - self._commanded_at > timeout and (
                self.trolley.target_speed or self.bridge.target_speed):
            self.trolley.target_speed = self.bridge.target_speed = 0.0
            self.timeouts += 1
        planned = self.trolley.plan(h), self.bridge.plan(h)
        self.idle = planned == (0.0, 0.0) and not self.moving
        return planned

    def advance(self, h):
        """Move both axes along the planned sub-step."""
        self.trolley.advance(h)
        self.bridge.advance(h)

    def stop(self):
        """Stop both axes at once where they are."""
        self.trolley.stop()
        self.bridge.stop()
        self._commanded_at = -math.inf
        self.idle = True

    def reset(self):
        """Back to standing still at the origin."""
        self.stop()
        self.trolley.position = self.bridge.position = 0.0
