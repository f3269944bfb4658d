"""
The hoist: the cable length moved to a target at bounded speed and acceleration.

No ROS in here; the live engine and the offline descent drive the same controller.
"""

import math


class HoistController:
    """
    Moves the cable length to a target at bounded speed and acceleration.

    The acceleration is constant over each sub-step, so the length is exactly quadratic in
    time within a step: the dynamics get consistent (l, l', l'') through
    :func:`~crane_absorber.dynamics.make_params`.

    Parameters
    ----------
    length : float
        Initial cable length, m.
    max_speed, max_acceleration : float
        m/s, m/s^2.

    """

    SNAP_LENGTH = 1e-6
    """Smallest snap distance, m: within max(SNAP_LENGTH, a_max h^2 / 2) of the target, at a
    speed one step of max_acceleration can take away, the hoist stops on the target."""

    def __init__(self, length, max_speed, max_acceleration):
        """Stand still at ``length`` (m) with the given limits."""
        self.length = float(length)
        self.speed = 0.0
        self.acceleration = 0.0
        self.target = self.length
        self.max_speed = float(max_speed)
        self.max_acceleration = float(max_acceleration)

    @property
    def moving(self):
        """Return True while the cable moves or has not reached its target."""
        return self.speed != 0.0 or self.length != self.target

    def stop(self):
        """Stop where the cable is (target := current length, speed 0)."""
        self.target = self.length
        self.speed = 0.0
        self.acceleration = 0.0

    def plan(self, h):
        """Choose the acceleration for the next step of ``h`` s; return it, m/s^2."""
        error = self.target - self.length
        # Within what one step of full braking covers, at a speed one step can take away,
        # stop on the target. A tighter tolerance leaves the discrete controller in a limit
        # cycle micrometres short of the target for steps >= 0.01 s.
        snap = max(self.SNAP_LENGTH, 0.5 * self.max_acceleration * h * h)
        if abs(error) <= snap and abs(self.speed) <= self.max_acceleration * h:
            self.length, self.speed, self.acceleration = self.target, 0.0, 0.0
            return 0.0
        a_max = self.max_acceleration
        direction = 1.0 if error > 0.0 else -1.0
        distance, speed = abs(error), self.speed * direction
        # The speed at the end of this step from which the hoist can still stop exactly on
        # the target (braking at a_max), capped at max_speed. Constant acceleration a over the
        # step covers (speed + end) h / 2; braking from `end` covers end^2 / (2 a_max).
        room = distance - 0.5 * speed * h
        end = 0.5 * (-a_max * h + math.sqrt(max(a_max * a_max * h * h + 8.0 * a_max * room,
                                                0.0)))
        end = min(self.max_speed, end, 2.0 * distance / h - speed)
        accel = min(a_max, max(-a_max, (end - speed) / h))
        self.acceleration = accel * direction
        return self.acceleration

    def advance(self, h):
        """Move along the planned step of ``h`` s."""
        a = self.acceleration
        self.length += self.speed * h + 0.5 * a * h * h
        self.speed += a * h
